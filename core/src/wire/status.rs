//! Daemon -> clients: the status published at about 50 Hz.

use iceoryx2::prelude::ZeroCopySend;

use super::{LastCommand, PROTOCOL_VERSION};
use crate::MAX_DOF;

/// What the daemon is doing.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
pub enum DaemonState {
    /// Services open, waiting for the first joint state.
    WaitingForPlant = 0,
    /// The loop runs and the plant answers.
    Running = 1,
    /// The loop runs in a fault hold (see the faults).
    FaultHold = 2,
    /// Shutting down (SIGTERM/SIGINT received).
    Stopping = 3,
}

impl DaemonState {
    pub fn from_u8(v: u8) -> Option<Self> {
        Some(match v {
            0 => DaemonState::WaitingForPlant,
            1 => DaemonState::Running,
            2 => DaemonState::FaultHold,
            3 => DaemonState::Stopping,
            _ => return None,
        })
    }
    pub fn name(self) -> &'static str {
        match self {
            DaemonState::WaitingForPlant => "waiting_for_plant",
            DaemonState::Running => "running",
            DaemonState::FaultHold => "fault_hold",
            DaemonState::Stopping => "stopping",
        }
    }
}

/// How the daemon's loop is clocked (`Status::mode`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
pub enum TimingMode {
    /// Absolute deadlines every period.
    Realtime = 0,
    /// No sleeping: each cycle waits for the plant's answer; simulated time.
    Fast = 1,
}

impl TimingMode {
    pub fn from_u8(v: u8) -> Option<Self> {
        match v {
            0 => Some(TimingMode::Realtime),
            1 => Some(TimingMode::Fast),
            _ => None,
        }
    }

    /// `realtime`, `fast` (as in the configuration and the recordings' metadata).
    pub fn name(self) -> &'static str {
        match self {
            TimingMode::Realtime => "realtime",
            TimingMode::Fast => "fast",
        }
    }
}

/// Where the active trajectory stands.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
pub enum TrajectoryState {
    None = 0,
    Executing = 1,
    Succeeded = 2,
    Aborted = 3,
    Preempted = 4,
    Cancelled = 5,
}

impl TrajectoryState {
    pub fn from_u8(v: u8) -> Option<Self> {
        Some(match v {
            0 => TrajectoryState::None,
            1 => TrajectoryState::Executing,
            2 => TrajectoryState::Succeeded,
            3 => TrajectoryState::Aborted,
            4 => TrajectoryState::Preempted,
            5 => TrajectoryState::Cancelled,
            _ => return None,
        })
    }
    pub fn name(self) -> &'static str {
        match self {
            TrajectoryState::None => "none",
            TrajectoryState::Executing => "executing",
            TrajectoryState::Succeeded => "succeeded",
            TrajectoryState::Aborted => "aborted",
            TrajectoryState::Preempted => "preempted",
            TrajectoryState::Cancelled => "cancelled",
        }
    }
}

/// Why a trajectory was aborted (`TrajectoryProgress::abort_reason`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[repr(u8)]
pub enum AbortReason {
    #[default]
    None = 0,
    /// The plant stopped answering.
    PlantLost = 1,
    /// A fault hold: the controller produced a non-finite torque (`nonfinite_torque`), or the
    /// loop refused the plant's joint states (`bad_state`). Status names it `fault`.
    Fault = 2,
    /// The daemon is shutting down.
    Shutdown = 3,
    /// The tracking error exceeded the path tolerance.
    PathTolerance = 4,
    /// The goal was not reached within the goal tolerance in the goal time.
    GoalTolerance = 5,
}

impl AbortReason {
    /// The reason of a status byte (an unknown value reads as `None`).
    pub fn from_u8(v: u8) -> Self {
        match v {
            1 => AbortReason::PlantLost,
            2 => AbortReason::Fault,
            3 => AbortReason::Shutdown,
            4 => AbortReason::PathTolerance,
            5 => AbortReason::GoalTolerance,
            _ => AbortReason::None,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            AbortReason::None => "none",
            AbortReason::PathTolerance => "path_tolerance",
            AbortReason::GoalTolerance => "goal_tolerance",
            AbortReason::PlantLost => "plant_lost",
            AbortReason::Fault => "fault",
            AbortReason::Shutdown => "shutdown",
        }
    }
}

/// Progress of the most recent trajectory.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, ZeroCopySend)]
pub struct TrajectoryProgress {
    /// Trajectory id (0 = none yet).
    pub id: u64,
    /// [`TrajectoryState`] as `u8`.
    pub state: u8,
    /// [`AbortReason`] as `u8` when aborted (0 = none).
    pub abort_reason: u8,
    /// 1 while a hold (pause) is in effect on the executing trajectory (protocol 2).
    pub held: u8,
    /// 1 when the trajectory was accepted under `reach = "boundary"` with poses beyond the
    /// workspace (its tolerances then apply to the reachable projection), else 0 (the
    /// [`crate::trajectory::ReachPolicy`] value; a reserved byte before issue 16).
    pub reach: u8,
    /// End-effector position distance from the commanded goal, m (`Progress::goal_residual`;
    /// f32 in the former reserved bytes: the wire layout is unchanged).
    pub goal_residual: f32,
    /// Fraction of the trajectory's duration done, in [0, 1].
    pub fraction: f64,
    /// Current tracking error: joint position error norm, rad (task position error, m, for
    /// task-space trajectories).
    pub tracking_error: f64,
}

const _: () = assert!(core::mem::size_of::<TrajectoryProgress>() == 32);

/// p50, p99, p99.9 and maximum of a distribution, ns.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, ZeroCopySend)]
pub struct Percentiles {
    pub p50: u32,
    pub p99: u32,
    pub p999: u32,
    pub max: u32,
}

/// Timing statistics since the daemon started.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, ZeroCopySend)]
pub struct TimingStats {
    /// Wake-up latency: actual wake time minus the absolute deadline, ns.
    pub wake_latency_ns: Percentiles,
    /// Compute time per cycle: the control computation (sample checks, commands, trajectory
    /// sampling, controller, torque guard, cycle record), ns.
    pub compute_ns: Percentiles,
    /// Whole cycle: from wake-up to the command published (adds receiving the state and
    /// publishing the command over iceoryx2), ns.
    pub cycle_ns: Percentiles,
    /// Cycles whose wake-up came later than one full period after the deadline (the schedule
    /// skipped at least one period).
    pub deadline_misses: u64,
    /// Cycles without a fresh joint state.
    pub missing_samples: u64,
    /// Cycles that found more than one new joint state (the plant ran ahead; older dropped).
    pub skipped_samples: u64,
    /// Samples that repeated the previous sequence number.
    pub duplicate_samples: u64,
    /// Cycle records dropped because the recorder ring was full.
    pub recorder_drops: u64,
    /// Cycles whose torque was clamped to the torque limits / rate-limited by the guard.
    pub clamped_cycles: u64,
    pub rate_limited_cycles: u64,
}

const _: () = assert!(core::mem::size_of::<TimingStats>() == 104);

/// The daemon's status.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, ZeroCopySend)]
#[type_name("armd::wire::Status")]
pub struct Status {
    /// [`PROTOCOL_VERSION`] of the sender.
    pub protocol: u32,
    pub dof: u32,
    /// [`DaemonState`] as `u8`.
    pub state: u8,
    /// 0 = realtime, 1 = fast.
    /// [`TimingMode`] as `u8`.
    pub mode: u8,
    /// Index of the active controller in the daemon's table.
    pub controller_index: u8,
    /// 1 when the loop runs with SCHED_FIFO + mlockall, 0 otherwise.
    pub rt_active: u8,
    /// [`super::Faults`] bits.
    pub faults: u32,
    /// Name of the active controller, NUL-padded (32 bytes since protocol 3: at 16,
    /// `backstepping-task` and `backstepping-task-jhat` both read `backstepping-tas`).
    pub controller: [u8; STATUS_CONTROLLER_NAME],
    /// Name of the robot, NUL-padded.
    pub robot: [u8; 16],
    /// Cycles run since start.
    pub cycles: u64,
    /// The loop's time, ns since the loop started (simulated in fast mode).
    pub t_ns: u64,
    /// Cycle at which the last fresh joint state arrived.
    pub last_state_cycle: u64,
    /// Cycle at which `plant_lost` was last raised (0 = never).
    pub plant_lost_cycle: u64,
    /// Number of times the daemon re-anchored a hold at the measured position after a
    /// returning plant.
    pub reanchors: u64,
    /// Measured joint positions and velocities from the newest state.
    pub q: [f64; MAX_DOF],
    pub qd: [f64; MAX_DOF],
    /// Last torque command sent, N m.
    pub tau: [f64; MAX_DOF],
    /// Largest per-cycle change of any commanded joint torque, N m, over the cycles since the
    /// previous status sample (a torque-jump detector).
    pub torque_step_max: f64,
    /// The active controller's stability margin, where it has one (`compliance`: the running
    /// inf σmin(J Kp⁻¹ Jᵀ) at the measured q over σmax(Q), Kazerooni 1990 (14); the bound
    /// holds above 1); NaN otherwise.
    pub contact_margin: f64,
    /// [`StatusWarnings`] bits: conditions worth an operator's eye that are not faults.
    pub warnings: u32,
    /// Point obstacles the controllers with an obstacle subtask avoid now (the HyRiSo laws:
    /// `[controllers.hyriso.subtasks] obstacles`, then every `SetObstacles` request); 0 when
    /// no controller of the table has one. A reserved word before (always 0): the layout is
    /// unchanged.
    pub obstacles: u32,
    pub trajectory: TrajectoryProgress,
    pub timing: TimingStats,
    /// The last commanding request answered and its client (protocol 4; filled in by the
    /// status thread, never by the loop).
    pub last_command: LastCommand,
}

/// Bytes of [`Status::controller`].
pub const STATUS_CONTROLLER_NAME: usize = 32;

const _: () = assert!(core::mem::size_of::<Status>() == 544);

/// Bits of [`Status::warnings`].
pub struct StatusWarnings;

impl StatusWarnings {
    /// The active controller's [`Status::contact_margin`] is below 1: the sufficient
    /// condition for stable contact (Kazerooni 1990 (14)) no longer holds along the motion.
    pub const CONTACT_MARGIN: u32 = 1 << 0;

    /// Names of the set bits, in bit order.
    pub fn names(bits: u32) -> Vec<&'static str> {
        [(Self::CONTACT_MARGIN, "contact_margin")]
            .iter()
            .filter(|(b, _)| bits & b != 0)
            .map(|(_, n)| *n)
            .collect()
    }
}

impl Status {
    pub fn zeroed() -> Self {
        Self {
            protocol: PROTOCOL_VERSION,
            dof: 0,
            state: DaemonState::WaitingForPlant as u8,
            mode: 0,
            controller_index: 0,
            rt_active: 0,
            faults: 0,
            controller: [0; STATUS_CONTROLLER_NAME],
            robot: [0; 16],
            cycles: 0,
            t_ns: 0,
            last_state_cycle: 0,
            plant_lost_cycle: 0,
            reanchors: 0,
            q: [0.0; MAX_DOF],
            qd: [0.0; MAX_DOF],
            tau: [0.0; MAX_DOF],
            torque_step_max: 0.0,
            contact_margin: f64::NAN,
            warnings: 0,
            obstacles: 0,
            trajectory: TrajectoryProgress {
                id: 0,
                state: TrajectoryState::None as u8,
                abort_reason: 0,
                held: 0,
                reach: 0,
                goal_residual: 0.0,
                fraction: 0.0,
                tracking_error: 0.0,
            },
            timing: TimingStats::default(),
            last_command: LastCommand::default(),
        }
    }
}
