//! The hybrid singularity-free controller of Tan, Xi & Wang (2004), controller name `hybrid`:
//! `u = (1 - ms2) u_d + ms2 u_j` (eq. 3.3).
//!
//! Per period: the singular conditions Γ(q) feed the switching functions (ms1, ms2, λ); in
//! Ω0 ∪ Ω1 (ms2 = 0) the damped-least-squares task law `u_d` runs (which is `u_t` when
//! ms1 = 0); in Ω2 and its dwell band (ms2 = 1) the joint-level computed torque `u_j` tracks a
//! joint path replanned at the switch. Because ms2 is exactly 0 or 1, eq. 3.3 is evaluated
//! as a selection: only the active law is computed.
//!
//! Replanning (see [`super::replanning`]):
//! - on ms2: 0 → 1 the trajectory's goal (`ControlInput::goal`) is mapped to a joint target by
//!   damped-least-squares IK and reached by a velocity/acceleration-limited joint profile that
//!   starts from the measured joint velocity;
//! - on ms2: 1 → 0 the task level takes over the rest of the replanned path as
//!   `x_d = h(q_d(t))`, `ẋ_d = J(q_d) q̇_d` (continuous in position and velocity at the
//!   switch). The replanned path replaces the trajectory's own reference (which, having been
//!   left behind at the singularity, would pull the arm back into it) until the path has
//!   come to rest and the trajectory has finished, or a new goal arrives; then the reference
//!   is blended back onto the trajectory's (cubic Hermite offset, `return_blend_time`).
//!
//! The switching and the replanning live in [`super::hybrid_selector`] (shared with
//! `sharifi2015`); this file adds the two torque laws. Everything is inline (`Copy`); a step
//! never allocates.

use super::damped_least_squares::dls_torque;
use super::hybrid_selector::{HybridSelector, Target};
use super::params::Tan2004Params;
use super::replanning::JointReplan;
use super::task_computed_torque::TaskGains;
use crate::control::{
    ControlDiagnostics, ControlInput, ControlMode, ControlOutput, Controller, JointComputedTorque,
    JointGains,
};
use crate::model::{JVec, RobotModel};

/// The hybrid controller. Gains are the paper's (KPx, KVx on task accelerations in 1/s² and
/// 1/s; KPq, KVq on joint accelerations in 1/s² and 1/s), see [`Tan2004Params`]. The
/// switching and the replanning are [`HybridSelector`]'s (shared with `sharifi2015`).
#[derive(Clone, Copy, Debug)]
pub struct HybridController<const N: usize> {
    pub params: Tan2004Params,
    task_gains: TaskGains,
    joint: JointComputedTorque<N>,
    selector: HybridSelector<N>,
}

/// `[f64; 6]` gains as an N-vector (for N ≠ 6 the last entry repeats).
fn gains_vector<const N: usize>(values: &[f64; 6]) -> JVec<N> {
    JVec::<N>::from_fn(|i, _| values[i.min(5)])
}

impl<const N: usize> HybridController<N> {
    pub fn new(params: &Tan2004Params) -> Self {
        let joint_gains = JointGains {
            kp: gains_vector(&params.kp_q),
            kv: gains_vector(&params.kv_q),
        };
        Self {
            params: *params,
            task_gains: TaskGains::from_params(params),
            joint: JointComputedTorque::new(joint_gains),
            selector: HybridSelector::new(params),
        }
    }

    /// The joint path currently tracked at joint level.
    pub fn joint_path(&self) -> &JointReplan<N> {
        self.selector.joint_path()
    }

    /// How many times a joint path has been planned.
    pub fn replans(&self) -> u64 {
        self.selector.replans()
    }
}

impl<const N: usize> Controller<N> for HybridController<N> {
    fn name(&self) -> &'static str {
        "hybrid"
    }

    fn takes_task_references(&self) -> bool {
        true
    }

    fn reset(&mut self, model: &dyn RobotModel<N>, q: &JVec<N>, _qd: &JVec<N>) {
        self.selector.reset(model, q);
    }

    fn step(&mut self, model: &dyn RobotModel<N>, input: &ControlInput<N>) -> ControlOutput<N> {
        let selection = self.selector.select(
            model,
            input.t,
            &input.q,
            &input.qd,
            &input.reference,
            &input.goal,
        );
        let (decision, gamma) = (selection.decision, selection.gamma);
        let reference = match selection.target {
            Target::Joint(r) => {
                let tau = self
                    .joint
                    .torque(model, &input.q, &input.qd, &r.q, &r.qd, &r.qdd);
                return ControlOutput {
                    tau,
                    diagnostics: ControlDiagnostics {
                        mode: ControlMode::Joint,
                        region: decision.region,
                        ms1: decision.ms1,
                        ms2: decision.ms2,
                        gamma,
                        lambda: 0.0,
                        task_error: f64::NAN,
                        joint_error: (r.q - input.q).norm(),
                        ..ControlDiagnostics::default()
                    },
                };
            }
            Target::Task(reference) => reference,
        };
        let terms = model.cycle_terms(&input.q, &input.qd);
        let (tau, lambda, task_error) = dls_torque(
            model,
            &self.params,
            &self.task_gains,
            &decision,
            &terms,
            &input.q,
            &input.qd,
            &reference,
        );
        ControlOutput {
            tau,
            diagnostics: ControlDiagnostics {
                mode: decision.mode(),
                region: decision.region,
                ms1: decision.ms1,
                ms2: decision.ms2,
                gamma,
                lambda,
                task_error,
                joint_error: f64::NAN,
                ..ControlDiagnostics::default()
            },
        }
    }
}
