//! The validator: turns submitted waypoints into a [`Trajectory`] or a [`TrajectoryError`]
//! naming the point and joint at fault. Runs in the daemon's request thread, never in the loop.
//!
//! Checks, in order (the first failure is reported):
//! 1. at least one point, at most `max_points`;
//! 2. per point, in order: joint count, time finite, `>= 0`, not beyond `max_duration` and
//!    strictly increasing, the segment from the previous point within
//!    `[min_segment_duration, max_segment_duration]`, every value finite,
//!    velocities/accelerations given for all points or none, unit quaternions;
//! 3. rest at the first and last point (given velocities/accelerations must be zero there);
//! 4. joint position, velocity and acceleration limits at every waypoint;
//! 5. task space: every pose reachable (IK from the previous solution, seeded with the
//!    current position, converges inside the joint limits); under `reach = "boundary"` a
//!    pose the IK cannot reach gets the closest reachable configuration instead (the
//!    hybrid controller's replanning IK, `dls_inverse_kinematics`: for the PUMA's boundary
//!    the stretched arm pointing at it), and every later check runs on that path;
//! 6. the start: point 0 within `start_tolerance` of the current position, or else (policy
//!    `approach`) a rest-to-rest approach segment from the current position is prepended;
//! 7. the approach segment and the shifted end within the same duration bounds;
//! 8. every quintic segment finite: each coefficient, and a bound of `|p|`, `|p'|`, `|p''|`
//!    over the whole segment (so nothing sampled in the loop can overflow);
//! 9. position, velocity and acceleration limits along the *interpolated* joint path, with the
//!    exact extremum of every quintic segment (task space: along the joint spline through the
//!    IK solutions; the task position and orientation splines are checked finite).
//!
//! Every comparison against a limit or a tolerance is written so that NaN fails it
//! (`!(v >= min && v <= max)`), never `v < min || v > max`.

use super::error::{Between, Quantity, TrajectoryError};
use super::ik::{solve_ik, IkConfig};
use super::number::Compact;
use super::reach::{BoundaryReach, ReachPolicy};
use super::spline::{poly_derivative, poly_extrema, segment_not_finite, Spline};
use super::validated::Trajectory;
use super::waypoint::{JointWaypoint, TaskWaypoint, Waypoints};
use crate::model::{JVec, JointLimits, RobotModel, TaskSpace};

mod planar;
use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion, Vector3};

/// What to do when point 0 is not where the robot is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum StartPolicy {
    /// Reject the trajectory (`start_mismatch`).
    Reject,
    /// Prepend a smooth rest-to-rest approach segment from the current position.
    Approach,
}

/// Validator settings (daemon config section `[trajectory]`).
#[derive(Clone, Copy, Debug, PartialEq, serde::Deserialize, serde::Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct ValidationConfig {
    /// Largest number of points accepted in one trajectory.
    pub max_points: usize,
    pub start_policy: StartPolicy,
    /// Largest joint distance of point 0 from the current position accepted without an
    /// approach segment, rad.
    pub start_tolerance: f64,
    /// Same for task-space trajectories: position (m) and orientation (rad).
    pub start_tolerance_m: f64,
    pub start_tolerance_rad: f64,
    /// Shortest approach segment, s.
    pub approach_min_duration: f64,
    /// Fraction of the velocity and acceleration limits the approach segment may use.
    pub approach_limit_fraction: f64,
    /// Largest accepted deviation of a quaternion's norm from 1 (it is then normalised).
    pub quaternion_tolerance: f64,
    /// Shortest segment between consecutive points, s. At least one control period: the
    /// loop samples once per cycle, so a faster segment reaches it as a step (a 0.3 rad
    /// step in 1e-300 s used to pass and saturate the PUMA's joint 1 for 28 cycles).
    pub min_segment_duration: f64,
    /// Longest segment between consecutive points (and the approach segment), s.
    pub max_segment_duration: f64,
    /// Latest point time (after any approach shift), s: the longest trajectory.
    pub max_duration: f64,
    pub ik: IkConfig,
}

impl Default for ValidationConfig {
    fn default() -> Self {
        Self {
            max_points: 1_000_000,
            start_policy: StartPolicy::Approach,
            start_tolerance: 0.01,
            start_tolerance_m: 0.002,
            start_tolerance_rad: 0.01,
            approach_min_duration: 0.5,
            approach_limit_fraction: 0.5,
            quaternion_tolerance: 1e-3,
            min_segment_duration: 1e-3,
            // One hour per segment, a day in all: far beyond any motion a robot arm runs as
            // one command, yet short enough to catch unit mistakes (ms typed as s) and keep
            // the quintic terms (h^5 < 1e25) and f64 time (resolution < 0.1 ns) well-behaved.
            max_segment_duration: 3_600.0,
            max_duration: 86_400.0,
            ik: IkConfig::default(),
        }
    }
}

/// Relative slack on limit comparisons (floating-point noise of the interpolation).
const LIMIT_SLACK: f64 = 1e-9;

/// Relative slack on segment-duration bounds: point times built as `k * 1e-3` differ from a
/// whole number of milliseconds by rounding (up to ~1e-8 relative at t = one day).
const DURATION_SLACK: f64 = 1e-6;

/// Names of the task coordinates, 1-based in messages (`joint` field of the error).
const TASK_COORDINATES: [&str; 7] = ["x", "y", "z", "qw", "qx", "qy", "qz"];

/// Validates waypoints against a robot model and limits.
pub struct Validator<'a, const N: usize> {
    model: &'a dyn RobotModel<N>,
    limits: JointLimits<N>,
    config: ValidationConfig,
}

impl<'a, const N: usize> Validator<'a, N> {
    /// `limits` are usually `*model.limits()`, possibly tightened by the daemon config.
    pub fn new(
        model: &'a dyn RobotModel<N>,
        limits: JointLimits<N>,
        config: ValidationConfig,
    ) -> Self {
        Self {
            model,
            limits,
            config,
        }
    }

    pub fn config(&self) -> &ValidationConfig {
        &self.config
    }

    pub fn limits(&self) -> &JointLimits<N> {
        &self.limits
    }

    /// Validates `waypoints` for a robot currently at `q_now` and builds the trajectory
    /// (`reach = "strict"`: every task pose must be reachable).
    pub fn validate(
        &self,
        id: u64,
        waypoints: &Waypoints,
        q_now: &JVec<N>,
    ) -> Result<Trajectory<N>, TrajectoryError> {
        self.validate_with_reach(id, waypoints, q_now, ReachPolicy::Strict)
    }

    /// Same under a declared reach policy. `boundary` applies to spatial task-space
    /// trajectories only (a joint trajectory has no pose to be out of reach, and planar
    /// trajectories are checked against their workspace ring: both rejected as `malformed`).
    pub fn validate_with_reach(
        &self,
        id: u64,
        waypoints: &Waypoints,
        q_now: &JVec<N>,
        reach: ReachPolicy,
    ) -> Result<Trajectory<N>, TrajectoryError> {
        match (waypoints, reach) {
            (Waypoints::Joint(p), ReachPolicy::Strict) => self.validate_joint(id, p, q_now),
            (Waypoints::Joint(_), ReachPolicy::Boundary) => Err(TrajectoryError::Malformed {
                point: None,
                joint: None,
                message: "reach = boundary applies to task-space trajectories only (joint positions are always reachable)".into(),
            }),
            (Waypoints::Task(p), reach) => {
                self.refuse_spatial_on_planar()?;
                self.validate_task_with_reach(id, p, q_now, reach)
            }
            (Waypoints::Planar(p), ReachPolicy::Strict) => self.validate_planar(id, p, q_now),
            (Waypoints::Planar(_), ReachPolicy::Boundary) => Err(TrajectoryError::Malformed {
                point: None,
                joint: None,
                message: "reach = boundary applies to spatial task-space trajectories only (planar trajectories are checked against the workspace ring)".into(),
            }),
        }
    }

    fn check_count(&self, n: usize) -> Result<(), TrajectoryError> {
        if n == 0 {
            return Err(TrajectoryError::Empty);
        }
        if n > self.config.max_points {
            return Err(TrajectoryError::TooManyPoints {
                point: self.config.max_points,
                count: n,
                limit: self.config.max_points,
            });
        }
        Ok(())
    }

    pub fn validate_joint(
        &self,
        id: u64,
        pts: &[JointWaypoint],
        q_now: &JVec<N>,
    ) -> Result<Trajectory<N>, TrajectoryError> {
        self.check_count(pts.len())?;
        let has_qd = pts[0].qd.is_some();
        let has_qdd = pts[0].qdd.is_some();
        for (i, p) in pts.iter().enumerate() {
            if p.dof != N {
                return Err(TrajectoryError::JointCount {
                    point: i,
                    got: p.dof,
                    expected: N,
                });
            }
            self.check_time(i, p.t, if i > 0 { Some(pts[i - 1].t) } else { None })?;
            check_finite_joints::<N>(i, "position", &p.q)?;
            check_presence(i, "velocities", has_qd, p.qd.is_some())?;
            check_presence(i, "accelerations", has_qdd, p.qdd.is_some())?;
            if let Some(v) = &p.qd {
                check_finite_joints::<N>(i, "velocity", v)?;
            }
            if let Some(a) = &p.qdd {
                check_finite_joints::<N>(i, "acceleration", a)?;
            }
        }
        let last = pts.len() - 1;
        for i in [0, last] {
            check_rest(i, Quantity::Velocity, pts[i].qd.as_ref().map(|v| &v[..N]))?;
            check_rest(
                i,
                Quantity::Acceleration,
                pts[i].qdd.as_ref().map(|v| &v[..N]),
            )?;
        }
        for (i, p) in pts.iter().enumerate() {
            self.check_waypoint_limits(i, &p.q, p.qd.as_ref(), p.qdd.as_ref())?;
        }

        let q: Vec<JVec<N>> = pts.iter().map(|p| JVec::from_fn(|j, _| p.q[j])).collect();
        let qd = has_qd.then(|| {
            pts.iter()
                .map(|p| JVec::from_fn(|j, _| p.qd.unwrap_or_default()[j]))
                .collect()
        });
        let qdd = has_qdd.then(|| {
            pts.iter()
                .map(|p| JVec::from_fn(|j, _| p.qdd.unwrap_or_default()[j]))
                .collect()
        });
        let (shift, approach) = self.plan_start(&q[0], q_now, pts[0].t)?;
        let t: Vec<f64> = pts.iter().map(|p| p.t + shift).collect();
        let mut spline = Spline::new(t, q, qd, qdd);
        let mut prepended = 0;
        if approach {
            spline = spline.with_rest_knot_before(0.0, *q_now);
            prepended = 1;
        }
        self.check_shifted_times(spline.times(), prepended)?;
        self.check_interpolated(&spline, prepended, &[])?;
        Ok(Trajectory::from_joint_spline(id, spline).with_prepended(prepended))
    }

    pub fn validate_task(
        &self,
        id: u64,
        pts: &[TaskWaypoint],
        q_now: &JVec<N>,
    ) -> Result<Trajectory<N>, TrajectoryError> {
        self.validate_task_with_reach(id, pts, q_now, ReachPolicy::Strict)
    }

    pub fn validate_task_with_reach(
        &self,
        id: u64,
        pts: &[TaskWaypoint],
        q_now: &JVec<N>,
        reach: ReachPolicy,
    ) -> Result<Trajectory<N>, TrajectoryError> {
        self.check_count(pts.len())?;
        let has_v = pts[0].velocity.is_some();
        let has_a = pts[0].acceleration.is_some();
        let mut orientation = Vec::with_capacity(pts.len());
        for (i, p) in pts.iter().enumerate() {
            self.check_time(i, p.t, if i > 0 { Some(pts[i - 1].t) } else { None })?;
            for (k, &x) in p.position.iter().chain(&p.orientation).enumerate() {
                if !x.is_finite() {
                    return Err(TrajectoryError::NotFinite {
                        point: i,
                        joint: None,
                        quantity: coordinate_name(k),
                        value: x,
                    });
                }
            }
            check_presence(i, "velocities", has_v, p.velocity.is_some())?;
            check_presence(i, "accelerations", has_a, p.acceleration.is_some())?;
            for (quantity, v) in [("velocity", &p.velocity), ("acceleration", &p.acceleration)] {
                if let Some(v) = v {
                    if let Some(&x) = v.iter().find(|x| !x.is_finite()) {
                        return Err(TrajectoryError::NotFinite {
                            point: i,
                            joint: None,
                            quantity,
                            value: x,
                        });
                    }
                }
            }
            let [w, x, y, z] = p.orientation;
            let quat = Quaternion::new(w, x, y, z);
            let norm = quat.norm();
            let tolerance = self.config.quaternion_tolerance;
            if !(norm >= 1.0 - tolerance && norm <= 1.0 + tolerance) {
                return Err(TrajectoryError::NotUnitQuaternion {
                    point: i,
                    norm,
                    tolerance: self.config.quaternion_tolerance,
                });
            }
            orientation.push(UnitQuaternion::from_quaternion(quat));
        }
        let last = pts.len() - 1;
        for i in [0, last] {
            check_rest(
                i,
                Quantity::Velocity,
                pts[i].velocity.as_ref().map(|v| &v[..]),
            )?;
            check_rest(
                i,
                Quantity::Acceleration,
                pts[i].acceleration.as_ref().map(|v| &v[..]),
            )?;
        }

        let start_pose = self.model.fk(q_now);
        let (dist, angle) = pose_distance(
            &start_pose,
            &pts[0].position,
            &orientation[0],
            self.model.task_space(),
        );
        let matches =
            dist <= self.config.start_tolerance_m && angle <= self.config.start_tolerance_rad;
        if !matches && self.config.start_policy == StartPolicy::Reject {
            return Err(TrajectoryError::StartPoseMismatch {
                distance: dist,
                angle,
                tolerance_m: self.config.start_tolerance_m,
                tolerance_rad: self.config.start_tolerance_rad,
            });
        }
        // Reachability: IK from the previous solution, starting at the current position.
        let mut solutions: Vec<JVec<N>> = Vec::with_capacity(pts.len() + 1);
        let mut seed = *q_now;
        let mut boundary: Option<BoundaryReach> = None;
        // Per client point: its joint companion is a projection (reach = boundary).
        let mut projected = vec![false; pts.len()];
        for (i, p) in pts.iter().enumerate() {
            let target = Isometry3::from_parts(
                Translation3::from(Vector3::from(p.position)),
                orientation[i],
            );
            let q = match solve_ik(self.model, &target, &seed, &self.config.ik) {
                Ok(q) => q,
                Err(f) if reach == ReachPolicy::Strict => {
                    return Err(TrajectoryError::Unreachable {
                        point: i,
                        joint: None,
                        reason: format!(
                            "inverse kinematics did not converge inside the joint limits (position error {:.4} m, orientation error {:.4} rad after {} iterations)",
                            Compact(f.position_error), Compact(f.orientation_error), f.iterations
                        ),
                    })
                }
                Err(_) => {
                    let q = reachable_projection(self.model, &target, &seed);
                    let d = (target.translation.vector - self.model.fk(&q).translation.vector)
                        .norm();
                    if !d.is_finite() {
                        return Err(TrajectoryError::Unreachable {
                            point: i,
                            joint: None,
                            reason: "no reachable projection (reach = boundary): the closest configuration is not finite".into(),
                        });
                    }
                    let b = boundary.get_or_insert(BoundaryReach {
                        first_unreachable: i,
                        unreachable_points: 0,
                        max_distance_m: 0.0,
                        max_distance_point: i,
                        goal_distance_m: 0.0,
                    });
                    b.unreachable_points += 1;
                    if d > b.max_distance_m {
                        b.max_distance_m = d;
                        b.max_distance_point = i;
                    }
                    if i == pts.len() - 1 {
                        b.goal_distance_m = d;
                    }
                    projected[i] = true;
                    q
                }
            };
            solutions.push(q);
            seed = q;
        }

        let (shift, approach) = if matches {
            (0.0, false)
        } else {
            match self.config.start_policy {
                StartPolicy::Reject => {
                    return Err(TrajectoryError::StartPoseMismatch {
                        distance: dist,
                        angle,
                        tolerance_m: self.config.start_tolerance_m,
                        tolerance_rad: self.config.start_tolerance_rad,
                    })
                }
                StartPolicy::Approach => {
                    (self.approach_shift(&solutions[0], q_now, pts[0].t), true)
                }
            }
        };
        let mut t: Vec<f64> = pts.iter().map(|p| p.t + shift).collect();
        let mut position: Vec<Vector3<f64>> =
            pts.iter().map(|p| Vector3::from(p.position)).collect();
        let mut velocity: Option<Vec<Vector3<f64>>> = has_v.then(|| {
            pts.iter()
                .map(|p| Vector3::from(p.velocity.unwrap_or_default()))
                .collect()
        });
        let mut acceleration: Option<Vec<Vector3<f64>>> = has_a.then(|| {
            pts.iter()
                .map(|p| Vector3::from(p.acceleration.unwrap_or_default()))
                .collect()
        });
        let mut prepended = 0;
        if approach {
            t.insert(0, 0.0);
            position.insert(0, start_pose.translation.vector);
            orientation.insert(0, start_pose.rotation);
            solutions.insert(0, *q_now);
            for v in velocity.iter_mut().chain(acceleration.iter_mut()) {
                v.insert(0, Vector3::zeros());
            }
            prepended = 1;
        }
        // Per knot (the approach knot is the current position): under reach = boundary, a
        // projection or a solution inside the hybrid controller's joint-level band
        // (|γ| < μ + δ of any condition): there the controller follows its own replanned
        // joint path, not the IK spline.
        let mut projected_knots = vec![false; prepended];
        if reach == ReachPolicy::Boundary {
            let p = crate::control::tan2004::Tan2004Params::default();
            for (k, is_projection) in projected.iter().enumerate() {
                let g = self
                    .model
                    .singular_conditions(&solutions[k + prepended])
                    .values;
                let joint_level = (0..3).any(|c| g[c].abs() < p.mu[c] + p.delta[c]);
                projected_knots.push(*is_projection || joint_level);
            }
        }
        let traj = Trajectory::from_task_knots(
            id,
            t,
            position,
            velocity,
            acceleration,
            &orientation,
            solutions,
        )
        .map_err(|e| TrajectoryError::Malformed {
            point: None,
            joint: None,
            message: e.to_string(),
        })?;
        self.check_shifted_times(traj.knot_times(), prepended)?;
        check_task_paths_finite(&traj, prepended)?;
        self.check_interpolated(traj.joint_spline(), prepended, &projected_knots)?;
        Ok(traj.with_prepended(prepended).with_boundary(boundary))
    }

    /// Position at the waypoint (exact message of the issue), then given velocities and
    /// accelerations.
    fn check_waypoint_limits(
        &self,
        i: usize,
        q: &[f64; crate::MAX_DOF],
        qd: Option<&[f64; crate::MAX_DOF]>,
        qdd: Option<&[f64; crate::MAX_DOF]>,
    ) -> Result<(), TrajectoryError> {
        let l = &self.limits;
        for j in 0..N {
            self.check_value(i, j, Quantity::Position, q[j], l.q_min[j], l.q_max[j], None)?;
        }
        if let Some(v) = qd {
            for j in 0..N {
                self.check_value(
                    i,
                    j,
                    Quantity::Velocity,
                    v[j],
                    -l.qd_max[j],
                    l.qd_max[j],
                    None,
                )?;
            }
        }
        if let Some(a) = qdd {
            for j in 0..N {
                self.check_value(
                    i,
                    j,
                    Quantity::Acceleration,
                    a[j],
                    -l.qdd_max[j],
                    l.qdd_max[j],
                    None,
                )?;
            }
        }
        Ok(())
    }

    fn check_value(
        &self,
        point: usize,
        j: usize,
        quantity: Quantity,
        value: f64,
        min: f64,
        max: f64,
        between: Option<Between>,
    ) -> Result<(), TrajectoryError> {
        let slack_lo = LIMIT_SLACK * (1.0 + min.abs());
        let slack_hi = LIMIT_SLACK * (1.0 + max.abs());
        // Written so that a NaN value (or limit) fails the check.
        if !(value >= min - slack_lo && value <= max + slack_hi) {
            return Err(TrajectoryError::Limit {
                point,
                joint: j + 1,
                quantity,
                value,
                min,
                max,
                between,
            });
        }
        Ok(())
    }

    /// How much later than submitted the client's points run (approach needed) and whether an
    /// approach segment is needed at all.
    fn plan_start(
        &self,
        q0: &JVec<N>,
        q_now: &JVec<N>,
        t0: f64,
    ) -> Result<(f64, bool), TrajectoryError> {
        let worst = (0..N).max_by(|&a, &b| {
            (q0[a] - q_now[a])
                .abs()
                .total_cmp(&(q0[b] - q_now[b]).abs())
        });
        let Some(j) = worst else {
            return Ok((0.0, false));
        };
        // NaN (a non-finite current position) is a mismatch, never a match.
        if (0..N).all(|k| (q0[k] - q_now[k]).abs() <= self.config.start_tolerance) {
            return Ok((0.0, false));
        }
        match self.config.start_policy {
            StartPolicy::Reject => Err(TrajectoryError::StartMismatch {
                joint: j + 1,
                start: q0[j],
                current: q_now[j],
                tolerance: self.config.start_tolerance,
            }),
            StartPolicy::Approach => Ok((self.approach_shift(q0, q_now, t0), true)),
        }
    }

    /// Shift of the client's times so that the approach segment from `q_now` to `q0` stays
    /// within `approach_limit_fraction` of the velocity and acceleration limits. A
    /// rest-to-rest quintic over `T` peaks at `1.875 d / T` velocity and `5.7735 d / T^2`
    /// acceleration.
    fn approach_shift(&self, q0: &JVec<N>, q_now: &JVec<N>, t0: f64) -> f64 {
        let f = self.config.approach_limit_fraction;
        let mut duration = self.config.approach_min_duration;
        for j in 0..N {
            let d = (q0[j] - q_now[j]).abs();
            let v = f * self.limits.qd_max[j];
            let a = f * self.limits.qdd_max[j];
            if v.is_finite() && v > 0.0 {
                duration = duration.max(1.875 * d / v);
            }
            if a.is_finite() && a > 0.0 {
                duration = duration.max((5.7735 * d / a).sqrt());
            }
        }
        (duration - t0).max(0.0)
    }

    /// The segment bounds where the daemon moved the client's times: the approach segment
    /// (knot 0 to knot 1) and the end of the shifted trajectory.
    fn check_shifted_times(&self, times: &[f64], prepended: usize) -> Result<(), TrajectoryError> {
        if prepended > 0 && times.len() > prepended {
            let h = times[prepended] - times[prepended - 1];
            self.check_segment(0, h, true)?;
        }
        let last = times.len() - 1;
        let t = times[last];
        if !(t >= 0.0 && t <= self.config.max_duration) {
            return Err(TrajectoryError::DurationTooLong {
                point: last - prepended.min(last),
                t,
                max: self.config.max_duration,
            });
        }
        Ok(())
    }

    /// Time of point `i`: finite, `>= 0`, not beyond `max_duration`, after the previous
    /// point's by a segment within the duration bounds.
    fn check_time(&self, i: usize, t: f64, previous: Option<f64>) -> Result<(), TrajectoryError> {
        if !t.is_finite() {
            return Err(TrajectoryError::NotFinite {
                point: i,
                joint: None,
                quantity: "time",
                value: t,
            });
        }
        if t < 0.0 {
            return Err(TrajectoryError::NegativeTime { point: i, t });
        }
        if !(t >= 0.0 && t <= self.config.max_duration) {
            return Err(TrajectoryError::DurationTooLong {
                point: i,
                t,
                max: self.config.max_duration,
            });
        }
        if let Some(previous) = previous {
            if !(previous.is_finite() && t > previous) {
                return Err(TrajectoryError::TimeNotIncreasing {
                    point: i,
                    t,
                    previous,
                });
            }
            self.check_segment(i, t - previous, false)?;
        }
        Ok(())
    }

    /// Duration `h` of the segment ending at client point `point` (or of the approach).
    fn check_segment(&self, point: usize, h: f64, approach: bool) -> Result<(), TrajectoryError> {
        let min = self.config.min_segment_duration;
        let max = self.config.max_segment_duration;
        let (lo, hi) = (min * (1.0 - DURATION_SLACK), max * (1.0 + DURATION_SLACK));
        if h >= lo && h <= hi {
            return Ok(());
        }
        // NaN (not possible from finite, increasing times) counts as too short.
        if h > hi {
            return Err(TrajectoryError::SegmentTooLong {
                point,
                duration: h,
                max,
                approach,
            });
        }
        Err(TrajectoryError::SegmentTooShort {
            point,
            duration: h,
            min,
            approach,
        })
    }

    /// Every segment of the interpolated joint path: finite (coefficients and a bound of
    /// each derivative over the segment), then the limits at the exact polynomial extrema.
    ///
    /// `projected[k]` (empty: none) marks knots of a reach = boundary trajectory that are a
    /// projection or inside the hybrid controller's joint-level band: on a segment touching
    /// one, or next to one, only the position limits are checked. There the IK path's rates
    /// are not a motion anyone follows: it runs into the stretched-arm singularity, where
    /// `dq/dx` is unbounded (the Fig. 4 line at full speed demands 11.6 rad/s² of joint 3 at
    /// x = 0.804 m, limit 10), and the controller that drives to the boundary (hybrid, Ω2)
    /// follows its own replanned joint path there, planned within
    /// `replan_velocity_fraction` / `replan_acceleration_fraction` of these same limits.
    fn check_interpolated(
        &self,
        spline: &Spline<N>,
        prepended: usize,
        projected: &[bool],
    ) -> Result<(), TrajectoryError> {
        let l = &self.limits;
        let times = spline.times();
        for i in 0..times.len().saturating_sub(1) {
            let approach = i < prepended;
            // The interpolator picks a knot's rates from its neighbours, so the segments
            // next to a projected knot carry its rates too.
            let at_projection =
                (i.saturating_sub(1)..=i + 2).any(|k| projected.get(k).copied().unwrap_or(false));
            let point = i.saturating_sub(prepended);
            for j in 0..N {
                let (h, c) = spline.coefficients(i, j);
                if let Some((quantity, value)) = segment_not_finite(&c, h) {
                    return Err(TrajectoryError::InterpolationNotFinite {
                        point,
                        joint: Some(j + 1),
                        quantity,
                        value,
                        approach,
                    });
                }
                let dc = poly_derivative(&c);
                let ddc = poly_derivative(&dc);
                let checks = [
                    (Quantity::Position, &c, l.q_min[j], l.q_max[j]),
                    (Quantity::Velocity, &dc, -l.qd_max[j], l.qd_max[j]),
                    (Quantity::Acceleration, &ddc, -l.qdd_max[j], l.qdd_max[j]),
                ];
                for (quantity, poly, min, max) in checks {
                    if at_projection && quantity != Quantity::Position {
                        continue;
                    }
                    let (lo, s_lo, hi, s_hi) = poly_extrema(poly, h);
                    // Unreachable after `segment_not_finite`; kept so that no extremum can
                    // ever pass the limit check as NaN.
                    if let Some(&value) = [lo, hi].iter().find(|v| !v.is_finite()) {
                        return Err(TrajectoryError::InterpolationNotFinite {
                            point,
                            joint: Some(j + 1),
                            quantity: quantity.name(),
                            value,
                            approach,
                        });
                    }
                    let (value, s) = if lo < min { (lo, s_lo) } else { (hi, s_hi) };
                    let at_knot = s <= 0.0 || s >= h;
                    // A violation exactly at a client waypoint is reported as at that point.
                    let (point, between) = match (at_knot, approach) {
                        (true, _) if s >= h => (i + 1 - prepended.min(i + 1), None),
                        (true, false) => (point, None),
                        _ => (
                            point,
                            Some(Between {
                                t: times[i] + s,
                                approach,
                            }),
                        ),
                    };
                    self.check_value(point, j, quantity, value, min, max, between)?;
                }
            }
        }
        Ok(())
    }
}

/// The configuration closest to an unreachable `target`, from `seed`: the IK the hybrid
/// controller replans into joint level with, with its default settings
/// (`Tan2004Params::{w1, w2, ik_iterations, ik_tolerance}`: Tan 2004 step
/// `dq = w1 (w1 JᵀJ + w2 I)⁻¹ Jᵀ dx`, Levenberg-Marquardt damping schedule), so that the path
/// the validator checks is the one the controller drives to: for the PUMA's boundary the
/// stretched arm pointing at the target.
fn reachable_projection<const N: usize>(
    model: &dyn RobotModel<N>,
    target: &Isometry3<f64>,
    seed: &JVec<N>,
) -> JVec<N> {
    let p = crate::control::tan2004::Tan2004Params::default();
    crate::control::tan2004::replanning::dls_inverse_kinematics(
        model,
        seed,
        target,
        p.w1,
        p.w2,
        p.ik_iterations,
        p.ik_tolerance,
    )
}

/// The task position spline and the orientation angle spline of a task trajectory: finite
/// on every segment (client-given velocities and accelerations shape the position spline and
/// have no limits of their own).
fn check_task_paths_finite<const N: usize>(
    traj: &Trajectory<N>,
    prepended: usize,
) -> Result<(), TrajectoryError> {
    let Some((position, orientation)) = traj.task_splines() else {
        return Ok(());
    };
    let found = position
        .first_not_finite()
        .map(|(i, d, q, v)| (i, Some(d + 1), q, v))
        .or_else(|| {
            orientation
                .first_not_finite()
                .map(|(i, _, q, v)| (i, None, q, v))
        });
    match found {
        Some((i, joint, quantity, value)) => Err(TrajectoryError::InterpolationNotFinite {
            point: i.saturating_sub(prepended),
            joint,
            quantity,
            value,
            approach: i < prepended,
        }),
        None => Ok(()),
    }
}

fn coordinate_name(k: usize) -> &'static str {
    match TASK_COORDINATES.get(k) {
        Some(&"x") => "coordinate x",
        Some(&"y") => "coordinate y",
        Some(&"z") => "coordinate z",
        Some(&"qw") => "coordinate qw",
        Some(&"qx") => "coordinate qx",
        Some(&"qy") => "coordinate qy",
        _ => "coordinate qz",
    }
}

fn check_finite_joints<const N: usize>(
    i: usize,
    quantity: &'static str,
    v: &[f64; crate::MAX_DOF],
) -> Result<(), TrajectoryError> {
    match v[..N].iter().position(|x| !x.is_finite()) {
        Some(j) => Err(TrajectoryError::NotFinite {
            point: i,
            joint: Some(j + 1),
            quantity,
            value: v[j],
        }),
        None => Ok(()),
    }
}

fn check_presence(i: usize, what: &str, first: bool, this: bool) -> Result<(), TrajectoryError> {
    if first == this {
        return Ok(());
    }
    let message = if first {
        format!("point {i}: {what} given for point 0 but not for this point (give them for every point or none)")
    } else {
        format!("point {i}: {what} given for this point but not for point 0 (give them for every point or none)")
    };
    Err(TrajectoryError::Malformed {
        point: Some(i),
        joint: None,
        message,
    })
}

fn check_rest(i: usize, quantity: Quantity, values: Option<&[f64]>) -> Result<(), TrajectoryError> {
    if let Some(values) = values {
        if let Some((j, &value)) = values.iter().enumerate().find(|(_, v)| **v != 0.0) {
            return Err(TrajectoryError::NotAtRest {
                point: i,
                joint: j + 1,
                quantity,
                value,
            });
        }
    }
    Ok(())
}

/// Position and orientation distance between a pose and a waypoint, in the robot's task
/// coordinates.
fn pose_distance(
    pose: &Isometry3<f64>,
    p: &[f64; 3],
    q: &UnitQuaternion<f64>,
    space: TaskSpace,
) -> (f64, f64) {
    let d = Vector3::from(*p) - pose.translation.vector;
    let r = (q * pose.rotation.inverse()).scaled_axis();
    match space {
        TaskSpace::Spatial => (d.norm(), r.norm()),
        TaskSpace::Planar { orientation } => {
            (d[0].hypot(d[1]), if orientation { r[2].abs() } else { 0.0 })
        }
    }
}
