//! Why a trajectory was rejected.
//!
//! Numbering in messages and in the `point` / `joint` fields: **points are 0-based** (the
//! index into the submitted waypoint list: the first data row of a CSV file is point 0, as
//! is the first element of a JSON `points` array); **joints are 1-based** (joint 1 is the
//! base joint, matching the `q1 ... qn` column names and the robotics convention). For
//! task-space points the `joint` field carries the 1-based coordinate (1..7 = x, y, z, qw,
//! qx, qy, qz) where a coordinate is at fault.

use thiserror::Error;

/// Stable numeric rejection codes (sent on the wire as `u16`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[repr(u16)]
pub enum RejectCode {
    Empty = 1,
    TooManyPoints = 2,
    NotFinite = 3,
    NegativeTime = 4,
    TimeNotIncreasing = 5,
    JointCount = 6,
    PositionLimit = 7,
    VelocityLimit = 8,
    AccelerationLimit = 9,
    Unreachable = 10,
    StartMismatch = 11,
    NotUnitQuaternion = 12,
    NotAtRest = 13,
    Malformed = 14,
    UnsupportedSpace = 15,
    Busy = 16,
    UnknownController = 17,
    Internal = 18,
    /// The plant is not answering (`plant_lost`): there is nothing to execute a trajectory on.
    PlantLost = 23,
    /// The daemon is in a fault hold (`nonfinite_torque`, `bad_state`): resume first.
    FaultHold = 24,
    /// A hold, a cancel or a newer submission arrived while this submission was still being
    /// validated; nothing of it was executed.
    Superseded = 25,
}

impl RejectCode {
    /// Stable snake_case name (used in JSON output).
    pub fn name(self) -> &'static str {
        match self {
            RejectCode::Empty => "empty",
            RejectCode::TooManyPoints => "too_many_points",
            RejectCode::NotFinite => "not_finite",
            RejectCode::NegativeTime => "negative_time",
            RejectCode::TimeNotIncreasing => "time_not_increasing",
            RejectCode::JointCount => "joint_count",
            RejectCode::PositionLimit => "position_limit",
            RejectCode::VelocityLimit => "velocity_limit",
            RejectCode::AccelerationLimit => "acceleration_limit",
            RejectCode::Unreachable => "unreachable",
            RejectCode::StartMismatch => "start_mismatch",
            RejectCode::NotUnitQuaternion => "not_unit_quaternion",
            RejectCode::NotAtRest => "not_at_rest",
            RejectCode::Malformed => "malformed",
            RejectCode::UnsupportedSpace => "unsupported_space",
            RejectCode::Busy => "busy",
            RejectCode::UnknownController => "unknown_controller",
            RejectCode::Internal => "internal",
            RejectCode::PlantLost => "plant_lost",
            RejectCode::FaultHold => "fault_hold",
            RejectCode::Superseded => "superseded",
        }
    }

    pub fn from_u16(v: u16) -> Option<Self> {
        use RejectCode::*;
        const ALL: [RejectCode; 21] = [
            Empty,
            TooManyPoints,
            NotFinite,
            NegativeTime,
            TimeNotIncreasing,
            JointCount,
            PositionLimit,
            VelocityLimit,
            AccelerationLimit,
            Unreachable,
            StartMismatch,
            NotUnitQuaternion,
            NotAtRest,
            Malformed,
            UnsupportedSpace,
            Busy,
            UnknownController,
            Internal,
            PlantLost,
            FaultHold,
            Superseded,
        ];
        ALL.into_iter().find(|c| *c as u16 == v)
    }
}

/// Which kinematic quantity broke a limit.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Quantity {
    Position,
    Velocity,
    Acceleration,
}

impl Quantity {
    pub fn name(self) -> &'static str {
        match self {
            Quantity::Position => "position",
            Quantity::Velocity => "velocity",
            Quantity::Acceleration => "acceleration",
        }
    }

    pub fn unit(self) -> &'static str {
        match self {
            Quantity::Position => "rad",
            Quantity::Velocity => "rad/s",
            Quantity::Acceleration => "rad/s^2",
        }
    }
}

/// Where between waypoints a limit was broken (absent when it is broken at a waypoint).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Between {
    /// Time from trajectory start, s.
    pub t: f64,
    /// In the approach segment the daemon prepended (from the current position to point 0).
    pub approach: bool,
}

/// Suffix naming where along the interpolated path a violation happens.
fn between_suffix(point: &usize, between: &Option<Between>) -> String {
    match between {
        Some(b) if b.approach => format!(
            " at t = {:.3} s, in the approach segment before point 0",
            b.t
        ),
        Some(b) => format!(
            " at t = {:.3} s, between points {} and {}",
            b.t,
            point,
            point + 1
        ),
        None => String::new(),
    }
}

fn joint_label(joint: &Option<usize>) -> String {
    match joint {
        Some(j) => format!(", joint {j}"),
        None => String::new(),
    }
}

/// A rejected trajectory. `point` is 0-based, `joint` 1-based (see the module docs).
#[derive(Clone, Debug, PartialEq, Error)]
pub enum TrajectoryError {
    #[error("trajectory has no points")]
    Empty,
    #[error("point {point}: trajectory has {count} points, the limit is {limit}")]
    TooManyPoints {
        point: usize,
        count: usize,
        limit: usize,
    },
    #[error(
        "point {point}{}: {quantity} is {value}, not a finite number",
        joint_label(joint)
    )]
    NotFinite {
        point: usize,
        joint: Option<usize>,
        quantity: &'static str,
        value: f64,
    },
    #[error("point {point}: time {t:.3} s is before the trajectory start (0)")]
    NegativeTime { point: usize, t: f64 },
    #[error("point {point}: time {t:.3} s is not after the previous point's {previous:.3} s")]
    TimeNotIncreasing { point: usize, t: f64, previous: f64 },
    #[error("point {point}: {got} joint values, the robot has {expected} joints")]
    JointCount {
        point: usize,
        got: usize,
        expected: usize,
    },
    #[error(
        "point {point}, joint {joint}: {} {value:.3} {} beyond limit [{min:.3}, {max:.3}]{}",
        quantity.name(), quantity.unit(), between_suffix(point, between)
    )]
    Limit {
        point: usize,
        joint: usize,
        quantity: Quantity,
        value: f64,
        min: f64,
        max: f64,
        between: Option<Between>,
    },
    #[error("point {point}: pose unreachable: {reason}")]
    Unreachable {
        point: usize,
        joint: Option<usize>,
        reason: String,
    },
    #[error(
        "point 0, joint {joint}: start position {start:.3} rad is {:.3} rad from the current position {current:.3} rad (tolerance {tolerance:.3})",
        (start - current).abs()
    )]
    StartMismatch {
        joint: usize,
        start: f64,
        current: f64,
        tolerance: f64,
    },
    #[error(
        "point 0: start pose is {distance:.3} m / {angle:.3} rad from the current pose (tolerance {tolerance_m:.3} m / {tolerance_rad:.3} rad)"
    )]
    StartPoseMismatch {
        distance: f64,
        angle: f64,
        tolerance_m: f64,
        tolerance_rad: f64,
    },
    #[error("point {point}: orientation quaternion has norm {norm:.6}, expected a unit quaternion (tolerance {tolerance:e})")]
    NotUnitQuaternion {
        point: usize,
        norm: f64,
        tolerance: f64,
    },
    #[error("point {point}, joint {joint}: {} must be 0 at the {} point, got {value:.3}", quantity.name(), if *point == 0 { "first" } else { "last" })]
    NotAtRest {
        point: usize,
        joint: usize,
        quantity: Quantity,
        value: f64,
    },
    #[error("{message}")]
    Malformed {
        point: Option<usize>,
        joint: Option<usize>,
        message: String,
    },
    #[error("{0}")]
    UnsupportedSpace(String),
}

impl TrajectoryError {
    pub fn code(&self) -> RejectCode {
        use TrajectoryError::*;
        match self {
            Empty => RejectCode::Empty,
            TooManyPoints { .. } => RejectCode::TooManyPoints,
            NotFinite { .. } => RejectCode::NotFinite,
            NegativeTime { .. } => RejectCode::NegativeTime,
            TimeNotIncreasing { .. } => RejectCode::TimeNotIncreasing,
            JointCount { .. } => RejectCode::JointCount,
            Limit {
                quantity: Quantity::Position,
                ..
            } => RejectCode::PositionLimit,
            Limit {
                quantity: Quantity::Velocity,
                ..
            } => RejectCode::VelocityLimit,
            Limit {
                quantity: Quantity::Acceleration,
                ..
            } => RejectCode::AccelerationLimit,
            Unreachable { .. } => RejectCode::Unreachable,
            StartMismatch { .. } | StartPoseMismatch { .. } => RejectCode::StartMismatch,
            NotUnitQuaternion { .. } => RejectCode::NotUnitQuaternion,
            NotAtRest { .. } => RejectCode::NotAtRest,
            Malformed { .. } => RejectCode::Malformed,
            UnsupportedSpace(_) => RejectCode::UnsupportedSpace,
        }
    }

    /// 0-based waypoint index at fault, if any.
    pub fn point(&self) -> Option<usize> {
        use TrajectoryError::*;
        match self {
            Empty | UnsupportedSpace(_) => None,
            TooManyPoints { point, .. }
            | NotFinite { point, .. }
            | NegativeTime { point, .. }
            | TimeNotIncreasing { point, .. }
            | JointCount { point, .. }
            | Limit { point, .. }
            | Unreachable { point, .. }
            | NotUnitQuaternion { point, .. }
            | NotAtRest { point, .. } => Some(*point),
            StartMismatch { .. } | StartPoseMismatch { .. } => Some(0),
            Malformed { point, .. } => *point,
        }
    }

    /// 1-based joint (or task coordinate) at fault, if any.
    pub fn joint(&self) -> Option<usize> {
        use TrajectoryError::*;
        match self {
            NotFinite { joint, .. } | Unreachable { joint, .. } | Malformed { joint, .. } => *joint,
            Limit { joint, .. } | StartMismatch { joint, .. } | NotAtRest { joint, .. } => {
                Some(*joint)
            }
            _ => None,
        }
    }
}
