//! [`Trajectory`]: a validated, preallocated trajectory that the loop samples every cycle.

use super::orientation::OrientationPath;
use super::reach::BoundaryReach;
use super::spline::Spline;
use super::waypoint::Space;
use crate::control::{JointReference, Reference, TaskReference};
use crate::model::JVec;
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3, Vector6};

/// The geometric content of a trajectory.
// Vec headers only (a few hundred bytes); a trajectory is boxed as a whole anyway.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Debug, PartialEq)]
enum Path<const N: usize> {
    Joint(Spline<N>),
    /// Task-space trajectory. `joint` interpolates the inverse-kinematics solutions found at
    /// the waypoints during validation, for controllers that only track joint references.
    Task {
        position: Spline<3>,
        orientation: OrientationPath,
        joint: Spline<N>,
    },
}

/// A trajectory that has passed validation (or was built by the daemon itself, such as a
/// hold). Time `t` is seconds since the trajectory started executing; before its first
/// point's time the trajectory stands at the first point, after [`Trajectory::duration`] it
/// stands at the goal.
///
/// All memory is allocated at construction; [`Trajectory::sample`],
/// [`Trajectory::sample_joint`] and [`Trajectory::goal`] never allocate, lock or fail and may
/// be called from the real-time loop.
///
/// ```
/// use armd_core::control::Reference;
/// use armd_core::model::JVec;
/// use armd_core::trajectory::Trajectory;
///
/// let q0 = JVec::<2>::new(0.0, 0.5);
/// let q1 = JVec::<2>::new(1.0, -0.5);
/// let traj = Trajectory::from_joint_points(7, &[(0.0, q0), (2.0, q1)]).unwrap();
/// assert_eq!(traj.id(), 7);
/// assert_eq!(traj.duration(), 2.0);
/// let Reference::Joint(mid) = traj.sample(1.0) else { unreachable!() };
/// assert!((mid.q[0] - 0.5).abs() < 1e-12); // rest-to-rest quintic is symmetric
/// let Reference::Joint(end) = traj.goal() else { unreachable!() };
/// assert_eq!(end.q, q1);
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct Trajectory<const N: usize> {
    id: u64,
    path: Path<N>,
    /// Number of knots the daemon prepended (approach segment) before the client's point 0.
    prepended: usize,
    /// Set when the trajectory was accepted under `reach = "boundary"` with poses beyond
    /// the workspace: its joint companion is then the reachable projection.
    boundary: Option<BoundaryReach>,
}

/// Structural problems found by the plain constructors (the validator reports these, with
/// more context, before it ever calls them).
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
pub enum BuildError {
    #[error("no points")]
    Empty,
    /// A time or value is not finite, or the segment ending at this point overflows.
    #[error("point {0}: time or value not finite (or the segment to it overflows)")]
    NotFinite(usize),
    #[error("point {0}: time not strictly increasing or negative")]
    BadTime(usize),
    #[error("knot arrays of different lengths")]
    LengthMismatch,
}

fn check_times(t: &[f64]) -> Result<(), BuildError> {
    if t.is_empty() {
        return Err(BuildError::Empty);
    }
    for (i, &ti) in t.iter().enumerate() {
        if !ti.is_finite() {
            return Err(BuildError::NotFinite(i));
        }
        if ti < 0.0 || (i > 0 && ti <= t[i - 1]) {
            return Err(BuildError::BadTime(i));
        }
    }
    Ok(())
}

fn check_finite<const D: usize>(v: &[nalgebra::SVector<f64, D>]) -> Result<(), BuildError> {
    match v.iter().position(|x| x.iter().any(|c| !c.is_finite())) {
        Some(i) => Err(BuildError::NotFinite(i)),
        None => Ok(()),
    }
}

impl<const N: usize> Trajectory<N> {
    /// A joint-space trajectory through `(time from start, position)` points; knot velocities
    /// and accelerations are chosen by the interpolator (rest at both ends). Checks structure
    /// only; use [`super::Validator`] for limits and reachability.
    pub fn from_joint_points(id: u64, points: &[(f64, JVec<N>)]) -> Result<Self, BuildError> {
        let t: Vec<f64> = points.iter().map(|p| p.0).collect();
        let q: Vec<JVec<N>> = points.iter().map(|p| p.1).collect();
        Self::from_joint_knots(id, t, q, None, None)
    }

    /// A joint-space trajectory with optional knot velocities and accelerations (each, when
    /// given, one per point).
    pub fn from_joint_knots(
        id: u64,
        t: Vec<f64>,
        q: Vec<JVec<N>>,
        qd: Option<Vec<JVec<N>>>,
        qdd: Option<Vec<JVec<N>>>,
    ) -> Result<Self, BuildError> {
        check_times(&t)?;
        let n = t.len();
        if q.len() != n
            || qd.as_ref().is_some_and(|v| v.len() != n)
            || qdd.as_ref().is_some_and(|v| v.len() != n)
        {
            return Err(BuildError::LengthMismatch);
        }
        check_finite(&q)?;
        if let Some(v) = &qd {
            check_finite(v)?;
        }
        if let Some(v) = &qdd {
            check_finite(v)?;
        }
        // Finite knots can still give a segment that overflows (a 1e-300 s segment divides
        // by h^3 = 0): refuse it here too, not only in the validator.
        let spline = Spline::new(t, q, qd, qdd);
        if let Some((segment, ..)) = spline.first_not_finite() {
            return Err(BuildError::NotFinite(segment + 1));
        }
        Ok(Self {
            id,
            path: Path::Joint(spline),
            prepended: 0,
            boundary: None,
        })
    }

    /// Wraps a joint spline built by the validator.
    pub(crate) fn from_joint_spline(id: u64, spline: Spline<N>) -> Self {
        Self {
            id,
            path: Path::Joint(spline),
            prepended: 0,
            boundary: None,
        }
    }

    /// Standing still at `q` (what the loop runs when there is nothing to do).
    pub fn hold(id: u64, q: JVec<N>) -> Self {
        Self {
            id,
            path: Path::Joint(Spline::constant(q)),
            prepended: 0,
            boundary: None,
        }
    }

    /// A task-space trajectory through poses, with `joint_solutions[i]` the joint
    /// configuration reaching pose `i` (from inverse kinematics). Optional linear knot
    /// velocities/accelerations shape the position spline.
    pub fn from_task_knots(
        id: u64,
        t: Vec<f64>,
        position: Vec<Vector3<f64>>,
        velocity: Option<Vec<Vector3<f64>>>,
        acceleration: Option<Vec<Vector3<f64>>>,
        orientation: &[UnitQuaternion<f64>],
        joint_solutions: Vec<JVec<N>>,
    ) -> Result<Self, BuildError> {
        check_times(&t)?;
        let n = t.len();
        if position.len() != n
            || orientation.len() != n
            || joint_solutions.len() != n
            || velocity.as_ref().is_some_and(|v| v.len() != n)
            || acceleration.as_ref().is_some_and(|v| v.len() != n)
        {
            return Err(BuildError::LengthMismatch);
        }
        check_finite(&position)?;
        check_finite(&joint_solutions)?;
        if let Some(i) = orientation
            .iter()
            .position(|q| q.coords.iter().any(|c| !c.is_finite()))
        {
            return Err(BuildError::NotFinite(i));
        }
        let joint = Spline::new(t.clone(), joint_solutions, None, None);
        let orientation = OrientationPath::new(t.clone(), orientation);
        let position = Spline::new(t, position, velocity, acceleration);
        Ok(Self {
            id,
            path: Path::Task {
                position,
                orientation,
                joint,
            },
            prepended: 0,
            boundary: None,
        })
    }

    /// Records that the first `n` knots were prepended by the daemon (approach segment), so
    /// that client point `i` is knot `i + n`.
    pub(crate) fn with_prepended(mut self, n: usize) -> Self {
        self.prepended = n;
        self
    }

    /// Records what the validator found beyond the workspace (`reach = "boundary"`).
    pub(crate) fn with_boundary(mut self, boundary: Option<BoundaryReach>) -> Self {
        self.boundary = boundary;
        self
    }

    /// What lies beyond the workspace, for a trajectory accepted under `reach = "boundary"`
    /// with unreachable poses (`None` otherwise: every pose is reached by its IK solution).
    /// Then the joint companion ([`Self::sample_joint`], [`Self::goal_joint`]) is the
    /// reachable projection, and [`Self::sample`] / [`Self::goal`] are the commanded poses.
    pub fn boundary_reach(&self) -> Option<&BoundaryReach> {
        self.boundary.as_ref()
    }

    /// Trajectory id assigned by the daemon (0 is reserved for "none").
    pub fn id(&self) -> u64 {
        self.id
    }

    pub fn set_id(&mut self, id: u64) {
        self.id = id;
    }

    /// Joint or task space.
    pub fn space(&self) -> Space {
        match self.path {
            Path::Joint(_) => Space::Joint,
            Path::Task { .. } => Space::Task,
        }
    }

    /// Time of the last point, s since trajectory start.
    pub fn duration(&self) -> f64 {
        match &self.path {
            Path::Joint(s) => s.end_time(),
            Path::Task { position, .. } => position.end_time(),
        }
    }

    /// Number of interpolation knots (client points plus prepended ones).
    pub fn knot_count(&self) -> usize {
        self.knot_times().len()
    }

    /// Knots the daemon prepended before the client's first point.
    pub fn prepended(&self) -> usize {
        self.prepended
    }

    /// Knot times, s.
    pub fn knot_times(&self) -> &[f64] {
        match &self.path {
            Path::Joint(s) => s.times(),
            Path::Task { position, .. } => position.times(),
        }
    }

    /// The joint-space spline (for task trajectories: through the IK solutions).
    pub fn joint_spline(&self) -> &Spline<N> {
        match &self.path {
            Path::Joint(s) => s,
            Path::Task { joint, .. } => joint,
        }
    }

    /// Task trajectories: the position spline and the orientation angle spline.
    pub(crate) fn task_splines(&self) -> Option<(&Spline<3>, &Spline<1>)> {
        match &self.path {
            Path::Joint(_) => None,
            Path::Task {
                position,
                orientation,
                ..
            } => Some((position, orientation.angle_spline())),
        }
    }

    /// Desired motion at `t` s after the start, in the trajectory's own space.
    pub fn sample(&self, t: f64) -> Reference<N> {
        match &self.path {
            Path::Joint(s) => Reference::Joint(joint_reference(s, t)),
            Path::Task {
                position,
                orientation,
                ..
            } => {
                let p = position.sample(t);
                let o = orientation.sample(t);
                Reference::Task(TaskReference {
                    pose: Isometry3::from_parts(Translation3::from(p.p), o.q),
                    twist: Vector6::new(p.v[0], p.v[1], p.v[2], o.omega[0], o.omega[1], o.omega[2]),
                    accel: Vector6::new(p.a[0], p.a[1], p.a[2], o.alpha[0], o.alpha[1], o.alpha[2]),
                })
            }
        }
    }

    /// Desired joint motion at `t` (for task trajectories, the interpolated IK solutions: a
    /// joint-space approximation of the task path, exact at the waypoints).
    pub fn sample_joint(&self, t: f64) -> JointReference<N> {
        joint_reference(self.joint_spline(), t)
    }

    /// The end point, at rest.
    pub fn goal(&self) -> Reference<N> {
        self.sample(f64::INFINITY)
    }

    /// The end point in joint space, at rest.
    pub fn goal_joint(&self) -> JVec<N> {
        self.sample_joint(f64::INFINITY).q
    }
}

fn joint_reference<const N: usize>(s: &Spline<N>, t: f64) -> JointReference<N> {
    let p = s.sample(t);
    JointReference {
        q: p.p,
        qd: p.v,
        qdd: p.a,
    }
}
