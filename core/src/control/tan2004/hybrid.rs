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
//! Everything is inline (`Copy`); a step never allocates.

use super::damped_least_squares::dls_torque;
use super::params::Tan2004Params;
use super::replanning::{dls_inverse_kinematics, JointReplan, TaskReturn};
use super::switching::{SwitchDecision, Switching};
use super::task_computed_torque::{task_reference, TaskGains};
use crate::control::{
    ControlDiagnostics, ControlInput, ControlMode, ControlOutput, Controller, JointComputedTorque,
    JointGains, Reference,
};
use crate::model::{JVec, RobotModel};
use nalgebra::Isometry3;

/// What the hybrid controller switched to joint level for.
#[derive(Clone, Copy, Debug, PartialEq)]
enum PlannedFor<const N: usize> {
    Nothing,
    Pose(Isometry3<f64>),
    Joints(JVec<N>),
}

/// The hybrid controller. Gains are the paper's (KPx, KVx on task accelerations in 1/s² and
/// 1/s; KPq, KVq on joint accelerations in 1/s² and 1/s), see [`Tan2004Params`].
#[derive(Clone, Copy, Debug)]
pub struct HybridController<const N: usize> {
    pub params: Tan2004Params,
    task_gains: TaskGains,
    joint: JointComputedTorque<N>,
    switching: Switching,
    replan: JointReplan<N>,
    planned_for: PlannedFor<N>,
    task_return: Option<TaskReturn>,
    /// At task level, still following the replanned path as `h(q_d(t))`.
    following_path: bool,
    /// Set when the controller starts inside Ω2: replan towards the goal at the next step.
    replan_pending: bool,
    /// Number of replans so far (diagnostics and tests).
    replans: u64,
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
            switching: Switching::new(params),
            replan: JointReplan::hold(0.0, &JVec::zeros()),
            planned_for: PlannedFor::Nothing,
            task_return: None,
            following_path: false,
            replan_pending: false,
            replans: 0,
        }
    }

    /// The joint path currently tracked at joint level.
    pub fn joint_path(&self) -> &JointReplan<N> {
        &self.replan
    }

    /// How many times a joint path has been planned.
    pub fn replans(&self) -> u64 {
        self.replans
    }

    fn plan_joint_path(&mut self, model: &dyn RobotModel<N>, input: &ControlInput<N>) {
        let (target, planned_for) = match &input.goal {
            Reference::Task(goal) => {
                let p = &self.params;
                let target = dls_inverse_kinematics(
                    model,
                    &input.q,
                    &goal.pose,
                    p.w1,
                    p.w2,
                    p.ik_iterations,
                    p.ik_tolerance,
                );
                (target, PlannedFor::Pose(goal.pose))
            }
            Reference::Joint(goal) => (goal.q, PlannedFor::Joints(goal.q)),
        };
        self.replan = JointReplan::plan(
            input.t,
            &input.q,
            &input.qd,
            &target,
            model.limits(),
            self.params.replan_velocity_fraction,
            self.params.replan_acceleration_fraction,
        );
        self.planned_for = planned_for;
        self.replans += 1;
    }

    fn goal_changed(&self, goal: &Reference<N>) -> bool {
        match (goal, &self.planned_for) {
            (Reference::Task(g), PlannedFor::Pose(p)) => g.pose != *p,
            (Reference::Joint(g), PlannedFor::Joints(q)) => g.q != *q,
            _ => true,
        }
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
        self.switching.reset(&model.singular_conditions(q).values);
        self.replan = JointReplan::hold(0.0, q);
        self.planned_for = PlannedFor::Nothing;
        self.task_return = None;
        self.following_path = false;
        self.replan_pending = self.switching.ms2_prev() > 0.5;
    }

    fn step(&mut self, model: &dyn RobotModel<N>, input: &ControlInput<N>) -> ControlOutput<N> {
        let gamma = model.singular_conditions(&input.q).values;
        let was_joint = self.switching.ms2_prev() > 0.5;
        let decision: SwitchDecision = self.switching.update(&gamma);
        let joint_level = decision.ms2 > 0.5;

        if joint_level {
            if !was_joint || self.replan_pending || self.goal_changed(&input.goal) {
                self.plan_joint_path(model, input);
                self.task_return = None;
                self.following_path = false;
                self.replan_pending = false;
            }
            let r = self.replan.sample(input.t);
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

        let trajectory = task_reference(model, &input.reference);
        let mut reference = trajectory;
        if was_joint {
            self.following_path = true;
        }
        if self.following_path {
            let at_rest = trajectory.twist.norm() < 1e-12 && trajectory.accel.norm() < 1e-12;
            let finished = input.t >= self.replan.end_time() && at_rest;
            let r = self.replan.sample(input.t);
            if finished || self.goal_changed(&input.goal) {
                self.following_path = false;
                self.task_return = Some(TaskReturn::start(
                    model,
                    input.t,
                    self.params.return_blend_time,
                    &r,
                    &trajectory,
                ));
            } else {
                // x_d = h(q_d), with ẋ_d = J(q_d) q̇_d and ẍ_d = J q̈_d + J̇ q̇_d.
                reference = task_reference(model, &Reference::Joint(r));
            }
        }
        if let Some(ret) = self.task_return {
            if ret.finished(input.t) {
                self.task_return = None;
            } else {
                reference = ret.apply(input.t, &trajectory);
            }
        }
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
