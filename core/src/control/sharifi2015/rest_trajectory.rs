//! Composition A (docs/sharifi2015.md, "Composition"): Tan's hybrid automaton shapes the joint
//! rest trajectory `(q_d, q̇_d, q̈_d)` of the impedance (6) from a task path; the model-free
//! law (16) makes the torque everywhere.
//!
//! The rest trajectory is a kinematic "arm": the state `(q_d, q̇_d)` driven by Tan's laws
//! with unit inertia. With a task reference, [`HybridSelector`] is evaluated on Γ(q_d):
//! - ms2 = 0 (Ω0, Ω1): `q̈_d = J#(q_d) (ẍ_d − J̇ q̇_d + KVx e_x2 + KPx e_x1)` with
//!   `J# = (JᵀJ + ms1 λ I)⁻¹ Jᵀ` and Tan's variable λ, i.e. the acceleration of u_d (30)
//!   without M, C, g; the state is advanced by semi-implicit Euler over the period;
//! - ms2 = 1 (Ω2): `q_d` is Tan's replanned joint path (started from the present `q_d, q̇_d`,
//!   so position and velocity are continuous), sampled exactly;
//! - back to task level: the replanned path is followed as `x_d = h(q_d(t))`, then blended
//!   onto the trajectory (Tan's return), all inside [`HybridSelector`].
//!
//! A joint reference is the rest trajectory itself (passed through); its regions are
//! evaluated on Γ(q_d) for the diagnostics only.

use crate::control::tan2004::damped_least_squares::{damped_solve, damping};
use crate::control::tan2004::task_computed_torque::task_acceleration_at;
use crate::control::tan2004::{HybridSelector, SwitchDecision, Switching, Target, TaskGains};
use crate::control::{JointReference, Reference, Tan2004Params};
use crate::model::{JVec, RobotModel};

/// One period's rest trajectory and where it is.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RestSample<const N: usize> {
    pub reference: JointReference<N>,
    pub decision: SwitchDecision,
    /// Γ(q_d).
    pub gamma: [f64; 3],
    /// Damping of J# used this period (0 at joint level and in Ω0).
    pub lambda: f64,
}

/// The rest-trajectory generator. `Copy`; a step never allocates.
#[derive(Clone, Copy, Debug)]
pub struct RestTrajectory<const N: usize> {
    params: Tan2004Params,
    gains: TaskGains,
    selector: HybridSelector<N>,
    /// Regions of a joint reference (diagnostics).
    monitor: Switching,
    q_d: JVec<N>,
    qd_d: JVec<N>,
    /// The last reference was a task reference (the selector's state is live).
    task_mode: bool,
}

impl<const N: usize> RestTrajectory<N> {
    pub fn new(params: &Tan2004Params) -> Self {
        Self {
            params: *params,
            gains: TaskGains::from_params(params),
            selector: HybridSelector::new(params),
            monitor: Switching::new(params),
            q_d: JVec::zeros(),
            qd_d: JVec::zeros(),
            task_mode: false,
        }
    }

    /// Start at `(q, q̇)`: e(0) = 0, ė(0) = 0.
    pub fn reset(&mut self, model: &dyn RobotModel<N>, q: &JVec<N>, qd: &JVec<N>) {
        self.q_d = *q;
        self.qd_d = *qd;
        self.task_mode = false;
        self.selector.reset(model, q);
        self.monitor.reset(&model.singular_conditions(q).values);
    }

    /// How many joint paths the selector planned.
    pub fn replans(&self) -> u64 {
        self.selector.replans()
    }

    /// The rest trajectory at time `t` for a period `dt`.
    pub fn step(
        &mut self,
        model: &dyn RobotModel<N>,
        t: f64,
        dt: f64,
        reference: &Reference<N>,
        goal: &Reference<N>,
    ) -> RestSample<N> {
        if let Reference::Joint(r) = reference {
            self.q_d = r.q;
            self.qd_d = r.qd;
            self.task_mode = false;
            let gamma = model.singular_conditions(&r.q).values;
            let decision = self.monitor.update(&gamma);
            return RestSample {
                reference: *r,
                decision,
                gamma,
                lambda: 0.0,
            };
        }
        if !self.task_mode {
            self.selector.reset(model, &self.q_d);
            self.task_mode = true;
        }
        let (q_d, qd_d) = (self.q_d, self.qd_d);
        let selection = self.selector.select(model, t, &q_d, &qd_d, reference, goal);
        match selection.target {
            Target::Joint(r) => {
                // Continue from the path's next sample: a return to task level starts where
                // the path is, with its velocity.
                let next = self.selector.joint_path().sample(t + dt);
                self.q_d = next.q;
                self.qd_d = next.qd;
                RestSample {
                    reference: r,
                    decision: selection.decision,
                    gamma: selection.gamma,
                    lambda: 0.0,
                }
            }
            Target::Task(x) => {
                let jac = model.jacobian(&q_d);
                let (a, _) = task_acceleration_at(
                    &model.fk(&q_d),
                    &jac,
                    &model.jdot_qd(&q_d, &qd_d),
                    &qd_d,
                    &x,
                    &self.gains,
                );
                let lambda =
                    damping(&self.params, &selection.decision, &jac) * selection.decision.ms1;
                let qdd_d = damped_solve(&jac, lambda, &a);
                self.qd_d = qd_d + qdd_d * dt;
                self.q_d = q_d + self.qd_d * dt;
                RestSample {
                    reference: JointReference {
                        q: q_d,
                        qd: qd_d,
                        qdd: qdd_d,
                    },
                    decision: selection.decision,
                    gamma: selection.gamma,
                    lambda,
                }
            }
        }
    }
}
