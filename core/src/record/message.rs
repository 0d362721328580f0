//! CDR encoders and decoders of every recorded message.
//!
//! Per-cycle messages are encoded straight from a [`CycleRecord`] (no intermediate structs) and
//! decoded either into a full message struct (for tools) or back into the fields of a
//! [`CycleRecord`] (for replay).

use super::cdr::{CdrError, CdrReader, CdrWriter};
use super::cycle::{CycleRecord, GoalKind};
use super::topic::Topic;
use crate::control::{ControlMode, Region, DIAGNOSTIC_SLOTS};
use crate::wire::{AbortReason, TrajectoryState};
use crate::MAX_DOF;
use thiserror::Error;

/// Frame id of every pose and wrench: `world`, the root of the recording's TF tree
/// (`/tf_static`, `/tf`; the model's forward kinematics include the base pose, so poses are in
/// `world`, not `base_link`). Recordings made before the TF tree was recorded say `base`.
pub const BASE_FRAME: &str = "world";

/// `/controller` `trajectory_state` of a record whose state is not known (one decoded from a
/// recording made before the state was recorded); the daemon never writes it.
const TRAJECTORY_UNKNOWN: u8 = 255;

/// Why a recorded message could not be decoded. (The CDR error is part of the message, not
/// also a `source()`, so that `{:#}` prints it once.)
#[derive(Debug, Clone, PartialEq, Error)]
pub enum MessageError {
    #[error("{topic}: {error}")]
    Cdr {
        topic: &'static str,
        error: CdrError,
    },
    #[error("{topic}: unknown {what} value {value}")]
    UnknownEnum {
        topic: &'static str,
        what: &'static str,
        value: u8,
    },
    #[error("{topic}: {field} has {len} joints but /joint_states has {dof}")]
    JointCount {
        topic: &'static str,
        field: &'static str,
        len: usize,
        dof: usize,
    },
    #[error("{topic} is not a per-cycle topic")]
    NotPerCycle { topic: &'static str },
}

/// Splits nanoseconds into a `builtin_interfaces/Time`.
pub fn stamp_from_ns(t_ns: u64) -> (i32, u32) {
    ((t_ns / 1_000_000_000) as i32, (t_ns % 1_000_000_000) as u32)
}

/// Joins a `builtin_interfaces/Time` into nanoseconds (negative times clamp to 0).
pub fn ns_from_stamp(sec: i32, nanosec: u32) -> u64 {
    (sec.max(0) as u64) * 1_000_000_000 + nanosec as u64
}

fn write_header(w: &mut CdrWriter<'_>, t_ns: u64, frame_id: &str) {
    let (sec, nanosec) = stamp_from_ns(t_ns);
    w.i32(sec);
    w.u32(nanosec);
    w.string(frame_id);
}

fn read_header(r: &mut CdrReader<'_>) -> Result<(u64, String), CdrError> {
    let sec = r.i32("header.stamp.sec")?;
    let nanosec = r.u32("header.stamp.nanosec")?;
    let frame_id = r.string("header.frame_id")?;
    Ok((ns_from_stamp(sec, nanosec), frame_id))
}

/// Names and lookup tables the per-cycle encoder needs besides the record.
#[derive(Clone, Debug, Default)]
pub struct CycleEncoder {
    /// Joint names, in joint order (`dof` of them).
    pub joint_names: Vec<String>,
    /// Controller table names, by index.
    pub controller_names: Vec<String>,
    /// Names of each controller's diagnostic slots, by the same index (how many of
    /// `ControlDiagnostics::extra` `/controller` carries); missing entries carry none.
    pub controller_diagnostics: Vec<Vec<String>>,
    /// Loop time -> header stamp (Unix time in recordings of this build).
    pub clock: super::LoopClock,
}

impl CycleEncoder {
    pub fn new(joint_names: Vec<String>, controller_names: Vec<String>) -> Self {
        Self {
            joint_names,
            controller_names,
            controller_diagnostics: Vec::new(),
            clock: super::LoopClock::default(),
        }
    }

    /// The same encoder, stamping headers with `clock` (the recording's epoch).
    pub fn with_clock(mut self, clock: super::LoopClock) -> Self {
        self.clock = clock;
        self
    }

    /// The same encoder, recording the diagnostic slots `diagnostics[i]` names for controller
    /// `i` (the recording metadata's `controller_diagnostics`).
    pub fn with_diagnostics(mut self, diagnostics: Vec<Vec<String>>) -> Self {
        self.controller_diagnostics = diagnostics;
        self
    }

    /// How many diagnostic slots controller `index` fills (at most `DIAGNOSTIC_SLOTS`).
    pub fn diagnostic_count(&self, index: u8) -> usize {
        self.controller_diagnostics
            .get(index as usize)
            .map_or(0, |d| d.len().min(DIAGNOSTIC_SLOTS))
    }

    fn names(&self, dof: usize) -> &[String] {
        &self.joint_names[..dof.min(self.joint_names.len())]
    }

    /// Name of controller `index`, or `""` when the index is outside the table.
    pub fn controller_name(&self, index: u8) -> &str {
        self.controller_names
            .get(index as usize)
            .map(String::as_str)
            .unwrap_or("")
    }

    /// Encodes the message of one per-cycle topic into `buf` (cleared first).
    ///
    /// # Panics
    /// If `topic` is not one of [`Topic::PER_CYCLE`].
    pub fn encode(&self, topic: Topic, rec: &CycleRecord, buf: &mut Vec<u8>) {
        let dof = (rec.dof as usize).min(MAX_DOF);
        let stamp = self.clock.stamp(rec.t_ns);
        let mut w = CdrWriter::new(buf);
        match topic {
            Topic::JointStates => {
                write_header(&mut w, stamp, "");
                w.string_seq(self.names(dof));
                w.f64_seq(&rec.q[..dof]);
                w.f64_seq(&rec.qd[..dof]);
                w.f64_seq(&rec.tau_measured[..dof]);
            }
            Topic::JointDesired => {
                write_header(&mut w, stamp, "");
                w.string_seq(self.names(dof));
                w.f64_seq(&rec.q_des[..dof]);
                w.f64_seq(&rec.qd_des[..dof]);
                w.f64_seq(&rec.qdd_des[..dof]);
                w.f64_array(&rec.task_twist_des);
                w.f64_array(&rec.task_accel_des);
                w.u8(rec.goal_kind as u8);
                w.f64_seq(&rec.goal_q[..dof]);
                w.f64_seq(&rec.goal_qd[..dof]);
                w.f64_seq(&rec.goal_qdd[..dof]);
                w.f64_array(&rec.goal_position);
                let o = &rec.goal_orientation;
                w.f64_array(&[o[1], o[2], o[3], o[0]]);
                w.f64_array(&rec.goal_twist);
                w.f64_array(&rec.goal_accel);
            }
            Topic::JointCommand => {
                write_header(&mut w, stamp, "");
                w.string_seq(self.names(dof));
                w.f64_seq(&[]);
                w.f64_seq(&[]);
                w.f64_seq(&rec.tau_command[..dof]);
            }
            Topic::EePose | Topic::EePoseDesired => {
                let (p, o) = if topic == Topic::EePose {
                    (&rec.ee_position, &rec.ee_orientation)
                } else {
                    (&rec.ee_position_des, &rec.ee_orientation_des)
                };
                write_header(&mut w, stamp, BASE_FRAME);
                w.f64_array(p);
                // geometry_msgs/Quaternion is (x, y, z, w); the record stores (w, x, y, z).
                w.f64_array(&[o[1], o[2], o[3], o[0]]);
            }
            Topic::Wrench => {
                write_header(&mut w, stamp, BASE_FRAME);
                w.f64_array(&rec.wrench);
            }
            Topic::Controller => {
                let d = &rec.diagnostics;
                write_header(&mut w, stamp, "");
                w.string(self.controller_name(rec.controller));
                w.u8(rec.controller);
                w.u8(d.mode as u8);
                w.u8(d.region as u8);
                w.f64(d.ms1);
                w.f64(d.ms2);
                w.f64_array(&d.gamma);
                w.f64(d.lambda);
                w.f64(d.task_error);
                w.f64(d.joint_error);
                w.f64_seq(&rec.tau_controller[..dof]);
                w.u64(rec.trajectory_id);
                w.f64(rec.trajectory_progress);
                // The loop always records the state; `None` (a record decoded from an older
                // recording) is written as TRAJECTORY_UNKNOWN so that it reads back as `None`.
                w.u8(rec.trajectory_state.map_or(TRAJECTORY_UNKNOWN, |s| s as u8));
                w.u8(rec.abort_reason as u8);
                w.f64_seq(&d.extra[..self.diagnostic_count(rec.controller)]);
            }
            Topic::Timing => {
                write_header(&mut w, stamp, "");
                w.u64(rec.cycle);
                w.u64(rec.state_seq);
                w.u32(rec.wake_latency_ns);
                w.u32(rec.compute_ns);
                w.bool(rec.flags & CycleRecord::FLAG_DEADLINE_MISS != 0);
                w.u32(rec.flags);
                w.u32(rec.deadline_misses);
                w.u64(rec.t_ns);
            }
            Topic::Events | Topic::Status => panic!("{} is not a per-cycle topic", topic.name()),
        }
    }
}

fn cdr(topic: Topic) -> impl Fn(CdrError) -> MessageError {
    move |error| MessageError::Cdr {
        topic: topic.name(),
        error,
    }
}

fn mode_from_u8(v: u8) -> Option<ControlMode> {
    Some(match v {
        0 => ControlMode::Hold,
        1 => ControlMode::Joint,
        2 => ControlMode::Task,
        3 => ControlMode::DampedLeastSquares,
        _ => return None,
    })
}

fn region_from_u8(v: u8) -> Option<Region> {
    Some(match v {
        0 => Region::None,
        1 => Region::Omega0,
        2 => Region::Omega1,
        3 => Region::Omega2,
        _ => return None,
    })
}

/// Decodes a per-cycle message into the fields of `rec` it carries. `/joint_states` sets
/// `dof`, `t_ns`; the other topics must agree with the `dof` already set (decode
/// `/joint_states` first, as the recorder writes it first).
pub fn decode_into_record(
    topic: Topic,
    data: &[u8],
    rec: &mut CycleRecord,
) -> Result<(), MessageError> {
    let e = cdr(topic);
    let mut r = CdrReader::new(data).map_err(&e)?;
    let (t_ns, _) = read_header(&mut r).map_err(&e)?;
    rec.t_ns = t_ns;
    let dof = rec.dof as usize;
    let check = |field: &'static str, len: usize| {
        if len == dof {
            Ok(())
        } else {
            Err(MessageError::JointCount {
                topic: topic.name(),
                field,
                len,
                dof,
            })
        }
    };
    match topic {
        Topic::JointStates => {
            r.string_seq("name").map_err(&e)?;
            let n = r.f64_seq_into("position", &mut rec.q).map_err(&e)?;
            rec.dof = n as u8;
            let dof = n;
            let m = r.f64_seq_into("velocity", &mut rec.qd).map_err(&e)?;
            if m != dof {
                return Err(MessageError::JointCount {
                    topic: topic.name(),
                    field: "velocity",
                    len: m,
                    dof,
                });
            }
            let m = r
                .f64_seq_into("effort", &mut rec.tau_measured)
                .map_err(&e)?;
            if m != dof {
                return Err(MessageError::JointCount {
                    topic: topic.name(),
                    field: "effort",
                    len: m,
                    dof,
                });
            }
        }
        Topic::JointDesired => {
            r.string_seq("name").map_err(&e)?;
            check(
                "position",
                r.f64_seq_into("position", &mut rec.q_des).map_err(&e)?,
            )?;
            check(
                "velocity",
                r.f64_seq_into("velocity", &mut rec.qd_des).map_err(&e)?,
            )?;
            check(
                "acceleration",
                r.f64_seq_into("acceleration", &mut rec.qdd_des)
                    .map_err(&e)?,
            )?;
            if r.at_end() {
                // Written before the task reference and the goal were recorded.
                rec.task_twist_des = [f64::NAN; 6];
                rec.task_accel_des = [f64::NAN; 6];
                rec.goal_kind = GoalKind::NotRecorded;
                return Ok(());
            }
            r.f64_array("task_twist", &mut rec.task_twist_des)
                .map_err(&e)?;
            r.f64_array("task_accel", &mut rec.task_accel_des)
                .map_err(&e)?;
            let kind = r.u8("goal_kind").map_err(&e)?;
            rec.goal_kind = GoalKind::from_u8(kind).ok_or(MessageError::UnknownEnum {
                topic: topic.name(),
                what: "goal_kind",
                value: kind,
            })?;
            check(
                "goal_position",
                r.f64_seq_into("goal_position", &mut rec.goal_q)
                    .map_err(&e)?,
            )?;
            check(
                "goal_velocity",
                r.f64_seq_into("goal_velocity", &mut rec.goal_qd)
                    .map_err(&e)?,
            )?;
            check(
                "goal_acceleration",
                r.f64_seq_into("goal_acceleration", &mut rec.goal_qdd)
                    .map_err(&e)?,
            )?;
            r.f64_array("goal_pose.position", &mut rec.goal_position)
                .map_err(&e)?;
            let mut xyzw = [0.0; 4];
            r.f64_array("goal_pose.orientation", &mut xyzw)
                .map_err(&e)?;
            rec.goal_orientation = [xyzw[3], xyzw[0], xyzw[1], xyzw[2]];
            r.f64_array("goal_twist", &mut rec.goal_twist).map_err(&e)?;
            r.f64_array("goal_accel", &mut rec.goal_accel).map_err(&e)?;
        }
        Topic::JointCommand => {
            r.string_seq("name").map_err(&e)?;
            r.f64_seq("position").map_err(&e)?;
            r.f64_seq("velocity").map_err(&e)?;
            check(
                "effort",
                r.f64_seq_into("effort", &mut rec.tau_command).map_err(&e)?,
            )?;
        }
        Topic::EePose | Topic::EePoseDesired => {
            let mut p = [0.0; 3];
            let mut xyzw = [0.0; 4];
            r.f64_array("pose.position", &mut p).map_err(&e)?;
            r.f64_array("pose.orientation", &mut xyzw).map_err(&e)?;
            let o = [xyzw[3], xyzw[0], xyzw[1], xyzw[2]];
            if topic == Topic::EePose {
                rec.ee_position = p;
                rec.ee_orientation = o;
            } else {
                rec.ee_position_des = p;
                rec.ee_orientation_des = o;
            }
        }
        Topic::Wrench => {
            r.f64_array("wrench", &mut rec.wrench).map_err(&e)?;
        }
        Topic::Controller => {
            r.string("controller").map_err(&e)?;
            rec.controller = r.u8("controller_index").map_err(&e)?;
            let mode = r.u8("mode").map_err(&e)?;
            let region = r.u8("region").map_err(&e)?;
            let d = &mut rec.diagnostics;
            d.mode = mode_from_u8(mode).ok_or(MessageError::UnknownEnum {
                topic: topic.name(),
                what: "mode",
                value: mode,
            })?;
            d.region = region_from_u8(region).ok_or(MessageError::UnknownEnum {
                topic: topic.name(),
                what: "region",
                value: region,
            })?;
            d.ms1 = r.f64("ms1").map_err(&e)?;
            d.ms2 = r.f64("ms2").map_err(&e)?;
            r.f64_array("gamma", &mut d.gamma).map_err(&e)?;
            d.lambda = r.f64("dls_lambda").map_err(&e)?;
            d.task_error = r.f64("task_error").map_err(&e)?;
            d.joint_error = r.f64("joint_error").map_err(&e)?;
            check(
                "tau_requested",
                r.f64_seq_into("tau_requested", &mut rec.tau_controller)
                    .map_err(&e)?,
            )?;
            rec.trajectory_id = r.u64("trajectory_id").map_err(&e)?;
            rec.trajectory_progress = r.f64("trajectory_progress").map_err(&e)?;
            if r.at_end() {
                // Recorded before the trajectory state and abort reason were.
                rec.trajectory_state = None;
                rec.abort_reason = AbortReason::None;
            } else {
                let state = r.u8("trajectory_state").map_err(&e)?;
                rec.trajectory_state = match state {
                    TRAJECTORY_UNKNOWN => None,
                    s => Some(
                        TrajectoryState::from_u8(s).ok_or(MessageError::UnknownEnum {
                            topic: topic.name(),
                            what: "trajectory_state",
                            value: s,
                        })?,
                    ),
                };
                let reason = r.u8("abort_reason").map_err(&e)?;
                rec.abort_reason = AbortReason::from_u8(reason);
                if rec.abort_reason as u8 != reason {
                    return Err(MessageError::UnknownEnum {
                        topic: topic.name(),
                        what: "abort_reason",
                        value: reason,
                    });
                }
            }
            // Recordings made before the diagnostic slots end here; unrecorded slots read 0.
            rec.diagnostics.extra = [0.0; DIAGNOSTIC_SLOTS];
            if !r.at_end() {
                r.f64_seq_into("extra", &mut rec.diagnostics.extra)
                    .map_err(&e)?;
            }
        }
        Topic::Timing => {
            rec.cycle = r.u64("cycle").map_err(&e)?;
            rec.state_seq = r.u64("state_seq").map_err(&e)?;
            rec.wake_latency_ns = r.u32("wake_latency_ns").map_err(&e)?;
            rec.compute_ns = r.u32("compute_ns").map_err(&e)?;
            r.bool("deadline_miss").map_err(&e)?;
            rec.flags = r.u32("flags").map_err(&e)?;
            rec.deadline_misses = if r.at_end() {
                // Recorded before the count was: only whether a deadline was missed is known.
                u32::from(rec.flags & CycleRecord::FLAG_DEADLINE_MISS != 0)
            } else {
                r.u32("deadline_misses").map_err(&e)?
            };
            // The loop time (the header stamp is Unix time); recordings made before stamps
            // were Unix time end here and their stamp is the loop time.
            if !r.at_end() {
                rec.t_ns = r.u64("loop_time_ns").map_err(&e)?;
            }
        }
        Topic::Events | Topic::Status => {
            return Err(MessageError::NotPerCycle {
                topic: topic.name(),
            });
        }
    }
    Ok(())
}

/// A decoded `sensor_msgs/JointState` (for tools and tests; replay decodes into records).
#[derive(Clone, Debug, PartialEq)]
pub struct JointStateMsg {
    pub t_ns: u64,
    pub frame_id: String,
    pub name: Vec<String>,
    pub position: Vec<f64>,
    pub velocity: Vec<f64>,
    pub effort: Vec<f64>,
}

pub fn decode_joint_state(data: &[u8]) -> Result<JointStateMsg, CdrError> {
    let mut r = CdrReader::new(data)?;
    let (t_ns, frame_id) = read_header(&mut r)?;
    Ok(JointStateMsg {
        t_ns,
        frame_id,
        name: r.string_seq("name")?,
        position: r.f64_seq("position")?,
        velocity: r.f64_seq("velocity")?,
        effort: r.f64_seq("effort")?,
    })
}

/// Event kind names written to `/events`.
pub mod event_kind {
    pub const TRAJECTORY_ACCEPTED: &str = "trajectory_accepted";
    pub const TRAJECTORY_FINISHED: &str = "trajectory_finished";
    pub const TRAJECTORY_ABORTED: &str = "trajectory_aborted";
    pub const FAULT: &str = "fault";
    pub const FAULT_CLEARED: &str = "fault_cleared";
    pub const CONTROLLER_SWITCH: &str = "controller_switch";
    pub const RECORDING_STARTED: &str = "recording_started";
    pub const RECORDING_STOPPED: &str = "recording_stopped";
    pub const RECORDER_DROPS: &str = "recorder_drops";
    /// A commanding request answered (accepted or rejected), with its client's identity
    /// (issue 17 §1.3; not part of the resimulated state).
    pub const CLIENT_REQUEST: &str = "client_request";
    /// The loop applied a `SetObstacles` request this cycle (or a file starts after one):
    /// the detail is `N obstacles (x,y,R,r m): x,y,R,r; ...` with every value in the text
    /// that reads back to its exact bits (`armd_core::record::obstacles_of_event`), so that
    /// `armctl replay --verify` applies the same set at the same cycle.
    pub const OBSTACLES_SET: &str = "obstacles_set";
}

/// One `/events` message.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RecordEvent {
    /// Time of the event, ns (same clock as the cycle timestamps).
    pub t_ns: u64,
    /// Cycle at (or just before) which it happened.
    pub cycle: u64,
    /// One of [`event_kind`].
    pub kind: String,
    /// Human-readable detail (controller names, fault names, trajectory id, ...).
    pub detail: String,
}

impl RecordEvent {
    pub fn new(t_ns: u64, cycle: u64, kind: &str, detail: impl Into<String>) -> Self {
        Self {
            t_ns,
            cycle,
            kind: kind.to_owned(),
            detail: detail.into(),
        }
    }

    /// Encodes with the header stamped `clock.stamp(t_ns)`.
    pub fn encode(&self, clock: super::LoopClock, buf: &mut Vec<u8>) {
        let mut w = CdrWriter::new(buf);
        write_header(&mut w, clock.stamp(self.t_ns), "");
        w.u64(self.cycle);
        w.string(&self.kind);
        w.string(&self.detail);
    }

    /// Decodes, mapping the header stamp back to loop time with `clock`.
    pub fn decode(data: &[u8], clock: super::LoopClock) -> Result<Self, MessageError> {
        let e = cdr(Topic::Events);
        let mut r = CdrReader::new(data).map_err(&e)?;
        let (stamp, _) = read_header(&mut r).map_err(&e)?;
        let t_ns = clock.loop_time(stamp);
        Ok(Self {
            t_ns,
            cycle: r.u64("cycle").map_err(&e)?,
            kind: r.string("kind").map_err(&e)?,
            detail: r.string("detail").map_err(&e)?,
        })
    }
}

/// One `/status` message.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct RecordStatus {
    pub t_ns: u64,
    /// Cycles run so far.
    pub cycles: u64,
    /// `running`, `tracking`, `fault_hold`, `stale_state`.
    pub state: String,
    pub controller: String,
    pub faults: Vec<String>,
    pub deadline_misses: u64,
    /// Cycle records the loop dropped because the recorder ring was full.
    pub recorder_drops: u64,
    pub trajectory_id: u64,
    pub trajectory_progress: f64,
}

impl RecordStatus {
    /// Encodes with the header stamped `clock.stamp(t_ns)`.
    pub fn encode(&self, clock: super::LoopClock, buf: &mut Vec<u8>) {
        let mut w = CdrWriter::new(buf);
        write_header(&mut w, clock.stamp(self.t_ns), "");
        w.u64(self.cycles);
        w.string(&self.state);
        w.string(&self.controller);
        w.string_seq(&self.faults);
        w.u64(self.deadline_misses);
        w.u64(self.recorder_drops);
        w.u64(self.trajectory_id);
        w.f64(self.trajectory_progress);
    }

    /// Decodes, mapping the header stamp back to loop time with `clock`.
    pub fn decode(data: &[u8], clock: super::LoopClock) -> Result<Self, MessageError> {
        let e = cdr(Topic::Status);
        let mut r = CdrReader::new(data).map_err(&e)?;
        let (stamp, _) = read_header(&mut r).map_err(&e)?;
        let t_ns = clock.loop_time(stamp);
        Ok(Self {
            t_ns,
            cycles: r.u64("cycles").map_err(&e)?,
            state: r.string("state").map_err(&e)?,
            controller: r.string("controller").map_err(&e)?,
            faults: r.string_seq("faults").map_err(&e)?,
            deadline_misses: r.u64("deadline_misses").map_err(&e)?,
            recorder_drops: r.u64("recorder_drops").map_err(&e)?,
            trajectory_id: r.u64("trajectory_id").map_err(&e)?,
            trajectory_progress: r.f64("trajectory_progress").map_err(&e)?,
        })
    }
}
