//! Waypoints as submitted by clients (before validation).

use crate::MAX_DOF;

/// Which space a trajectory's waypoints live in.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
#[repr(u8)]
pub enum Space {
    /// Joint positions, rad (m for prismatic joints).
    #[default]
    Joint = 0,
    /// End-effector pose in the base frame: position (m) and unit quaternion (w, x, y, z).
    Task = 1,
    /// End-effector position in the base x-y plane (m), for robots whose task space is
    /// planar ([`crate::model::TaskSpace::Planar`], e.g. elbow2).
    Planar = 2,
}

impl Space {
    pub fn name(self) -> &'static str {
        match self {
            Space::Joint => "joint",
            Space::Task => "task",
            Space::Planar => "planar",
        }
    }
}

/// One joint-space waypoint. `dof` entries of each array are used; the validator checks
/// `dof` against the robot's joint count. Velocities and accelerations are optional: when
/// absent for *every* point the interpolator chooses them (see [`super::Spline`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointWaypoint {
    /// Time from trajectory start, s.
    pub t: f64,
    pub dof: usize,
    pub q: [f64; MAX_DOF],
    pub qd: Option<[f64; MAX_DOF]>,
    pub qdd: Option<[f64; MAX_DOF]>,
}

impl JointWaypoint {
    /// A waypoint with positions only.
    pub fn new(t: f64, q: &[f64]) -> Self {
        let mut arr = [0.0; MAX_DOF];
        let dof = q.len().min(MAX_DOF);
        arr[..dof].copy_from_slice(&q[..dof]);
        // A slice longer than MAX_DOF is recorded as such so the validator can reject it.
        Self {
            t,
            dof: q.len(),
            q: arr,
            qd: None,
            qdd: None,
        }
    }
}

/// One task-space waypoint: end-effector position and orientation in the base frame.
/// Optional linear velocity and acceleration shape the position spline; the orientation's
/// timing always comes from the interpolator (see [`super::OrientationPath`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TaskWaypoint {
    /// Time from trajectory start, s.
    pub t: f64,
    /// Position, m.
    pub position: [f64; 3],
    /// Unit quaternion `(w, x, y, z)`.
    pub orientation: [f64; 4],
    /// Linear velocity, m/s.
    pub velocity: Option<[f64; 3]>,
    /// Linear acceleration, m/s^2.
    pub acceleration: Option<[f64; 3]>,
}

impl TaskWaypoint {
    pub fn new(t: f64, position: [f64; 3], orientation: [f64; 4]) -> Self {
        Self {
            t,
            position,
            orientation,
            velocity: None,
            acceleration: None,
        }
    }
}

/// One planar task-space waypoint: end-effector position in the base x-y plane. Optional
/// velocity and acceleration shape the position spline, as for [`TaskWaypoint`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlanarWaypoint {
    /// Time from trajectory start, s.
    pub t: f64,
    /// Position (x, y), m.
    pub position: [f64; 2],
    /// Velocity (vx, vy), m/s.
    pub velocity: Option<[f64; 2]>,
    /// Acceleration (ax, ay), m/s^2.
    pub acceleration: Option<[f64; 2]>,
}

impl PlanarWaypoint {
    pub fn new(t: f64, position: [f64; 2]) -> Self {
        Self {
            t,
            position,
            velocity: None,
            acceleration: None,
        }
    }
}

/// A submitted trajectory, before validation.
#[derive(Clone, Debug, PartialEq)]
pub enum Waypoints {
    Joint(Vec<JointWaypoint>),
    Task(Vec<TaskWaypoint>),
    Planar(Vec<PlanarWaypoint>),
}

impl Waypoints {
    pub fn len(&self) -> usize {
        match self {
            Waypoints::Joint(p) => p.len(),
            Waypoints::Task(p) => p.len(),
            Waypoints::Planar(p) => p.len(),
        }
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    pub fn space(&self) -> Space {
        match self {
            Waypoints::Joint(_) => Space::Joint,
            Waypoints::Task(_) => Space::Task,
            Waypoints::Planar(_) => Space::Planar,
        }
    }
}
