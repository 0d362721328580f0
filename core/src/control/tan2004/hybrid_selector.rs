//! The discrete layer and the replanning of the hybrid controller (Tan, Xi & Wang 2004,
//! Section 3), separated from its torque laws: per period it evaluates the switching
//! functions on the singular conditions of a configuration and says which continuous law
//! runs and what that law tracks (a replanned joint path at joint level, the trajectory's
//! task reference, or the replanned path seen as `h(q_d(t))`, or the blend back onto the
//! trajectory at task level).
//!
//! [`super::HybridController`] feeds it the measured state and computes `u_j` or `u_d` for
//! the selection. `sharifi2015` (composition A, docs/sharifi2015.md) feeds it the state of its
//! rest trajectory and turns the selection into joint-space motion, so the same automaton,
//! the same replanning and the same return blend shape a rest trajectory instead of a
//! torque.
//!
//! Everything is inline (`Copy`); a selection never allocates.

use super::params::Tan2004Params;
use super::replanning::{dls_inverse_kinematics, JointReplan, TaskReturn};
use super::switching::{SwitchDecision, Switching};
use super::task_computed_torque::task_reference;
use crate::control::{JointReference, Reference, TaskReference};
use crate::model::{JVec, RobotModel};
use nalgebra::Isometry3;

/// What the selector switched to joint level for.
#[derive(Clone, Copy, Debug, PartialEq)]
enum PlannedFor<const N: usize> {
    Nothing,
    Pose(Isometry3<f64>),
    Joints(JVec<N>),
}

/// What the active law tracks this period.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Target<const N: usize> {
    /// Joint level (ms2 = 1): the replanned joint path, sampled now.
    Joint(JointReference<N>),
    /// Task level (ms2 = 0): the task reference to track with `u_d`.
    Task(TaskReference),
}

/// One period's selection: the switching decision, the singular conditions it was taken on
/// and the target of the selected law.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Selection<const N: usize> {
    pub decision: SwitchDecision,
    pub gamma: [f64; 3],
    pub target: Target<N>,
}

/// The switching memory and the replanning state of the hybrid controller. `Copy`.
#[derive(Clone, Copy, Debug)]
pub struct HybridSelector<const N: usize> {
    params: Tan2004Params,
    switching: Switching,
    replan: JointReplan<N>,
    planned_for: PlannedFor<N>,
    task_return: Option<TaskReturn>,
    /// At task level, still following the replanned path as `h(q_d(t))`.
    following_path: bool,
    /// Set when the selector starts inside Ω2: replan towards the goal at the next step.
    replan_pending: bool,
    /// Number of replans so far (diagnostics and tests).
    replans: u64,
}

impl<const N: usize> HybridSelector<N> {
    pub fn new(params: &Tan2004Params) -> Self {
        Self {
            params: *params,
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

    /// Re-anchor at configuration `q` (no hysteresis memory, no plan).
    pub fn reset(&mut self, model: &dyn RobotModel<N>, q: &JVec<N>) {
        self.switching.reset(&model.singular_conditions(q).values);
        self.replan = JointReplan::hold(0.0, q);
        self.planned_for = PlannedFor::Nothing;
        self.task_return = None;
        self.following_path = false;
        self.replan_pending = self.switching.ms2_prev() > 0.5;
    }

    fn plan_joint_path(
        &mut self,
        model: &dyn RobotModel<N>,
        t: f64,
        q: &JVec<N>,
        qd: &JVec<N>,
        goal: &Reference<N>,
    ) {
        let (target, planned_for) = match goal {
            Reference::Task(goal) => {
                let p = &self.params;
                let target = dls_inverse_kinematics(
                    model,
                    q,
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
            t,
            q,
            qd,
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

    /// One period at time `t` for the configuration `(q, qd)` (the switching functions are
    /// evaluated on Γ(q)), the trajectory's `reference` and its `goal`.
    pub fn select(
        &mut self,
        model: &dyn RobotModel<N>,
        t: f64,
        q: &JVec<N>,
        qd: &JVec<N>,
        reference: &Reference<N>,
        goal: &Reference<N>,
    ) -> Selection<N> {
        let gamma = model.singular_conditions(q).values;
        let was_joint = self.switching.ms2_prev() > 0.5;
        let decision: SwitchDecision = self.switching.update(&gamma);
        let joint_level = decision.ms2 > 0.5;

        if joint_level {
            if !was_joint || self.replan_pending || self.goal_changed(goal) {
                self.plan_joint_path(model, t, q, qd, goal);
                self.task_return = None;
                self.following_path = false;
                self.replan_pending = false;
            }
            return Selection {
                decision,
                gamma,
                target: Target::Joint(self.replan.sample(t)),
            };
        }

        let trajectory = task_reference(model, reference);
        let mut task = trajectory;
        if was_joint {
            self.following_path = true;
        }
        if self.following_path {
            let at_rest = trajectory.twist.norm() < 1e-12 && trajectory.accel.norm() < 1e-12;
            let finished = t >= self.replan.end_time() && at_rest;
            let r = self.replan.sample(t);
            if finished || self.goal_changed(goal) {
                self.following_path = false;
                self.task_return = Some(TaskReturn::start(
                    model,
                    t,
                    self.params.return_blend_time,
                    &r,
                    &trajectory,
                ));
            } else {
                // x_d = h(q_d), with ẋ_d = J(q_d) q̇_d and ẍ_d = J q̈_d + J̇ q̇_d.
                task = task_reference(model, &Reference::Joint(r));
            }
        }
        if let Some(ret) = self.task_return {
            if ret.finished(t) {
                self.task_return = None;
            } else {
                task = ret.apply(t, &trajectory);
            }
        }
        Selection {
            decision,
            gamma,
            target: Target::Task(task),
        }
    }
}
