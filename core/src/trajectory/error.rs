//! Why a trajectory was rejected.
//!
//! Numbering in messages and in the `point` / `joint` fields: **points are 0-based** (the
//! index into the submitted waypoint list: the first data row of a CSV file is point 0, as
//! is the first element of a JSON `points` array); **joints are 1-based** (joint 1 is the
//! base joint, matching the `q1 ... qn` column names and the robotics convention). For
//! task-space points the `joint` field carries the 1-based coordinate (1..7 = x, y, z, qw,
//! qx, qy, qz) where a coordinate is at fault.

use super::number::Compact;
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
    /// A segment shorter than `[trajectory] min_segment_duration` (the control period by
    /// default): the loop would see a step of the reference.
    SegmentTooShort = 19,
    /// A segment longer than `[trajectory] max_segment_duration`.
    SegmentTooLong = 20,
    /// A point later than `[trajectory] max_duration`.
    DurationTooLong = 21,
    /// The interpolated path (a quintic coefficient or extremum) is not finite.
    InterpolationNotFinite = 22,
    /// The plant is not answering (`plant_lost`): there is nothing to execute a trajectory on.
    PlantLost = 23,
    /// The daemon is in a fault hold (`nonfinite_torque`, `bad_state`): resume first.
    FaultHold = 24,
    /// A hold, a cancel or a newer submission arrived while this submission was still being
    /// validated; nothing of it was executed.
    Superseded = 25,
    /// The compliance controller's sufficient stability condition (14) (Kazerooni 1990) does
    /// not hold along the interpolated path (`[controllers.compliance] bound = "reject"`).
    ComplianceBound = 26,
    /// The client is read-only (`[access] read_only_groups`): it may read and hold, not
    /// command (protocol 4). 35: 27..=34 are reserved for other components.
    ReadOnly = 35,
    /// A `SetObstacles` request with an obstacle that is not finite or not 0 < r < R, or
    /// more than `armd_core::wire::MAX_OBSTACLES` of them (issue 13).
    InvalidObstacle = 36,
    /// A `SetObstacles` request while the active controller has no obstacle subtask (only
    /// the HyRiSo laws have one).
    NoObstacleSubtask = 37,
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
            RejectCode::SegmentTooShort => "segment_too_short",
            RejectCode::SegmentTooLong => "segment_too_long",
            RejectCode::DurationTooLong => "duration_too_long",
            RejectCode::InterpolationNotFinite => "interpolation_not_finite",
            RejectCode::PlantLost => "plant_lost",
            RejectCode::FaultHold => "fault_hold",
            RejectCode::Superseded => "superseded",
            RejectCode::ComplianceBound => "compliance_bound",
            RejectCode::ReadOnly => "read_only",
            RejectCode::InvalidObstacle => "invalid_obstacle",
            RejectCode::NoObstacleSubtask => "no_obstacle_subtask",
        }
    }

    pub fn from_u16(v: u16) -> Option<Self> {
        use RejectCode::*;
        const ALL: [RejectCode; 29] = [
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
            SegmentTooShort,
            SegmentTooLong,
            DurationTooLong,
            InterpolationNotFinite,
            PlantLost,
            FaultHold,
            Superseded,
            ComplianceBound,
            ReadOnly,
            InvalidObstacle,
            NoObstacleSubtask,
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
            Compact(b.t)
        ),
        Some(b) => format!(
            " at t = {:.3} s, between points {} and {}",
            Compact(b.t),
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

/// The segment that ends at client point `point`: from the previous point, or the approach
/// segment the daemon prepended.
fn segment_label(point: &usize, approach: &bool) -> String {
    if *approach {
        "the approach segment before it".into()
    } else {
        format!("the segment from point {}", point.saturating_sub(1))
    }
}

/// Where along the path an interpolated value is not finite (the segment starting at `point`).
fn segment_of(point: &usize, approach: &bool) -> String {
    if *approach {
        "in the approach segment before point 0".into()
    } else {
        format!("between points {} and {}", point, point + 1)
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
        "point {point}{}: {quantity} is {:.3}, not a finite number",
        joint_label(joint), Compact(*value)
    )]
    NotFinite {
        point: usize,
        joint: Option<usize>,
        quantity: &'static str,
        value: f64,
    },
    #[error("point {point}: time {:.3} s is before the trajectory start (0)", Compact(*t))]
    NegativeTime { point: usize, t: f64 },
    #[error(
        "point {point}: time {:.3} s is not after the previous point's {:.3} s",
        Compact(*t), Compact(*previous)
    )]
    TimeNotIncreasing { point: usize, t: f64, previous: f64 },
    /// The segment ending at `point` is shorter than the configured minimum.
    #[error(
        "point {point}: {} lasts {:.3} s, shorter than the minimum segment duration {} s ([trajectory] min_segment_duration)",
        segment_label(point, approach), Compact(*duration), Compact(*min)
    )]
    SegmentTooShort {
        point: usize,
        duration: f64,
        min: f64,
        /// The segment is the approach the daemon prepended before point 0.
        approach: bool,
    },
    /// The segment ending at `point` is longer than the configured maximum.
    #[error(
        "point {point}: {} lasts {:.3} s, longer than the maximum segment duration {} s ([trajectory] max_segment_duration)",
        segment_label(point, approach), Compact(*duration), Compact(*max)
    )]
    SegmentTooLong {
        point: usize,
        duration: f64,
        max: f64,
        approach: bool,
    },
    /// Point `point` comes later than the longest trajectory accepted.
    #[error(
        "point {point}: time {:.3} s is beyond the maximum trajectory duration {} s ([trajectory] max_duration)",
        Compact(*t), Compact(*max)
    )]
    DurationTooLong { point: usize, t: f64, max: f64 },
    /// A quintic coefficient or extremum of the segment starting at `point` is not finite
    /// (overflow of the interpolation).
    #[error(
        "point {point}{}: interpolated {quantity} is {:.3} {}, not a finite number",
        joint_label(joint), Compact(*value), segment_of(point, approach)
    )]
    InterpolationNotFinite {
        point: usize,
        joint: Option<usize>,
        /// `position`, `velocity`, `acceleration` (extrema) or `coefficient k`.
        quantity: &'static str,
        value: f64,
        approach: bool,
    },
    #[error("point {point}: {got} joint values, the robot has {expected} joints")]
    JointCount {
        point: usize,
        got: usize,
        expected: usize,
    },
    #[error(
        "point {point}, joint {joint}: {} {:.3} {} beyond limit [{:.3}, {:.3}]{}",
        quantity.name(), Compact(*value), quantity.unit(), Compact(*min), Compact(*max),
        between_suffix(point, between)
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
        "point 0, joint {joint}: start position {:.3} rad is {:.3} rad from the current position {:.3} rad (tolerance {:.3})",
        Compact(*start), Compact((start - current).abs()), Compact(*current), Compact(*tolerance)
    )]
    StartMismatch {
        joint: usize,
        start: f64,
        current: f64,
        tolerance: f64,
    },
    #[error(
        "point 0: start pose is {:.3} m / {:.3} rad from the current pose (tolerance {:.3} m / {:.3} rad)",
        Compact(*distance), Compact(*angle), Compact(*tolerance_m), Compact(*tolerance_rad)
    )]
    StartPoseMismatch {
        distance: f64,
        angle: f64,
        tolerance_m: f64,
        tolerance_rad: f64,
    },
    #[error(
        "point {point}: orientation quaternion has norm {:.6}, expected a unit quaternion (tolerance {tolerance:e})",
        Compact(*norm)
    )]
    NotUnitQuaternion {
        point: usize,
        norm: f64,
        tolerance: f64,
    },
    #[error(
        "point {point}, joint {joint}: {} must be 0 at the {} point, got {:.3}",
        quantity.name(), if *point == 0 { "first" } else { "last" }, Compact(*value)
    )]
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
    /// Kazerooni's (1990) sufficient condition (14) `σmax(Q) < inf σmin(J Kp⁻¹ Jᵀ)` fails
    /// along the interpolated path; `point` is the client point that starts the segment where
    /// the infimum is (0 in the approach segment), `t` the time there, `q` the joints there.
    #[error(
        "point {point}: compliance bound (14) violated: inf sigma_min(J Kp^-1 J^T) along the path is {inf_sigma_min:.3e} m/N, at t = {:.3} s (sample {sample} of {samples}, every 10 ms), q = {}, not above sigma_max(Q) = {sigma_max_q:.3e} m/N of [controllers.compliance] h0 (margin {:.3}); admissible: h0 < {inf_sigma_min:.3e} m/N (bound = \"warn\" accepts with a warning)",
        Compact(*t), joint_list(q), inf_sigma_min / sigma_max_q
    )]
    ComplianceBound {
        point: usize,
        t: f64,
        sample: usize,
        samples: usize,
        q: Vec<f64>,
        inf_sigma_min: f64,
        sigma_max_q: f64,
    },
}

/// `[a, b] rad` with three decimals.
pub(crate) fn joint_list(q: &[f64]) -> String {
    let parts: Vec<String> = q.iter().map(|v| format!("{:.3}", Compact(*v))).collect();
    format!("[{}] rad", parts.join(", "))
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
            SegmentTooShort { .. } => RejectCode::SegmentTooShort,
            SegmentTooLong { .. } => RejectCode::SegmentTooLong,
            DurationTooLong { .. } => RejectCode::DurationTooLong,
            InterpolationNotFinite { .. } => RejectCode::InterpolationNotFinite,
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
            ComplianceBound { .. } => RejectCode::ComplianceBound,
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
            | SegmentTooShort { point, .. }
            | SegmentTooLong { point, .. }
            | DurationTooLong { point, .. }
            | InterpolationNotFinite { point, .. }
            | JointCount { point, .. }
            | Limit { point, .. }
            | Unreachable { point, .. }
            | NotUnitQuaternion { point, .. }
            | NotAtRest { point, .. }
            | ComplianceBound { point, .. } => Some(*point),
            StartMismatch { .. } | StartPoseMismatch { .. } => Some(0),
            Malformed { point, .. } => *point,
        }
    }

    /// 1-based joint (or task coordinate) at fault, if any.
    pub fn joint(&self) -> Option<usize> {
        use TrajectoryError::*;
        match self {
            NotFinite { joint, .. }
            | InterpolationNotFinite { joint, .. }
            | Unreachable { joint, .. }
            | Malformed { joint, .. } => *joint,
            Limit { joint, .. } | StartMismatch { joint, .. } | NotAtRest { joint, .. } => {
                Some(*joint)
            }
            _ => None,
        }
    }
}
