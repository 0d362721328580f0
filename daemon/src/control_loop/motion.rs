//! What the robot should be doing: holding a position or executing a trajectory. Sampled once
//! per cycle, allocation-free.
//!
//! This is the trajectory seam of docs/runtime.md: the control server builds and validates a
//! `Trajectory`, the loop takes it through the command ring and this wrapper hands it to the
//! trajectory component's [`Executor`] (armd_core::trajectory::executor: time-scaled hold,
//! resume and cancel along the path, blended preemption and bumpless re-anchoring, goal and
//! path tolerances). `Motion` keeps the loop's view: the status's progress bytes, the stops
//! the runtime imposes (plant lost, fault, shutdown), and the trajectories to give back.

use std::sync::Arc;

use armd_core::control::Reference;
use armd_core::model::{JVec, RobotModel};
use armd_core::trajectory::{Executor, ExecutorConfig, Progress, Trajectory};
use armd_core::wire::{AbortReason, TrajectoryProgress, TrajectoryState};

pub struct Motion<const N: usize> {
    exec: Executor<N>,
    model: Arc<dyn RobotModel<N>>,
    progress: Progress,
    /// A trajectory the executor finished with, waiting to be given back by the loop.
    retired: Option<Box<Trajectory<N>>>,
}

/// The status's form of `p` (bytes in shared memory).
fn progress_bytes(p: &Progress) -> TrajectoryProgress {
    TrajectoryProgress {
        id: p.id,
        state: p.state as u8,
        abort_reason: p.abort_reason as u8,
        held: p.held as u8,
        reach: p.beyond_reach as u8,
        goal_residual: p.goal_residual as f32,
        fraction: p.fraction,
        tracking_error: p.tracking_error,
    }
}

impl<const N: usize> Motion<N> {
    /// Holding at `q`, executor settings `config`, stop ramps sized by the model's
    /// acceleration limits.
    pub fn new(model: Arc<dyn RobotModel<N>>, config: ExecutorConfig, q: JVec<N>) -> Self {
        let exec = Executor::new(config, model.limits().qdd_max, q);
        let progress = exec.progress();
        Self {
            exec,
            model,
            progress,
            retired: None,
        }
    }

    /// Holding at `q` with the default executor settings.
    pub fn holding(model: Arc<dyn RobotModel<N>>, q: JVec<N>) -> Self {
        Self::new(model, ExecutorConfig::default(), q)
    }

    /// The most recent trajectory's progress.
    pub fn progress(&self) -> &Progress {
        &self.progress
    }

    /// The same, as the status carries it.
    pub fn status_progress(&self) -> TrajectoryProgress {
        progress_bytes(&self.progress)
    }

    pub fn executing(&self) -> bool {
        self.exec.active_id().is_some()
    }

    /// The id of the executing trajectory, if any.
    pub fn active_id(&self) -> Option<u64> {
        self.exec.active_id()
    }

    pub fn trajectory_id(&self) -> u64 {
        self.progress.id
    }

    /// New executor settings (take effect for the next ramp, blend and tolerance check).
    pub fn configure(&mut self, config: ExecutorConfig) {
        self.exec.set_config(config);
    }

    /// Whether the active controller takes task-space references (else task trajectories
    /// are followed through their joint-space companion).
    pub fn set_task_references(&mut self, on: bool) {
        self.exec.set_task_references(on);
    }

    /// Start `traj` at loop time `t`, preempting (blended, no jump) the running one; returns
    /// the preempted trajectory (to give back).
    pub fn execute(&mut self, traj: Box<Trajectory<N>>, t: f64) -> Option<Box<Trajectory<N>>> {
        let old = self.exec.start(self.model.as_ref(), traj, t);
        self.progress = self.exec.progress();
        old
    }

    /// Pause along the path (smooth deceleration); `resume` continues.
    pub fn hold(&mut self, t: f64) {
        self.exec.hold(t);
    }

    pub fn resume(&mut self, t: f64) {
        self.exec.resume(t);
    }

    /// Decelerate along the path, stop, end the trajectory as `cancelled`.
    pub fn cancel(&mut self, t: f64) {
        self.exec.cancel(t);
    }

    /// Bumpless re-anchor after a controller switch: the reference restarts at the measured
    /// state and converges back to the trajectory (or holds at `q` when idle).
    pub fn reanchor(&mut self, t: f64, q: &JVec<N>, qd: &JVec<N>) {
        self.exec.reanchor(self.model.as_ref(), t, q, qd);
    }

    /// Stop at once and hold at `q`; a running trajectory ends in `end_state` (aborted with
    /// `reason`, or dropped). Returns it.
    pub fn hold_at(
        &mut self,
        q: JVec<N>,
        end_state: TrajectoryState,
        reason: AbortReason,
    ) -> Option<Box<Trajectory<N>>> {
        let was_executing = self.executing();
        let old = self.exec.abort(reason, &q);
        if was_executing {
            self.progress = self.exec.progress();
            self.progress.state = end_state;
            self.progress.abort_reason = reason;
        }
        old
    }

    /// Stop at once and hold where the reference currently is (desired, not measured: no jump
    /// in the error).
    pub fn hold_here(
        &mut self,
        end_state: TrajectoryState,
        reason: AbortReason,
    ) -> Option<Box<Trajectory<N>>> {
        let q = self.exec.desired_q();
        self.hold_at(q, end_state, reason)
    }

    /// The reference and goal for loop time `t`, and the measured `q` for the tracking error
    /// and tolerances. A trajectory that ends here is kept for [`Motion::take_retired`].
    pub fn sample(&mut self, t: f64, q: &JVec<N>) -> (Reference<N>, Reference<N>) {
        let (out, finished) = self
            .exec
            .reference(self.model.as_ref(), t, q, &JVec::zeros());
        if finished.is_some() {
            // One trajectory can end per cycle and the loop takes it the same cycle.
            debug_assert!(self.retired.is_none());
            if self.retired.is_none() {
                self.retired = finished;
            } else {
                std::mem::forget(finished);
            }
        }
        self.progress = out.progress;
        (out.reference, out.goal)
    }

    /// A trajectory that finished during the last `sample`, to be given back.
    pub fn take_retired(&mut self) -> Option<Box<Trajectory<N>>> {
        self.retired.take()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use armd_core::control::JointReference;
    use armd_core::model::{JointLimits, SerialChain};

    fn model() -> Arc<dyn RobotModel<2>> {
        let m: SerialChain<2> = armd_core::model::elbow2();
        Arc::new(m.with_limits(JointLimits::unlimited()))
    }

    #[test]
    fn executes_then_holds_at_the_goal() {
        let q0 = JVec::<2>::new(0.0, 0.0);
        let q1 = JVec::<2>::new(1.0, -1.0);
        let mut m = Motion::holding(model(), q0);
        let traj = Box::new(Trajectory::from_joint_points(5, &[(0.0, q0), (1.0, q1)]).unwrap());
        assert!(m.execute(traj, 10.0).is_none());
        // Measured on the path (a 0.5 rad error would exceed the path tolerance and abort).
        let (Reference::Joint(r), _) = m.sample(10.5, &JVec::<2>::new(0.5, -0.5)) else {
            panic!()
        };
        assert!((r.q[0] - 0.5).abs() < 1e-9);
        assert!(m.executing());
        m.sample(11.0, &q1);
        assert_eq!(m.progress().state, TrajectoryState::Succeeded);
        assert!(m.take_retired().is_some());
        let (Reference::Joint(r), _) = m.sample(12.0, &q1) else {
            panic!()
        };
        assert_eq!(r, JointReference::at_rest(q1));
        assert_eq!(m.progress().fraction, 1.0);
    }

    #[test]
    fn hold_here_aborts_at_the_desired_position() {
        let q0 = JVec::<2>::new(0.0, 0.0);
        let q1 = JVec::<2>::new(1.0, 1.0);
        let mut m = Motion::holding(model(), q0);
        m.execute(
            Box::new(Trajectory::from_joint_points(1, &[(0.0, q0), (1.0, q1)]).unwrap()),
            0.0,
        );
        m.sample(0.5, &JVec::<2>::new(0.5, 0.5));
        let old = m.hold_here(TrajectoryState::Aborted, AbortReason::PlantLost);
        assert!(old.is_some());
        assert_eq!(m.progress().state, TrajectoryState::Aborted);
        assert_eq!(m.progress().abort_reason, AbortReason::PlantLost);
        let (Reference::Joint(r), _) = m.sample(0.6, &q0) else {
            panic!()
        };
        assert!((r.q[0] - 0.5).abs() < 1e-9);
    }
}
