//! The record of one control cycle, handed from the loop to the recorder thread, and its
//! conversions to and from what the controller was given: the measured state, the reference
//! and the goal are written into a record here ([`CycleRecord::set_measured`],
//! [`CycleRecord::set_reference`], [`CycleRecord::set_goal`], by the daemon's loop) and read
//! back here ([`CycleRecord::control_input`], by the re-simulation of `armctl replay
//! --verify`), so that both sides agree bit for bit.

use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion, Vector6};

use crate::control::{ControlDiagnostics, ControlInput, JointReference, Reference, TaskReference};
use crate::model::JVec;
use crate::wire::{to_wire_array, AbortReason, JointState, ObstacleSet, TrajectoryState};
use crate::MAX_DOF;

/// One control cycle, as pushed by the loop into the recorder ring. Plain `Copy` data with
/// fixed arrays (`dof` entries used) so that pushing it never allocates.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct CycleRecord {
    /// Cycle number since the daemon started (MCAP sequence).
    pub cycle: u64,
    /// The cycle's timestamp, ns (CLOCK_MONOTONIC in realtime mode, simulated time in fast).
    pub t_ns: u64,
    /// Sequence number of the joint state used this cycle.
    pub state_seq: u64,
    pub dof: u8,
    /// Measured joint positions, velocities and torques.
    pub q: [f64; MAX_DOF],
    pub qd: [f64; MAX_DOF],
    pub tau_measured: [f64; MAX_DOF],
    /// Desired joint positions, velocities and accelerations (NaN for task-space references).
    pub q_des: [f64; MAX_DOF],
    pub qd_des: [f64; MAX_DOF],
    pub qdd_des: [f64; MAX_DOF],
    /// Desired task twist `[v; omega]` (m/s, rad/s) and acceleration `[a; alpha]` (m/s^2,
    /// rad/s^2) of a task-space reference (NaN for joint-space references). The desired
    /// pose is `ee_position_des`/`ee_orientation_des`.
    pub task_twist_des: [f64; 6],
    pub task_accel_des: [f64; 6],
    /// The goal handed to the controller (`ControlInput::goal`): its kind, then the joint goal
    /// (NaN for a task goal) or the task goal (NaN for a joint goal); pose as position (m) and
    /// unit quaternion (w, x, y, z).
    pub goal_kind: GoalKind,
    pub goal_q: [f64; MAX_DOF],
    pub goal_qd: [f64; MAX_DOF],
    pub goal_qdd: [f64; MAX_DOF],
    pub goal_position: [f64; 3],
    pub goal_orientation: [f64; 4],
    pub goal_twist: [f64; 6],
    pub goal_accel: [f64; 6],
    /// Torque the controller asked for, and the torque sent after the guard.
    pub tau_controller: [f64; MAX_DOF],
    pub tau_command: [f64; MAX_DOF],
    /// Measured end-effector pose: position (m) and unit quaternion (w, x, y, z).
    pub ee_position: [f64; 3],
    pub ee_orientation: [f64; 4],
    /// Desired end-effector pose (from the task reference, or FK of the joint reference).
    pub ee_position_des: [f64; 3],
    pub ee_orientation_des: [f64; 4],
    /// External wrench measured by the force sensor, `[f; n]`.
    pub wrench: [f64; 6],
    pub diagnostics: ControlDiagnostics,
    /// Index of the active controller in the daemon's controller table.
    pub controller: u8,
    /// Active trajectory id (0 = none) and its progress in [0, 1].
    pub trajectory_id: u64,
    pub trajectory_progress: f64,
    /// Where that trajectory stands (`None`: not recorded, a recording made before the state
    /// was recorded) and why it was aborted.
    pub trajectory_state: Option<TrajectoryState>,
    pub abort_reason: AbortReason,
    /// Wake-up latency and compute time of this cycle, ns.
    pub wake_latency_ns: u32,
    pub compute_ns: u32,
    /// Deadlines missed just before this cycle: control periods in which no cycle started
    /// because the previous one (or its wake-up) ran late. The status's `deadline_misses` is
    /// the sum of this over every cycle; bit 0 of `flags` says it is non-zero.
    pub deadline_misses: u32,
    /// Flags: bit 0 deadline missed, bit 1 state sample missing (stale), bit 2 torque
    /// clamped, bit 3 torque rate-limited, bit 4 fault hold, bit 5 the active controller was
    /// reset (`Controller::reset`) before this cycle's step, bit 6 the joint state received
    /// this cycle was refused (`bad_state`), bit 7 the wrench guard's compliant stop.
    pub flags: u32,
    /// How many `SetObstacles` requests the loop has applied (0: the configured obstacles
    /// still stand), and the obstacles in effect this cycle (issue 13). Not a per-cycle topic:
    /// the recorder writes an `obstacles_set` event where the count changes (and at the start
    /// of each file once it is non-zero), which the re-simulation applies at that cycle. A
    /// decoded record has 0 and the empty set.
    pub obstacles_applied: u32,
    pub obstacles: ObstacleSet,
}

impl CycleRecord {
    pub const FLAG_DEADLINE_MISS: u32 = 1 << 0;
    pub const FLAG_STALE_STATE: u32 = 1 << 1;
    pub const FLAG_TORQUE_CLAMPED: u32 = 1 << 2;
    pub const FLAG_TORQUE_RATE_LIMITED: u32 = 1 << 3;
    pub const FLAG_FAULT_HOLD: u32 = 1 << 4;
    /// The loop reset the active controller at the measured state this cycle, before its
    /// step (first cycle, plant return, switch, Resume after a fault). Not set for the reset
    /// of the fault-hold controller after a non-finite torque (that happens after the step).
    pub const FLAG_CONTROLLER_RESET: u32 = 1 << 5;
    /// The joint state received this cycle was refused (invalid, from a second plant, out of
    /// sequence, or an impossible jump): the loop raised `bad_state` and did not use it.
    pub const FLAG_STATE_REFUSED: u32 = 1 << 6;
    /// The loop is in the wrench guard's compliant stop (`wrench_limit`): the torque sent is
    /// gravity compensation and joint damping; the active controller was not stepped (its
    /// `tau_controller` slot holds the stop torque before the torque guard).
    pub const FLAG_WRENCH_STOP: u32 = 1 << 7;
}

/// Which goal a cycle record holds (`CycleRecord::goal_kind`; the `/joint_desired` byte).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[repr(u8)]
pub enum GoalKind {
    /// No goal recorded (recordings made before the goal was recorded).
    #[default]
    NotRecorded = 0,
    /// Joint-space goal in `goal_q`, `goal_qd`, `goal_qdd`.
    Joint = 1,
    /// Task-space goal in `goal_position`, `goal_orientation`, `goal_twist`, `goal_accel`.
    Task = 2,
}

impl GoalKind {
    pub fn from_u8(v: u8) -> Option<Self> {
        match v {
            0 => Some(GoalKind::NotRecorded),
            1 => Some(GoalKind::Joint),
            2 => Some(GoalKind::Task),
            _ => None,
        }
    }
}

/// Why the controller input of a recorded cycle cannot be rebuilt.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
pub enum UnrecordedInput {
    #[error(
        "task-space reference without its twist and acceleration (a recording made before \
         they were recorded)"
    )]
    TaskRates,
}

/// `[x, y, z]` and `[w, x, y, z]` of a pose.
pub fn pose_arrays(pose: &Isometry3<f64>) -> ([f64; 3], [f64; 4]) {
    let t = pose.translation.vector;
    let r = pose.rotation;
    ([t[0], t[1], t[2]], [r.w, r.i, r.j, r.k])
}

/// The pose of `[x, y, z]` and `[w, x, y, z]` as recorded. The quaternion was a unit
/// quaternion's: rebuilding it unchecked gives back the same bits (normalising again could
/// round differently).
pub fn pose_from_arrays(p: &[f64; 3], o: &[f64; 4]) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(p[0], p[1], p[2]),
        UnitQuaternion::new_unchecked(Quaternion::new(o[0], o[1], o[2], o[3])),
    )
}

fn vec6(v: &Vector6<f64>) -> [f64; 6] {
    [v[0], v[1], v[2], v[3], v[4], v[5]]
}

fn jvec<const N: usize>(v: &[f64; MAX_DOF]) -> JVec<N> {
    JVec::<N>::from_column_slice(&v[..N])
}

impl CycleRecord {
    /// The measured joint state the cycle used (positions, velocities, torques, wrench).
    pub fn set_measured(&mut self, s: &JointState) {
        self.state_seq = s.seq;
        self.q = s.q;
        self.qd = s.qd;
        self.tau_measured = s.tau;
        self.wrench = s.wrench;
    }

    /// The reference handed to the controller: joint (`q_des`, `qd_des`, `qdd_des`; task
    /// fields NaN) or task (the pose in `ee_*_des`, the twist and acceleration; joint fields
    /// NaN). The desired pose of a joint reference (its FK) is the caller's to record
    /// ([`CycleRecord::set_ee_poses`]).
    pub fn set_reference<const N: usize>(&mut self, reference: &Reference<N>) {
        match reference {
            Reference::Joint(j) => {
                self.q_des = to_wire_array(j.q.as_slice());
                self.qd_des = to_wire_array(j.qd.as_slice());
                self.qdd_des = to_wire_array(j.qdd.as_slice());
                self.task_twist_des = [f64::NAN; 6];
                self.task_accel_des = [f64::NAN; 6];
            }
            Reference::Task(t) => {
                self.q_des = [f64::NAN; MAX_DOF];
                self.qd_des = [f64::NAN; MAX_DOF];
                self.qdd_des = [f64::NAN; MAX_DOF];
                self.task_twist_des = vec6(&t.twist);
                self.task_accel_des = vec6(&t.accel);
                // The task pose is a controller input: recorded even without FK poses.
                (self.ee_position_des, self.ee_orientation_des) = pose_arrays(&t.pose);
            }
        }
    }

    /// The goal handed to the controller (`ControlInput::goal`).
    pub fn set_goal<const N: usize>(&mut self, goal: &Reference<N>) {
        match goal {
            Reference::Joint(j) => {
                self.goal_kind = GoalKind::Joint;
                self.goal_q = to_wire_array(j.q.as_slice());
                self.goal_qd = to_wire_array(j.qd.as_slice());
                self.goal_qdd = to_wire_array(j.qdd.as_slice());
                self.goal_position = [f64::NAN; 3];
                self.goal_orientation = [f64::NAN; 4];
                self.goal_twist = [f64::NAN; 6];
                self.goal_accel = [f64::NAN; 6];
            }
            Reference::Task(t) => {
                self.goal_kind = GoalKind::Task;
                self.goal_q = [f64::NAN; MAX_DOF];
                self.goal_qd = [f64::NAN; MAX_DOF];
                self.goal_qdd = [f64::NAN; MAX_DOF];
                (self.goal_position, self.goal_orientation) = pose_arrays(&t.pose);
                self.goal_twist = vec6(&t.twist);
                self.goal_accel = vec6(&t.accel);
            }
        }
    }

    /// The measured end-effector pose and, for a joint reference, the desired one (FK of the
    /// reference); only worth computing when recording.
    pub fn set_ee_poses(&mut self, measured: &Isometry3<f64>, desired: Option<&Isometry3<f64>>) {
        (self.ee_position, self.ee_orientation) = pose_arrays(measured);
        if let Some(d) = desired {
            (self.ee_position_des, self.ee_orientation_des) = pose_arrays(d);
        }
    }

    /// The measured joint positions and velocities.
    pub fn measured<const N: usize>(&self) -> (JVec<N>, JVec<N>) {
        (jvec(&self.q), jvec(&self.qd))
    }

    /// The reference the loop handed the controller, or why it cannot be rebuilt.
    pub fn reference<const N: usize>(&self) -> Result<Reference<N>, UnrecordedInput> {
        if self.q_des[..N].iter().all(|v| v.is_finite()) {
            return Ok(Reference::Joint(JointReference {
                q: jvec(&self.q_des),
                qd: jvec(&self.qd_des),
                qdd: jvec(&self.qdd_des),
            }));
        }
        if self
            .task_twist_des
            .iter()
            .chain(&self.task_accel_des)
            .any(|v| !v.is_finite())
        {
            return Err(UnrecordedInput::TaskRates);
        }
        Ok(Reference::Task(TaskReference {
            pose: pose_from_arrays(&self.ee_position_des, &self.ee_orientation_des),
            twist: Vector6::from_column_slice(&self.task_twist_des),
            accel: Vector6::from_column_slice(&self.task_accel_des),
        }))
    }

    /// Whether the goal was recorded (recordings made before it was give none).
    pub fn goal_recorded(&self) -> bool {
        self.goal_kind != GoalKind::NotRecorded
    }

    /// The goal the loop handed the controller (`None`: not recorded).
    pub fn goal<const N: usize>(&self) -> Option<Reference<N>> {
        match self.goal_kind {
            GoalKind::Joint => Some(Reference::Joint(JointReference {
                q: jvec(&self.goal_q),
                qd: jvec(&self.goal_qd),
                qdd: jvec(&self.goal_qdd),
            })),
            GoalKind::Task => Some(Reference::Task(TaskReference {
                pose: pose_from_arrays(&self.goal_position, &self.goal_orientation),
                twist: Vector6::from_column_slice(&self.goal_twist),
                accel: Vector6::from_column_slice(&self.goal_accel),
            })),
            GoalKind::NotRecorded => None,
        }
    }

    /// What the controller was given this cycle, for a loop of period `dt` s: the recorded
    /// time, measured state, measured torque and wrench, reference and goal (the reference
    /// where no goal was recorded).
    pub fn control_input<const N: usize>(
        &self,
        dt: f64,
    ) -> Result<ControlInput<N>, UnrecordedInput> {
        let (q, qd) = self.measured::<N>();
        let reference = self.reference::<N>()?;
        Ok(ControlInput {
            t: self.t_ns as f64 * 1e-9,
            dt,
            q,
            qd,
            tau_measured: jvec(&self.tau_measured),
            wrench: Vector6::from_column_slice(&self.wrench),
            reference,
            goal: self.goal::<N>().unwrap_or(reference),
        })
    }
}
