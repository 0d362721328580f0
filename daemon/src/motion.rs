//! What the robot should be doing: holding a position or executing a trajectory. Sampled once
//! per cycle, allocation-free.
//!
//! This is the trajectory seam of docs/runtime.md: the control server builds and validates a
//! `Trajectory`, the loop takes it through the command ring and this executor samples it.
//! Goal/path tolerances and smooth cancel belong to the trajectory component and extend this
//! file's `Motion` (keep `sample` allocation-free).

use armd_core::control::{JointReference, Reference};
use armd_core::model::JVec;
use armd_core::trajectory::Trajectory;
use armd_core::wire::{TrajectoryProgress, TrajectoryState};

/// Abort reasons reported in `TrajectoryProgress::abort_reason` by the runtime.
pub mod abort_reason {
    /// The plant stopped answering.
    pub const PLANT_LOST: u8 = 1;
    /// The controller produced a non-finite torque.
    pub const NONFINITE_TORQUE: u8 = 2;
    /// The daemon is shutting down.
    pub const SHUTDOWN: u8 = 3;
}

pub struct Motion<const N: usize> {
    trajectory: Option<Box<Trajectory<N>>>,
    /// Loop time at which the trajectory started, s.
    t_start: f64,
    /// Held position when no trajectory executes.
    hold: JVec<N>,
    /// The reference of the previous cycle (to hold where we were going, not where we are).
    last: JointReference<N>,
    progress: TrajectoryProgress,
}

impl<const N: usize> Motion<N> {
    pub fn holding(q: JVec<N>) -> Self {
        let mut progress = armd_core::wire::Status::zeroed().trajectory;
        progress.state = TrajectoryState::None as u8;
        Self { trajectory: None, t_start: 0.0, hold: q, last: JointReference::at_rest(q), progress }
    }

    pub fn progress(&self) -> &TrajectoryProgress {
        &self.progress
    }

    pub fn executing(&self) -> bool {
        self.progress.state == TrajectoryState::Executing as u8
    }

    pub fn trajectory_id(&self) -> u64 {
        self.progress.id
    }

    /// Start `traj` at loop time `t`; returns the preempted trajectory (to give back).
    pub fn execute(&mut self, traj: Box<Trajectory<N>>, t: f64) -> Option<Box<Trajectory<N>>> {
        if self.executing() {
            self.progress.state = TrajectoryState::Preempted as u8;
        }
        self.progress = TrajectoryProgress {
            id: traj.id(),
            state: TrajectoryState::Executing as u8,
            abort_reason: 0,
            _reserved: [0; 6],
            fraction: 0.0,
            tracking_error: 0.0,
        };
        self.t_start = t;
        self.trajectory.replace(traj)
    }

    /// Stop and hold at `q`; the trajectory (if any) ends in `end_state`. Returns it.
    pub fn hold_at(&mut self, q: JVec<N>, end_state: TrajectoryState, reason: u8) -> Option<Box<Trajectory<N>>> {
        if self.executing() {
            self.progress.state = end_state as u8;
            self.progress.abort_reason = reason;
        }
        self.hold = q;
        self.last = JointReference::at_rest(q);
        self.trajectory.take()
    }

    /// Hold where the reference currently is (desired, not measured: no jump in the error).
    pub fn hold_here(&mut self, end_state: TrajectoryState, reason: u8) -> Option<Box<Trajectory<N>>> {
        let q = self.last.q;
        self.hold_at(q, end_state, reason)
    }

    /// The reference and goal for loop time `t`, and the measured `q` for the tracking error.
    /// A finished trajectory leaves the executor holding at its goal (the box stays until the
    /// next command replaces it, so nothing is freed here).
    pub fn sample(&mut self, t: f64, q: &JVec<N>) -> (Reference<N>, Reference<N>) {
        let Some(traj) = self.trajectory.as_deref() else {
            let r = Reference::Joint(JointReference::at_rest(self.hold));
            return (r, r);
        };
        if !self.executing() {
            let r = Reference::Joint(JointReference::at_rest(self.hold));
            return (r, r);
        }
        let tau = t - self.t_start;
        let duration = traj.duration();
        let reference = traj.sample(tau);
        let joint = traj.sample_joint(tau);
        self.last = joint;
        self.progress.fraction = if duration > 0.0 { (tau / duration).clamp(0.0, 1.0) } else { 1.0 };
        self.progress.tracking_error = (joint.q - q).norm();
        if tau >= duration {
            self.progress.state = TrajectoryState::Succeeded as u8;
            self.hold = traj.goal_joint();
        }
        (reference, traj.goal())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn executes_then_holds_at_the_goal() {
        let q0 = JVec::<2>::new(0.0, 0.0);
        let q1 = JVec::<2>::new(1.0, -1.0);
        let mut m = Motion::holding(q0);
        let traj = Box::new(Trajectory::from_joint_points(5, &[(0.0, q0), (1.0, q1)]).unwrap());
        assert!(m.execute(traj, 10.0).is_none());
        let (Reference::Joint(r), _) = m.sample(10.5, &q0) else { panic!() };
        assert!((r.q[0] - 0.5).abs() < 1e-9);
        assert!(m.executing());
        m.sample(11.0, &q1);
        assert_eq!(m.progress().state, TrajectoryState::Succeeded as u8);
        let (Reference::Joint(r), _) = m.sample(12.0, &q1) else { panic!() };
        assert_eq!(r.q, q1);
        assert_eq!(m.progress().fraction, 1.0);
    }

    #[test]
    fn hold_here_aborts_at_the_desired_position() {
        let q0 = JVec::<2>::new(0.0, 0.0);
        let q1 = JVec::<2>::new(1.0, 1.0);
        let mut m = Motion::holding(q0);
        m.execute(Box::new(Trajectory::from_joint_points(1, &[(0.0, q0), (1.0, q1)]).unwrap()), 0.0);
        m.sample(0.5, &q0);
        let old = m.hold_here(TrajectoryState::Aborted, abort_reason::PLANT_LOST);
        assert!(old.is_some());
        assert_eq!(m.progress().state, TrajectoryState::Aborted as u8);
        assert_eq!(m.progress().abort_reason, abort_reason::PLANT_LOST);
        let (Reference::Joint(r), _) = m.sample(0.6, &q0) else { panic!() };
        assert!((r.q[0] - 0.5).abs() < 1e-9);
    }
}
