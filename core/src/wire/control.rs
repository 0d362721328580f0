//! Clients <-> daemon: the control service `armd/<instance>/control` (iceoryx2
//! request-response).
//!
//! Types of the service (both sides must use exactly these):
//! - request payload: a slice `[ControlPoint]` (empty for commands without points), with
//!   request user header [`ControlRequestHeader`]; the client loans the slice with
//!   `AllocationStrategy::PowerOfTwo`, so one request carries any number of points up to the
//!   daemon's `[trajectory] max_points` (default a million): the daemon compares the slice
//!   length with it before decoding anything, and the client library before loaning;
//! - response payload: a slice `[u8]` holding UTF-8 text (the rejection message, or the JSON
//!   document of `GetConfig`), with response user header [`ControlResponseHeader`].
//!
//! Numbering: `point` is 0-based, `joint` 1-based, -1 when not applicable (see
//! `armd_core::trajectory` error docs).

use iceoryx2::prelude::ZeroCopySend;

use super::{ClientIdentity, PROTOCOL_VERSION};
use crate::trajectory::{
    JointWaypoint, PlanarWaypoint, ReachPolicy, RejectCode, Space, TaskWaypoint, TrajectoryError,
    Waypoints,
};
use crate::MAX_DOF;

/// What a request asks for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u32)]
pub enum RequestKind {
    /// Execute the trajectory in the payload (preempts the running one).
    SubmitTrajectory = 1,
    /// Decelerate along the path to a stop, drop the trajectory, hold.
    Cancel = 2,
    /// Decelerate along the path to a stop and wait (resume continues).
    Hold = 3,
    /// Continue after a hold; also leaves a fault hold.
    Resume = 4,
    /// Switch to the controller named in `name` (bumpless).
    SwitchController = 5,
    /// Start recording (to the directory in `name`, or the configured one when empty).
    StartRecording = 6,
    StopRecording = 7,
    /// The daemon's configuration as JSON (robot, limits, controllers, tolerances).
    GetConfig = 8,
    /// The recorder's state as JSON (recording, file, bytes and cycles written, drops,
    /// fault). A daemon older than this request answers `malformed` ("unknown request kind
    /// 9"), so it needs no protocol version of its own.
    RecordingStatus = 9,
    /// Replace the point obstacles the active controller's null-space subtask avoids (the
    /// HyRiSo laws, issue 13): one point per obstacle, `values[..4]` = x, y, R, r (m); no
    /// point clears them (`super::decode_obstacles`). A daemon older than this request answers
    /// `malformed` ("unknown request kind 10"), so it needs no protocol version of its own.
    SetObstacles = 10,
}

impl RequestKind {
    pub fn from_u32(v: u32) -> Option<Self> {
        use RequestKind::*;
        [
            SubmitTrajectory,
            Cancel,
            Hold,
            Resume,
            SwitchController,
            StartRecording,
            StopRecording,
            GetConfig,
            RecordingStatus,
            SetObstacles,
        ]
        .into_iter()
        .find(|k| *k as u32 == v)
    }

    /// Hold, cancel and resume: the safety commands, served by `armd/<i>/safety` on a path of
    /// their own (they never wait behind a validation).
    pub fn is_safety(self) -> bool {
        matches!(
            self,
            RequestKind::Hold | RequestKind::Cancel | RequestKind::Resume
        )
    }

    /// Whether the request changes what the arm does or records (everything but the reads:
    /// `GetConfig`, `RecordingStatus`). Commanding requests are refused to read-only clients
    /// (except hold), shown as the status's last command and evented in the recording. A
    /// kind added later counts as commanding unless it is listed here.
    pub fn is_commanding(self) -> bool {
        !matches!(self, RequestKind::GetConfig | RequestKind::RecordingStatus)
    }

    pub fn name(self) -> &'static str {
        match self {
            RequestKind::SubmitTrajectory => "submit_trajectory",
            RequestKind::Cancel => "cancel",
            RequestKind::Hold => "hold",
            RequestKind::Resume => "resume",
            RequestKind::SwitchController => "switch_controller",
            RequestKind::StartRecording => "start_recording",
            RequestKind::StopRecording => "stop_recording",
            RequestKind::GetConfig => "get_config",
            RequestKind::RecordingStatus => "recording_status",
            RequestKind::SetObstacles => "set_obstacles",
        }
    }
}

/// One trajectory point on the wire.
///
/// Joint space: `values[..dof]` positions (rad), `first[..dof]` velocities, `second[..dof]`
/// accelerations. Task space: `values[..7]` = x, y, z (m), qw, qx, qy, qz; `first[..3]` linear
/// velocity, `second[..3]` linear acceleration. Planar task space: `values[..2]` = x, y (m),
/// `first[..2]`, `second[..2]` their velocity and acceleration. Whether `first`/`second` are meaningful is
/// said by the header flags.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Default, ZeroCopySend)]
#[type_name("armd::wire::ControlPoint")]
pub struct ControlPoint {
    /// Time from trajectory start, s.
    pub t: f64,
    pub values: [f64; MAX_DOF],
    pub first: [f64; MAX_DOF],
    pub second: [f64; MAX_DOF],
}

const _: () = assert!(core::mem::size_of::<ControlPoint>() == 200);

/// Request user header.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, ZeroCopySend)]
#[type_name("armd::wire::ControlRequestHeader")]
pub struct ControlRequestHeader {
    pub protocol: u32,
    /// [`RequestKind`] as `u32`.
    pub kind: u32,
    /// Joint count of the points (joint space), 7 for task space, 2 for planar task space.
    pub dof: u32,
    /// `Space` as `u8`.
    pub space: u8,
    /// 1 when `ControlPoint::first` / `second` carry values.
    pub has_first: u8,
    pub has_second: u8,
    /// [`crate::trajectory::ReachPolicy`] of a task-space submission as `u8` (0 strict, the
    /// default; 1 boundary). A reserved byte before issue 16, so older clients send strict.
    pub reach: u8,
    /// Controller name (`SwitchController`) or recording directory (`StartRecording`),
    /// UTF-8, NUL-padded.
    pub name: [u8; 248],
    /// Who sends it (protocol 4): the declared name, uid, gid and pid. Over the operators'
    /// socket the daemon replaces the ids with the connection's `SO_PEERCRED`.
    pub client: ClientIdentity,
}

const _: () = assert!(core::mem::size_of::<ControlRequestHeader>() == 312);

impl Default for ControlRequestHeader {
    fn default() -> Self {
        Self {
            protocol: PROTOCOL_VERSION,
            kind: 0,
            dof: 0,
            space: 0,
            has_first: 0,
            has_second: 0,
            reach: 0,
            name: [0; 248],
            client: ClientIdentity::default(),
        }
    }
}

impl ControlRequestHeader {
    /// A header for a request without points.
    pub fn command(kind: RequestKind, name: &str) -> Self {
        Self {
            kind: kind as u32,
            name: super::to_wire_name(name),
            ..Self::default()
        }
    }

    pub fn name(&self) -> &str {
        super::from_wire_name(&self.name)
    }
}

/// [`ControlResponseHeader::compliance_margin`] when no bound was checked.
pub const NO_COMPLIANCE_MARGIN: f32 = -1.0;

/// Response user header.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, ZeroCopySend)]
#[type_name("armd::wire::ControlResponseHeader")]
pub struct ControlResponseHeader {
    pub protocol: u32,
    /// 1 accepted, 0 rejected.
    pub accepted: u32,
    /// Trajectory id when a trajectory was accepted (0 otherwise).
    pub id: u64,
    /// [`RejectCode`] as `u16` (0 when accepted).
    pub code: u32,
    /// Accepted for the compliance controller: the margin of Kazerooni's bound (14) along the
    /// path, inf σmin(J Kp⁻¹ Jᵀ) / σmax(Q) (above 1: satisfied); −1 when no bound was checked.
    /// f32 in the former reserved bytes (issue 15): the layout is unchanged.
    pub compliance_margin: f32,
    /// 0-based point index at fault, -1 for none.
    pub point: i64,
    /// 1-based joint (or task coordinate) at fault, -1 for none.
    pub joint: i64,
}

const _: () = assert!(core::mem::size_of::<ControlResponseHeader>() == 40);

impl Default for ControlResponseHeader {
    fn default() -> Self {
        Self {
            protocol: PROTOCOL_VERSION,
            accepted: 0,
            id: 0,
            code: 0,
            compliance_margin: NO_COMPLIANCE_MARGIN,
            point: -1,
            joint: -1,
        }
    }
}

impl ControlResponseHeader {
    /// The compliance margin carried, if a bound was checked (`f32::INFINITY` for H0 = 0).
    pub fn compliance_margin(&self) -> Option<f64> {
        (self.compliance_margin >= 0.0).then_some(self.compliance_margin as f64)
    }

    pub fn accepted(id: u64) -> Self {
        Self {
            accepted: 1,
            id,
            ..Self::default()
        }
    }

    pub fn rejected(code: RejectCode, point: Option<usize>, joint: Option<usize>) -> Self {
        Self {
            accepted: 0,
            code: code as u16 as u32,
            point: point.map_or(-1, |p| p as i64),
            joint: joint.map_or(-1, |j| j as i64),
            ..Self::default()
        }
    }

    pub fn from_error(e: &TrajectoryError) -> Self {
        Self::rejected(e.code(), e.point(), e.joint())
    }
}

/// Whether `waypoints` can be put on the wire as they are: every joint point carries the same
/// number of values as point 0, and at most [`MAX_DOF`]. [`encode_header`] takes point 0's
/// count (clamped to `MAX_DOF`) for the whole request, so a caller that skipped this check
/// would see its 12-value points reported by the daemon as "8 joint values" (issue 9 §9).
pub fn check_encodable(waypoints: &Waypoints) -> Result<(), TrajectoryError> {
    let Waypoints::Joint(pts) = waypoints else {
        return Ok(());
    };
    let Some(first) = pts.first() else {
        return Ok(());
    };
    for (i, p) in pts.iter().enumerate() {
        let message = if p.dof > MAX_DOF {
            format!(
                "point {i}: {} joint values, at most {MAX_DOF} can be sent",
                p.dof
            )
        } else if p.dof != first.dof {
            format!(
                "point {i}: {} joint values, point 0 has {}",
                p.dof, first.dof
            )
        } else {
            continue;
        };
        return Err(TrajectoryError::Malformed {
            point: Some(i),
            joint: None,
            message,
        });
    }
    Ok(())
}

/// The request header for submitting `waypoints` (check them with [`check_encodable`] first).
pub fn encode_header(waypoints: &Waypoints) -> ControlRequestHeader {
    let mut h = ControlRequestHeader {
        kind: RequestKind::SubmitTrajectory as u32,
        ..Default::default()
    };
    h.space = waypoints.space() as u8;
    match waypoints {
        Waypoints::Joint(pts) => {
            h.dof = pts.first().map_or(0, |p| p.dof.min(MAX_DOF) as u32);
            h.has_first = pts.first().is_some_and(|p| p.qd.is_some()) as u8;
            h.has_second = pts.first().is_some_and(|p| p.qdd.is_some()) as u8;
        }
        Waypoints::Task(pts) => {
            h.dof = 7;
            h.has_first = pts.first().is_some_and(|p| p.velocity.is_some()) as u8;
            h.has_second = pts.first().is_some_and(|p| p.acceleration.is_some()) as u8;
        }
        Waypoints::Planar(pts) => {
            h.dof = 2;
            h.has_first = pts.first().is_some_and(|p| p.velocity.is_some()) as u8;
            h.has_second = pts.first().is_some_and(|p| p.acceleration.is_some()) as u8;
        }
    }
    h
}

/// Point `i` of `waypoints` on the wire (`i < waypoints.len()`). One point at a time, so that
/// a client can write a request straight into its shared-memory loan without a second copy.
pub fn encode_point(waypoints: &Waypoints, i: usize) -> ControlPoint {
    match waypoints {
        Waypoints::Joint(pts) => {
            let p = &pts[i];
            ControlPoint {
                t: p.t,
                values: p.q,
                first: p.qd.unwrap_or([0.0; MAX_DOF]),
                second: p.qdd.unwrap_or([0.0; MAX_DOF]),
            }
        }
        Waypoints::Task(pts) => {
            let p = &pts[i];
            let mut c = ControlPoint {
                t: p.t,
                ..Default::default()
            };
            c.values[..3].copy_from_slice(&p.position);
            c.values[3..7].copy_from_slice(&p.orientation);
            c.first[..3].copy_from_slice(&p.velocity.unwrap_or_default());
            c.second[..3].copy_from_slice(&p.acceleration.unwrap_or_default());
            c
        }
        Waypoints::Planar(pts) => {
            let p = &pts[i];
            let mut c = ControlPoint {
                t: p.t,
                ..Default::default()
            };
            c.values[..2].copy_from_slice(&p.position);
            c.first[..2].copy_from_slice(&p.velocity.unwrap_or_default());
            c.second[..2].copy_from_slice(&p.acceleration.unwrap_or_default());
            c
        }
    }
}

/// Header and points for `waypoints` ([`encode_header`] and every [`encode_point`]).
pub fn encode_trajectory(waypoints: &Waypoints) -> (ControlRequestHeader, Vec<ControlPoint>) {
    let points = (0..waypoints.len())
        .map(|i| encode_point(waypoints, i))
        .collect();
    (encode_header(waypoints), points)
}

/// Waypoints from a received request (the validator checks everything else).
pub fn decode_trajectory(
    h: &ControlRequestHeader,
    points: &[ControlPoint],
) -> Result<Waypoints, TrajectoryError> {
    let malformed = |message: String| TrajectoryError::Malformed {
        point: None,
        joint: None,
        message,
    };
    match h.space {
        s if s == Space::Joint as u8 => {
            let dof = h.dof as usize;
            if dof > MAX_DOF {
                return Err(malformed(format!(
                    "request carries {dof} joints, more than MAX_DOF = {MAX_DOF}"
                )));
            }
            Ok(Waypoints::Joint(
                points
                    .iter()
                    .map(|c| {
                        let mut p = JointWaypoint::new(c.t, &c.values[..dof]);
                        p.qd = (h.has_first != 0).then_some(c.first);
                        p.qdd = (h.has_second != 0).then_some(c.second);
                        p
                    })
                    .collect(),
            ))
        }
        s if s == Space::Task as u8 => Ok(Waypoints::Task(
            points
                .iter()
                .map(|c| {
                    let v = &c.values;
                    let mut p =
                        TaskWaypoint::new(c.t, [v[0], v[1], v[2]], [v[3], v[4], v[5], v[6]]);
                    p.velocity = (h.has_first != 0).then_some([c.first[0], c.first[1], c.first[2]]);
                    p.acceleration =
                        (h.has_second != 0).then_some([c.second[0], c.second[1], c.second[2]]);
                    p
                })
                .collect(),
        )),
        s if s == Space::Planar as u8 => Ok(Waypoints::Planar(
            points
                .iter()
                .map(|c| {
                    let mut p = PlanarWaypoint::new(c.t, [c.values[0], c.values[1]]);
                    p.velocity = (h.has_first != 0).then_some([c.first[0], c.first[1]]);
                    p.acceleration = (h.has_second != 0).then_some([c.second[0], c.second[1]]);
                    p
                })
                .collect(),
        )),
        other => Err(TrajectoryError::UnsupportedSpace(format!(
            "request space {other} is neither joint (0), task (1) nor planar (2)"
        ))),
    }
}

/// The reach policy a submission declares (`ControlRequestHeader::reach`); an unknown value
/// is refused, never guessed.
pub fn decode_reach(h: &ControlRequestHeader) -> Result<ReachPolicy, TrajectoryError> {
    ReachPolicy::from_u8(h.reach).ok_or_else(|| TrajectoryError::Malformed {
        point: None,
        joint: None,
        message: format!(
            "request reach policy {} is neither strict (0) nor boundary (1)",
            h.reach
        ),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reach_travels_in_the_former_reserved_byte_and_unknown_values_are_refused() {
        let w = Waypoints::Task(vec![TaskWaypoint::new(
            0.0,
            [0.5, 0.0, 0.5],
            [1.0, 0.0, 0.0, 0.0],
        )]);
        let mut h = encode_header(&w);
        assert_eq!(decode_reach(&h).unwrap(), ReachPolicy::Strict);
        h.reach = ReachPolicy::Boundary as u8;
        assert_eq!(decode_reach(&h).unwrap(), ReachPolicy::Boundary);
        h.reach = 7;
        assert_eq!(
            decode_reach(&h).unwrap_err().to_string(),
            "request reach policy 7 is neither strict (0) nor boundary (1)"
        );
    }

    /// Regression (issue 9 §9): a 12-value point built by a library caller was reported by the
    /// daemon as "8 joint values" because the header clamps the count.
    #[test]
    fn regression_twelve_value_point_is_refused_with_its_real_count() {
        let w = Waypoints::Joint(vec![JointWaypoint::new(0.0, &[0.0; 12])]);
        assert_eq!(
            check_encodable(&w).unwrap_err().to_string(),
            "point 0: 12 joint values, at most 8 can be sent"
        );
        let w = Waypoints::Joint(vec![
            JointWaypoint::new(0.0, &[0.0; 6]),
            JointWaypoint::new(1.0, &[0.0; 5]),
        ]);
        assert_eq!(
            check_encodable(&w).unwrap_err().to_string(),
            "point 1: 5 joint values, point 0 has 6"
        );
        let w = Waypoints::Joint(vec![JointWaypoint::new(0.0, &[0.0; 6]); 3]);
        assert!(check_encodable(&w).is_ok());
    }

    #[test]
    fn trajectories_round_trip() {
        let mut a = JointWaypoint::new(0.0, &[0.1, 0.2, 0.3]);
        a.qd = Some([0.0; MAX_DOF]);
        let mut b = JointWaypoint::new(1.0, &[0.4, 0.5, 0.6]);
        b.qd = Some([0.0; MAX_DOF]);
        let w = Waypoints::Joint(vec![a, b]);
        let (h, pts) = encode_trajectory(&w);
        assert_eq!(decode_trajectory(&h, &pts).unwrap(), w);
        let w = Waypoints::Task(vec![TaskWaypoint::new(
            0.5,
            [1.0, 2.0, 3.0],
            [1.0, 0.0, 0.0, 0.0],
        )]);
        let (h, pts) = encode_trajectory(&w);
        assert_eq!(decode_trajectory(&h, &pts).unwrap(), w);
    }

    #[test]
    fn kinds_and_names() {
        assert_eq!(
            RequestKind::from_u32(5),
            Some(RequestKind::SwitchController)
        );
        assert_eq!(RequestKind::from_u32(10), Some(RequestKind::SetObstacles));
        assert!(RequestKind::SetObstacles.is_commanding());
        assert!(!RequestKind::SetObstacles.is_safety());
        assert_eq!(RequestKind::from_u32(99), None);
        let h = ControlRequestHeader::command(RequestKind::SwitchController, "hybrid");
        assert_eq!(h.name(), "hybrid");
    }
}
