//! The trajectory executor: the part of trajectory handling that runs inside the control loop.
//!
//! A plain struct the loop calls once per cycle ([`Executor::reference`]); it never allocates,
//! locks or fails. Trajectories arrive already validated, boxed by the request thread; when a
//! trajectory is replaced, [`Executor::start`] hands the old box back so that the loop can
//! return it to the request thread to be freed there.
//!
//! Mechanisms:
//! - **Time scaling** for hold, resume and cancel: trajectory time `tau` advances at rate `r`,
//!   which ramps smoothly (quintic smoothstep, so `r` and `dr/dt` are continuous) between 1
//!   and 0. The reference is `q = p(tau)`, `qd = r p'(tau)`, `qdd = r^2 p''(tau) + r' p'(tau)`:
//!   the robot slows down *along the path* and stops on it. Hold pauses (resume continues),
//!   cancel stops and then drops the trajectory (state `cancelled`, holding where it stopped).
//! - **Blending** for preemption and controller switches: the reference is the new target
//!   plus an offset `e(s)` that starts at the difference (position, velocity, acceleration)
//!   between the previous reference (preemption) or the measured state (bumpless switch)
//!   and the new target, and decays to zero with a quintic over `blend_time`. The reference
//!   is therefore continuous in position, velocity and acceleration across the change.
//! - **Tolerances**: path tolerance (joint error, or task position error for task-space
//!   references) aborts with reason `path_tolerance`; after the last point the goal must be
//!   reached within `goal_tolerance` in `goal_time` seconds, else `goal_tolerance`.
//! - **Reach = boundary** (a task trajectory with poses beyond the workspace, see
//!   [`super::ReachPolicy`]): the controller gets the commanded (unreachable) poses and goal,
//!   but both tolerances are measured against the reachable projection (FK of the joint
//!   companion, the stretched arm), the arm holds at the projection when the trajectory
//!   ends, and [`Progress::goal_residual`] reports the distance to the commanded goal.

use super::spline::{eval_quintic, quintic_hermite};
use super::validated::Trajectory;
use super::waypoint::Space;
use crate::control::{JointReference, Reference, TaskReference};
use crate::model::{JVec, RobotModel, TaskSpace};
use crate::wire::{AbortReason, TrajectoryState};
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3, Vector6};

/// Executor settings (daemon config section `[executor]`).
#[derive(Clone, Copy, Debug, PartialEq, serde::Deserialize, serde::Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct ExecutorConfig {
    /// Largest joint position error (any joint) while executing, rad.
    pub path_tolerance: f64,
    /// Largest end-effector position error while executing a task-space reference, m.
    pub path_tolerance_m: f64,
    /// Joint position error (every joint) that counts as goal reached, rad.
    pub goal_tolerance: f64,
    /// End-effector position error that counts as goal reached (task space), m.
    pub goal_tolerance_m: f64,
    /// Seconds after the last point's time within which the goal must be reached.
    pub goal_time: f64,
    /// Duration of the decaying offset after a preemption or controller switch, s.
    pub blend_time: f64,
    /// Shortest time-scaling ramp (hold, resume, cancel), s.
    pub min_ramp_time: f64,
    /// Fraction of the acceleration limits a stop may use (sets the ramp length from the
    /// current speed).
    pub stop_limit_fraction: f64,
}

impl Default for ExecutorConfig {
    fn default() -> Self {
        Self {
            path_tolerance: 0.35,
            path_tolerance_m: 0.10,
            goal_tolerance: 0.02,
            goal_tolerance_m: 0.01,
            goal_time: 2.0,
            blend_time: 0.5,
            min_ramp_time: 0.2,
            stop_limit_fraction: 0.5,
        }
    }
}

/// Progress of the current (or most recent) trajectory, as the status reports it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Progress {
    /// Trajectory id (0 = none yet).
    pub id: u64,
    pub state: TrajectoryState,
    pub abort_reason: AbortReason,
    /// Fraction of the duration done, in [0, 1].
    pub fraction: f64,
    /// Joint error norm, rad (task position error, m, for task-space references).
    pub tracking_error: f64,
    /// Whether a hold (pause) is in effect.
    pub held: bool,
    /// End-effector position distance from the commanded goal (the last point's pose; FK of
    /// the last joint point for joint trajectories), m. For a `reach = "boundary"` goal
    /// beyond the workspace it stays at least the goal's distance outside.
    pub goal_residual: f64,
    /// The trajectory was accepted under `reach = "boundary"` with poses beyond the
    /// workspace: `tracking_error` and the tolerances are against the reachable projection.
    pub beyond_reach: bool,
}

/// What the loop hands the controller this cycle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ExecutorOutput<const N: usize> {
    pub reference: Reference<N>,
    pub goal: Reference<N>,
    pub progress: Progress,
}

/// Smooth ramp of the time-scaling rate from `r0` to `r1` over `[t0, t0 + d]`.
#[derive(Clone, Copy, Debug, PartialEq)]
struct RateRamp {
    t0: f64,
    d: f64,
    r0: f64,
    r1: f64,
    /// Trajectory time at `t0`.
    tau0: f64,
}

impl RateRamp {
    fn constant(t0: f64, tau0: f64, r: f64) -> Self {
        Self {
            t0,
            d: 0.0,
            r0: r,
            r1: r,
            tau0,
        }
    }

    /// `(tau, r, dr/dt)` at loop time `t`.
    fn at(&self, t: f64) -> (f64, f64, f64) {
        let dt = (t - self.t0).max(0.0);
        // A NaN or non-positive ramp length is no ramp: the new rate applies at once.
        let d = if self.d > 0.0 { self.d } else { 0.0 };
        if d == 0.0 || dt >= d {
            let ramp_tau = d * 0.5 * (self.r0 + self.r1);
            let after = (dt - d).max(0.0);
            return (self.tau0 + ramp_tau + self.r1 * after, self.r1, 0.0);
        }
        let u = dt / self.d;
        let (u2, u3) = (u * u, u * u * u);
        let s = u3 * (10.0 - 15.0 * u + 6.0 * u2);
        let ds = 30.0 * u2 * (1.0 - u) * (1.0 - u);
        // Integral of the smoothstep: 2.5 u^4 - 3 u^5 + u^6.
        let integral = u2 * u2 * (2.5 - 3.0 * u + u2);
        let dr = self.r1 - self.r0;
        (
            self.tau0 + self.d * (self.r0 * u + dr * integral),
            self.r0 + dr * s,
            dr * ds / self.d,
        )
    }

    fn finished(&self, t: f64) -> bool {
        // NaN length: finished (a cancel still completes).
        !(self.d > 0.0 && t - self.t0 < self.d)
    }
}

/// Offset that decays from `(e, ed, edd)` to zero over `[t0, t0 + d]`, `D` coordinates.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Blend<const D: usize> {
    t0: f64,
    d: f64,
    e: [f64; D],
    ed: [f64; D],
    edd: [f64; D],
}

impl<const D: usize> Blend<D> {
    fn none() -> Self {
        Self {
            t0: 0.0,
            d: 0.0,
            e: [0.0; D],
            ed: [0.0; D],
            edd: [0.0; D],
        }
    }

    /// Offset `(e, ed, edd)` of coordinate `k` at time `t`.
    fn at(&self, k: usize, t: f64) -> (f64, f64, f64) {
        let s = t - self.t0;
        // Outside the blend window, or a NaN/non-positive length: no offset (never NaN).
        if !(self.d > 0.0 && s >= 0.0 && s < self.d) {
            return (0.0, 0.0, 0.0);
        }
        let c = quintic_hermite(self.d, self.e[k], self.ed[k], self.edd[k], 0.0, 0.0, 0.0);
        eval_quintic(&c, s)
    }
}

/// The executor state machine.
pub struct Executor<const N: usize> {
    config: ExecutorConfig,
    /// Acceleration limits used to size stop ramps, rad/s^2.
    qdd_max: JVec<N>,
    active: Option<Box<Trajectory<N>>>,
    ramp: RateRamp,
    /// A cancel is decelerating the active trajectory.
    cancelling: bool,
    /// A hold (pause) is in effect.
    held: bool,
    /// Loop time at which trajectory time reached the duration (goal-time window start).
    goal_window_start: Option<f64>,
    joint_blend: Blend<N>,
    task_blend: Blend<6>,
    /// Reference used when nothing is executing (at rest).
    hold_ref: Reference<N>,
    /// Whether the active controller takes task-space references (task trajectories are
    /// then passed on as such; otherwise their joint-space companion is used).
    task_references: bool,
    last_output: Option<(JointReference<N>, Option<TaskReference>)>,
    last_t: f64,
    progress: Progress,
    /// Position of the most recent trajectory's commanded goal, m (for `goal_residual`).
    commanded_goal: Option<Vector3<f64>>,
}

impl<const N: usize> Executor<N> {
    /// An executor holding at `q` (the measured position at start).
    pub fn new(config: ExecutorConfig, qdd_max: JVec<N>, q: JVec<N>) -> Self {
        Self {
            config,
            qdd_max,
            active: None,
            ramp: RateRamp::constant(0.0, 0.0, 1.0),
            cancelling: false,
            held: false,
            goal_window_start: None,
            joint_blend: Blend::none(),
            task_blend: Blend::none(),
            hold_ref: Reference::Joint(JointReference::at_rest(q)),
            task_references: false,
            last_output: None,
            last_t: 0.0,
            progress: Progress {
                id: 0,
                state: TrajectoryState::None,
                abort_reason: AbortReason::None,
                fraction: 0.0,
                tracking_error: 0.0,
                held: false,
                goal_residual: 0.0,
                beyond_reach: false,
            },
            commanded_goal: None,
        }
    }

    pub fn config(&self) -> &ExecutorConfig {
        &self.config
    }

    /// Replaces the settings (used from the next ramp, blend and tolerance check on).
    pub fn set_config(&mut self, config: ExecutorConfig) {
        self.config = config;
    }

    /// The id of the executing trajectory, if any.
    pub fn active_id(&self) -> Option<u64> {
        self.active.as_ref().map(|t| t.id())
    }

    pub fn progress(&self) -> Progress {
        self.progress
    }

    /// The joint position the reference was at last cycle (the hold position when idle).
    pub fn desired_q(&self) -> JVec<N> {
        match (self.last_output, self.hold_ref) {
            (Some((joint, _)), _) => joint.q,
            (None, Reference::Joint(j)) => j.q,
            // A task hold without any output yet cannot happen (task holds follow outputs).
            (None, Reference::Task(_)) => JVec::zeros(),
        }
    }

    /// Tells the executor whether the active controller takes task-space references.
    pub fn set_task_references(&mut self, on: bool) {
        self.task_references = on;
    }

    /// Starts `traj` at loop time `t`, preempting the running one (blended from the current
    /// reference, so without a jump). Returns the replaced trajectory, to be freed outside
    /// the loop.
    pub fn start(
        &mut self,
        model: &dyn RobotModel<N>,
        traj: Box<Trajectory<N>>,
        t: f64,
    ) -> Option<Box<Trajectory<N>>> {
        let previous = self.last_output;
        let old = self.active.replace(traj);
        self.ramp = RateRamp::constant(t, 0.0, 1.0);
        self.cancelling = false;
        self.held = false;
        self.goal_window_start = None;
        self.progress = Progress {
            id: self.active.as_ref().map_or(0, |a| a.id()),
            state: TrajectoryState::Executing,
            abort_reason: AbortReason::None,
            fraction: 0.0,
            tracking_error: 0.0,
            held: false,
            goal_residual: 0.0,
            beyond_reach: self
                .active
                .as_deref()
                .is_some_and(|a| a.boundary_reach().is_some()),
        };
        self.commanded_goal = self.active.as_deref().map(|a| match a.goal() {
            Reference::Task(g) => g.pose.translation.vector,
            Reference::Joint(g) => model.fk(&g.q).translation.vector,
        });
        // Offset from the reference the controller saw last cycle, carried forward to now
        // (second-order), to the new target now.
        if let Some((mut joint, mut task)) = previous {
            let dt = (t - self.last_t).max(0.0);
            joint.q += joint.qd * dt + joint.qdd * (0.5 * dt * dt);
            joint.qd += joint.qdd * dt;
            if let Some(task) = task.as_mut() {
                let v = task.twist.fixed_rows::<3>(0).into_owned();
                let a = task.accel.fixed_rows::<3>(0).into_owned();
                task.pose.translation.vector += v * dt + a * (0.5 * dt * dt);
                let w = task.twist.fixed_rows::<3>(3).into_owned();
                task.pose.rotation = UnitQuaternion::from_scaled_axis(w * dt) * task.pose.rotation;
                let lin = v + a * dt;
                let ang = w + task.accel.fixed_rows::<3>(3) * dt;
                task.twist = Vector6::new(lin[0], lin[1], lin[2], ang[0], ang[1], ang[2]);
            }
            self.blend_from(model, t, &joint, task.as_ref());
        }
        old
    }

    /// Bumpless controller switch (or plant re-anchor): the reference restarts at the measured
    /// state and converges to the target over `blend_time`. With nothing executing the hold
    /// position becomes the measured position.
    pub fn reanchor(&mut self, model: &dyn RobotModel<N>, t: f64, q: &JVec<N>, qd: &JVec<N>) {
        if self.active.is_none() {
            self.hold_ref = Reference::Joint(JointReference::at_rest(*q));
            self.joint_blend = Blend::none();
            self.task_blend = Blend::none();
            return;
        }
        let measured = JointReference {
            q: *q,
            qd: *qd,
            qdd: JVec::zeros(),
        };
        self.blend_from(model, t, &measured, None);
    }

    /// Pause: decelerate along the path and stand still on it (resume continues).
    pub fn hold(&mut self, t: f64) {
        if self.active.is_some() && !self.held {
            self.held = true;
            self.ramp_rate_to(t, 0.0);
        }
    }

    /// Continue after a hold.
    pub fn resume(&mut self, t: f64) {
        if self.active.is_some() && self.held && !self.cancelling {
            self.held = false;
            self.ramp_rate_to(t, 1.0);
        }
    }

    /// Decelerate along the path to a stop, then drop the trajectory (state `cancelled`).
    pub fn cancel(&mut self, t: f64) {
        if self.active.is_some() && !self.cancelling {
            self.cancelling = true;
            self.ramp_rate_to(t, 0.0);
        }
    }

    /// Abort at once (plant lost, fault, shutdown): hold at the measured position. Returns the
    /// dropped trajectory.
    pub fn abort(&mut self, reason: AbortReason, q: &JVec<N>) -> Option<Box<Trajectory<N>>> {
        let old = self.active.take();
        if old.is_some() {
            self.progress.state = TrajectoryState::Aborted;
            self.progress.abort_reason = reason;
        }
        self.hold_ref = Reference::Joint(JointReference::at_rest(*q));
        self.joint_blend = Blend::none();
        self.task_blend = Blend::none();
        self.last_output = None;
        old
    }

    /// The reference for loop time `t` given the measured state. Allocation-free. Returns
    /// also a trajectory that finished this cycle (to be freed outside the loop).
    pub fn reference(
        &mut self,
        model: &dyn RobotModel<N>,
        t: f64,
        q: &JVec<N>,
        _qd: &JVec<N>,
    ) -> (ExecutorOutput<N>, Option<Box<Trajectory<N>>>) {
        self.last_t = t;
        let mut finished = None;
        let (reference, mut goal) = match self.active.as_deref() {
            None => (self.hold_ref, self.hold_ref),
            Some(traj) => {
                let (tau, r, dr) = self.ramp.at(t);
                let use_task = traj.space() == Space::Task && self.task_references;
                let reference = if use_task {
                    Reference::Task(scale_task(traj, tau, r, dr))
                } else {
                    Reference::Joint(scale_joint(traj, tau, r, dr))
                };
                let goal = if use_task {
                    traj.goal()
                } else {
                    Reference::Joint(JointReference::at_rest(traj.goal_joint()))
                };
                self.progress.fraction = if traj.duration() > 0.0 {
                    (tau / traj.duration()).clamp(0.0, 1.0)
                } else {
                    1.0
                };
                (reference, goal)
            }
        };
        let mut reference = self.apply_blend(t, reference);
        let boundary = self
            .active
            .as_deref()
            .is_some_and(|a| a.boundary_reach().is_some());
        let measured = self.commanded_goal.map(|_| model.fk(q).translation.vector);
        if let (Some(goal), Some(p)) = (self.commanded_goal, measured) {
            self.progress.goal_residual = (goal - p).norm();
        }
        self.progress.held = self.held;

        // Remember what the controller saw, in joint space and (if any) task space.
        let joint_seen = match (&reference, self.active.as_deref()) {
            (Reference::Joint(j), _) => *j,
            (Reference::Task(_), Some(traj)) => {
                let (tau, r, dr) = self.ramp.at(t);
                apply_joint_blend(&self.joint_blend, t, scale_joint(traj, tau, r, dr))
            }
            (Reference::Task(_), None) => JointReference::at_rest(*q),
        };
        let task_seen = match reference {
            Reference::Task(task) => Some(task),
            Reference::Joint(_) => None,
        };
        self.last_output = Some((joint_seen, task_seen));
        // Under reach = boundary the tolerances (and the reported tracking error) are against
        // the reachable projection the controller can actually reach: FK of the joint
        // companion (with its blend).
        let projection = (boundary && task_seen.is_some())
            .then(|| Reference::Task(task_of_joint(model, &joint_seen)));
        let tolerance_reference = projection.unwrap_or(reference);
        self.progress.tracking_error = tracking_error(model, &tolerance_reference, q);

        if let Some(traj) = self.active.as_deref() {
            let task_error = matches!(reference, Reference::Task(_));
            let (path_tol, goal_tol) = if task_error {
                (self.config.path_tolerance_m, self.config.goal_tolerance_m)
            } else {
                (self.config.path_tolerance, self.config.goal_tolerance)
            };
            let (tau, _, _) = self.ramp.at(t);
            let max_joint_error = max_abs_error(&tolerance_reference, q, model);
            // Written so that NaN (an error or a tolerance) trips the check: a NaN
            // path_tolerance used to switch it off.
            if !(max_joint_error >= 0.0 && max_joint_error <= path_tol) {
                let hold = JointReference::at_rest(*q);
                finished = self.finish(
                    TrajectoryState::Aborted,
                    AbortReason::PathTolerance,
                    Reference::Joint(hold),
                );
                // Hold from this very cycle: the reference that broke the tolerance is not
                // handed to the controller (it would get one cycle of the full error).
                reference = Reference::Joint(hold);
                goal = reference;
                self.last_output = Some((hold, None));
            } else if self.cancelling && self.ramp.finished(t) {
                let stop = at_rest(&tolerance_reference);
                finished = self.finish(TrajectoryState::Cancelled, AbortReason::None, stop);
            } else if tau >= traj.duration() {
                // Under reach = boundary the arm holds at the projection of the goal
                // afterwards, never at a pose out of reach.
                let hold = if boundary && task_error {
                    Reference::Task(TaskReference::at_rest(model.fk(&traj.goal_joint())))
                } else {
                    goal
                };
                let start = *self.goal_window_start.get_or_insert(t);
                if max_joint_error <= goal_tol && self.blend_done(t) {
                    finished = self.finish(TrajectoryState::Succeeded, AbortReason::None, hold);
                } else if !(t >= start && t - start <= self.config.goal_time) {
                    finished =
                        self.finish(TrajectoryState::Aborted, AbortReason::GoalTolerance, hold);
                }
            }
        }
        (
            ExecutorOutput {
                reference,
                goal,
                progress: self.progress,
            },
            finished,
        )
    }

    fn blend_done(&self, t: f64) -> bool {
        // Same window as `Blend::at`: a NaN length is no blend, so it is done.
        let done = |b_t0: f64, d: f64| !(d > 0.0 && t - b_t0 < d);
        done(self.joint_blend.t0, self.joint_blend.d) && done(self.task_blend.t0, self.task_blend.d)
    }

    fn finish(
        &mut self,
        state: TrajectoryState,
        reason: AbortReason,
        hold: Reference<N>,
    ) -> Option<Box<Trajectory<N>>> {
        self.progress.state = state;
        self.progress.abort_reason = reason;
        if state == TrajectoryState::Succeeded {
            self.progress.fraction = 1.0;
        }
        self.hold_ref = hold;
        self.joint_blend = Blend::none();
        self.task_blend = Blend::none();
        self.held = false;
        self.cancelling = false;
        self.active.take()
    }

    /// Ramps the time-scaling rate from its current value to `target`, over a time long
    /// enough that the deceleration stays within `stop_limit_fraction` of the limits.
    fn ramp_rate_to(&mut self, t: f64, target: f64) {
        let (tau, r, _) = self.ramp.at(t);
        let mut d = self.config.min_ramp_time;
        if let Some(traj) = self.active.as_deref() {
            let v = traj.sample_joint(tau).qd;
            for j in 0..N {
                let a = self.config.stop_limit_fraction * self.qdd_max[j];
                if a.is_finite() && a > 0.0 {
                    // Peak of r' p' over the ramp: 1.875 |dr| |p'| / d.
                    d = d.max(1.875 * (target - r).abs() * v[j].abs() / a);
                }
            }
        }
        self.ramp = RateRamp {
            t0: t,
            d,
            r0: r,
            r1: target,
            tau0: tau,
        };
    }

    /// Sets the blends so that the reference continues from `joint` (and `task`, if the
    /// controller was fed a task reference) at loop time `t`.
    fn blend_from(
        &mut self,
        model: &dyn RobotModel<N>,
        t: f64,
        joint: &JointReference<N>,
        task: Option<&TaskReference>,
    ) {
        self.joint_blend = Blend::none();
        self.task_blend = Blend::none();
        let Some(traj) = self.active.as_deref() else {
            return;
        };
        let (tau, r, dr) = self.ramp.at(t);
        let d = self.config.blend_time;
        let target = scale_joint(traj, tau, r, dr);
        let mut b = Blend::<N> {
            t0: t,
            d,
            e: [0.0; N],
            ed: [0.0; N],
            edd: [0.0; N],
        };
        for k in 0..N {
            b.e[k] = joint.q[k] - target.q[k];
            b.ed[k] = joint.qd[k] - target.qd[k];
            b.edd[k] = joint.qdd[k] - target.qdd[k];
        }
        self.joint_blend = b;
        if traj.space() == Space::Task {
            let target = scale_task(traj, tau, r, dr);
            let from = match task {
                Some(task) => *task,
                None => task_of_joint(model, joint),
            };
            let dp = from.pose.translation.vector - target.pose.translation.vector;
            let dr = (from.pose.rotation * target.pose.rotation.inverse()).scaled_axis();
            let e = Vector6::new(dp[0], dp[1], dp[2], dr[0], dr[1], dr[2]);
            let ed = from.twist - target.twist;
            let edd = from.accel - target.accel;
            self.task_blend = Blend {
                t0: t,
                d,
                e: e.into(),
                ed: ed.into(),
                edd: edd.into(),
            };
        }
    }

    fn apply_blend(&self, t: f64, reference: Reference<N>) -> Reference<N> {
        match reference {
            Reference::Joint(j) => Reference::Joint(apply_joint_blend(&self.joint_blend, t, j)),
            Reference::Task(mut task) => {
                let mut e = Vector6::zeros();
                let mut ed = Vector6::zeros();
                let mut edd = Vector6::zeros();
                for k in 0..6 {
                    let (a, b, c) = self.task_blend.at(k, t);
                    e[k] = a;
                    ed[k] = b;
                    edd[k] = c;
                }
                let dp = Vector3::new(e[0], e[1], e[2]);
                let dr = UnitQuaternion::from_scaled_axis(Vector3::new(e[3], e[4], e[5]));
                task.pose = Isometry3::from_parts(
                    Translation3::from(task.pose.translation.vector + dp),
                    dr * task.pose.rotation,
                );
                task.twist += ed;
                task.accel += edd;
                Reference::Task(task)
            }
        }
    }
}

fn apply_joint_blend<const N: usize>(
    blend: &Blend<N>,
    t: f64,
    mut j: JointReference<N>,
) -> JointReference<N> {
    for k in 0..N {
        let (e, ed, edd) = blend.at(k, t);
        j.q[k] += e;
        j.qd[k] += ed;
        j.qdd[k] += edd;
    }
    j
}

/// Joint reference of `traj` at trajectory time `tau` under time scaling `(r, dr/dt)`.
fn scale_joint<const N: usize>(
    traj: &Trajectory<N>,
    tau: f64,
    r: f64,
    dr: f64,
) -> JointReference<N> {
    let p = traj.sample_joint(tau);
    JointReference {
        q: p.q,
        qd: p.qd * r,
        qdd: p.qdd * (r * r) + p.qd * dr,
    }
}

fn scale_task<const N: usize>(traj: &Trajectory<N>, tau: f64, r: f64, dr: f64) -> TaskReference {
    match traj.sample(tau) {
        Reference::Task(task) => TaskReference {
            pose: task.pose,
            twist: task.twist * r,
            accel: task.accel * (r * r) + task.twist * dr,
        },
        // Joint trajectories are never sampled as task references by the executor.
        Reference::Joint(j) => TaskReference::at_rest(Isometry3::translation(j.q[0], 0.0, 0.0)),
    }
}

/// Task reference equivalent to a joint reference: pose by FK, twist `J qd`, acceleration
/// `J qdd + Jdot qd`.
fn task_of_joint<const N: usize>(
    model: &dyn RobotModel<N>,
    j: &JointReference<N>,
) -> TaskReference {
    let jac = model.jacobian(&j.q);
    TaskReference {
        pose: model.fk(&j.q),
        twist: jac * j.qd,
        accel: jac * j.qdd + model.jdot_qd(&j.q, &j.qd),
    }
}

fn at_rest<const N: usize>(r: &Reference<N>) -> Reference<N> {
    match r {
        Reference::Joint(j) => Reference::Joint(JointReference::at_rest(j.q)),
        Reference::Task(t) => Reference::Task(TaskReference::at_rest(t.pose)),
    }
}

/// Tracking error norm: joint (rad) or task position (m).
fn tracking_error<const N: usize>(model: &dyn RobotModel<N>, r: &Reference<N>, q: &JVec<N>) -> f64 {
    match r {
        Reference::Joint(j) => (j.q - q).norm(),
        Reference::Task(t) => task_position_error(model, t, q),
    }
}

/// Largest per-joint error (rad), or the task position error (m).
fn max_abs_error<const N: usize>(r: &Reference<N>, q: &JVec<N>, model: &dyn RobotModel<N>) -> f64 {
    match r {
        Reference::Joint(j) => max_abs(&(j.q - q)),
        Reference::Task(t) => task_position_error(model, t, q),
    }
}

/// Largest `|v_i|`, NaN if any entry is NaN (nalgebra's `amax` skips NaN entries, which
/// would let a NaN joint error pass the path check).
fn max_abs<const N: usize>(v: &JVec<N>) -> f64 {
    let mut m = 0.0;
    for x in v.iter() {
        let a = x.abs();
        if a.is_nan() {
            return f64::NAN;
        }
        if a > m {
            m = a;
        }
    }
    m
}

fn task_position_error<const N: usize>(
    model: &dyn RobotModel<N>,
    t: &TaskReference,
    q: &JVec<N>,
) -> f64 {
    let d = t.pose.translation.vector - model.fk(q).translation.vector;
    match model.task_space() {
        TaskSpace::Spatial => d.norm(),
        TaskSpace::Planar { .. } => d[0].hypot(d[1]),
    }
}
