//! The record of one control cycle, handed from the loop to the recorder thread.

use crate::control::ControlDiagnostics;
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
    /// The goal handed to the controller (`ControlInput::goal`): `GOAL_*` kind, then the
    /// joint goal (NaN for a task goal) or the task goal (NaN for a joint goal); pose as
    /// position (m) and unit quaternion (w, x, y, z).
    pub goal_kind: u8,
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
    /// this cycle was refused (`bad_state`).
    pub flags: u32,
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

    /// `goal_kind`: no goal recorded (recordings made before the goal was recorded).
    pub const GOAL_NOT_RECORDED: u8 = 0;
    /// `goal_kind`: joint-space goal in `goal_q`, `goal_qd`, `goal_qdd`.
    pub const GOAL_JOINT: u8 = 1;
    /// `goal_kind`: task-space goal in `goal_position`, `goal_orientation`, `goal_twist`,
    /// `goal_accel`.
    pub const GOAL_TASK: u8 = 2;
}
