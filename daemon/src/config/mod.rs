//! armd configuration (TOML). Every field has a serde default and [`DEFAULT_CONFIG_TOML`] is
//! embedded, so the daemon starts without any file.
//!
//! Sections owned by other parts of the daemon are added next to these (`[recording]`,
//! `[trajectory]`, `[controllers.hybrid]`, ...). Unknown sections are kept as raw TOML in
//! [`DaemonConfig::extra`] so that a section added by a newer component never makes an older
//! build refuse the file; unknown keys inside a known section are errors.
//!
//! Every numeric setting has a documented range (docs/runtime.md, "Configuration"), checked
//! by [`DaemonConfig::check`] before anything starts: a value outside it is a
//! [`ConfigError`] naming the key, the range and the value, and `armd` exits with code 2.
//! Settings that would loosen a safety function beyond the robot's own limits are refused
//! unless `[guard] allow_beyond_robot_limits = true`; the daemon then logs each such setting
//! and raises the `safety_override` warning flag in its status.

pub mod access;
pub mod cli;
pub mod control;
pub mod trajectory;

use std::path::Path;

use armd_core::control::registry::{self, build_table, RegistryError};
use armd_core::model::{robot_by_name, JVec, RobotModel, RobotVisitor};
use armd_core::wire::TimingMode;

use crate::control_loop::wrench_guard::WrenchGuard;
use armd_ipc::config_file::{self, ConfigFileError, OutOfRange};
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// The configuration documented in docs/runtime.md, as a file a user can start from.
pub const DEFAULT_CONFIG_TOML: &str = include_str!("../../../systemd/armd.toml");

/// How the loop is clocked.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize, Serialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum LoopMode {
    /// Absolute 1 ms deadlines on CLOCK_MONOTONIC, SCHED_FIFO where permitted.
    Realtime,
    /// No sleeping: wait for the plant's answer to every command. Simulated time.
    Fast,
}

impl LoopMode {
    /// The mode as the status and the recordings name it.
    pub fn timing(self) -> TimingMode {
        match self {
            LoopMode::Realtime => TimingMode::Realtime,
            LoopMode::Fast => TimingMode::Fast,
        }
    }
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(default)]
pub struct DaemonConfig {
    /// Robot registry name.
    pub robot: String,
    /// Instance name: services `armd/<instance>/...`.
    pub instance: String,
    pub mode: LoopMode,
    /// Controller active at start (registry name).
    pub controller: String,
    #[serde(rename = "loop")]
    pub cycle: LoopConfig,
    pub rt: RtConfig,
    pub guard: GuardConfig,
    pub status: StatusConfig,
    pub controllers: ControllersConfig,
    /// `[control]`: client-facing service limits, validation worker priority.
    pub control: crate::config::control::ControlConfig,
    /// `[ipc]`: the private iceoryx2 root directory (docs/runtime.md).
    pub ipc: armd_ipc::iceoryx::IpcConfig,
    /// Sections owned by other components (recording, trajectory, ...), kept raw.
    #[serde(flatten)]
    pub extra: toml::Table,
}

impl Default for DaemonConfig {
    fn default() -> Self {
        Self {
            robot: "puma560".into(),
            instance: "arm0".into(),
            mode: LoopMode::Realtime,
            controller: "hold".into(),
            cycle: LoopConfig::default(),
            rt: RtConfig::default(),
            guard: GuardConfig::default(),
            status: StatusConfig::default(),
            controllers: ControllersConfig::default(),
            control: crate::config::control::ControlConfig::default(),
            ipc: armd_ipc::iceoryx::IpcConfig::default(),
            extra: toml::Table::new(),
        }
    }
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct LoopConfig {
    /// Control period, s.
    pub period: f64,
    /// Consecutive cycles without a fresh joint state before `plant_lost`.
    pub plant_lost_after: u32,
    /// Fast mode: how long (wall time, s) to wait for the plant's answer before counting the
    /// sample as missing.
    pub fast_sample_timeout: f64,
    /// Capacity of the loop -> recorder ring, cycle records.
    pub recorder_ring: usize,
    /// Capacity of the command rings (server -> loop and back).
    pub command_ring: usize,
}

impl Default for LoopConfig {
    fn default() -> Self {
        Self {
            period: 1e-3,
            // 20, not 5: this VM stalls a CPU for 5-10 ms many times a minute, and a 5-cycle
            // threshold declared a live plant lost each time (docs/runtime.md, "Plant loss").
            plant_lost_after: 20,
            fast_sample_timeout: 0.1,
            // 32 768 records (54 MB, 32.8 s at 1 kHz), not 4096 (4.1 s): the recorder thread's
            // writes stalled for about 14 s while another process wrote 481 MB to the same
            // disk (the 60-minute soak, docs/runtime.md), and a 4.1 s ring dropped 10 141
            // records. Locked memory stays within armd.service's LimitMEMLOCK (160 MB).
            recorder_ring: 32_768,
            command_ring: 64,
        }
    }
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct RtConfig {
    /// CPU the loop thread is pinned to (`-1` = no pinning).
    pub cpu: i32,
    /// SCHED_FIFO priority of the loop thread (1..99).
    pub priority: i32,
    /// Lock all memory (mlockall) before the loop starts.
    pub mlockall: bool,
    /// Refuse to start when real-time scheduling is not permitted (also `--strict-rt`).
    pub strict: bool,
    /// CPU for the other threads (status, recorder, control server); `-1` = no pinning.
    pub housekeeping_cpu: i32,
    /// CPU idle-latency request held on `/dev/cpu_dma_latency` while the loop runs in
    /// realtime mode, us (`-1` = none). 0 keeps idle CPUs polling, as cyclictest does.
    pub cpu_dma_latency_us: i32,
}

impl RtConfig {
    /// The settings of the loop thread.
    pub fn settings(&self) -> armd_ipc::rt::RtSettings {
        armd_ipc::rt::RtSettings {
            cpu: self.cpu,
            priority: self.priority,
            mlockall: self.mlockall,
            cpu_dma_latency_us: (self.cpu_dma_latency_us >= 0).then_some(self.cpu_dma_latency_us),
        }
    }
}

impl Default for RtConfig {
    fn default() -> Self {
        Self {
            cpu: 1,
            priority: 80,
            mlockall: true,
            strict: false,
            housekeeping_cpu: 0,
            cpu_dma_latency_us: 0,
        }
    }
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct GuardConfig {
    /// Torque limits, N m per joint (one value = all joints). Empty = the robot model's
    /// limits. A value above the robot's limit is refused unless
    /// `allow_beyond_robot_limits`.
    pub tau_max: Vec<f64>,
    /// Largest torque change per second, N m/s per joint (one value = all joints). The guard
    /// limits the change per cycle to `tau_rate_max * period`.
    pub tau_rate_max: Vec<f64>,
    /// Accept `tau_max` values above the robot model's own torque limits. Logged at start and
    /// shown in status as the `safety_override` warning flag while in use.
    pub allow_beyond_robot_limits: bool,
    /// Limit on the measured end-effector wrench (base frame): above it the loop enters the
    /// compliant stop and raises `wrench_limit`. Absent = no wrench guard (the default: the
    /// limit depends on the task and on the person or object in contact, and a plant without
    /// a force sensor reports a zero wrench; see docs/runtime.md, "Wrench guard").
    #[serde(skip_serializing_if = "Option::is_none")]
    pub wrench_max: Option<WrenchMaxConfig>,
    /// Joint damping of the compliant stop, N m s/rad per joint (one value = all joints).
    /// Empty = the robot's `hold` damping (`controllers.hold.kd` defaults), which is known to
    /// be stable at the loop period for each built-in robot.
    pub wrench_stop_damping: Vec<f64>,
}

/// `[guard] wrench_max = { force = ..., moment = ... }`.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct WrenchMaxConfig {
    /// Largest end-effector force magnitude ‖f‖, N.
    pub force: f64,
    /// Largest end-effector moment magnitude ‖n‖ (about the tool point), N m.
    pub moment: f64,
}

impl Default for GuardConfig {
    fn default() -> Self {
        Self {
            tau_max: Vec::new(),
            tau_rate_max: vec![20_000.0],
            allow_beyond_robot_limits: false,
            wrench_max: None,
            wrench_stop_damping: Vec::new(),
        }
    }
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct StatusConfig {
    /// Status publication rate, Hz.
    pub rate: f64,
    /// systemd watchdog: pet at this fraction of WATCHDOG_USEC.
    pub watchdog_fraction: f64,
}

impl Default for StatusConfig {
    fn default() -> Self {
        Self {
            rate: 50.0,
            watchdog_fraction: 0.5,
        }
    }
}

pub use armd_core::control::registry::{ControllersConfig, HoldConfig, JointConfig};

/// A configuration that cannot be used: unreadable, unparsable, or a value out of range.
/// `armd` exits with code 2 on any of these. Messages name the key (as written in the TOML
/// file), the accepted range and the value found.
#[derive(Debug, Error)]
pub enum ConfigError {
    /// A `[control]` setting out of its range.
    #[error(transparent)]
    Control(#[from] crate::config::control::ControlConfigError),
    /// The file was refused before parsing (not a regular file, too large, unreadable) or is
    /// not the expected TOML.
    #[error(transparent)]
    File(#[from] ConfigFileError),
    #[error("{key}: must be in {range}, got {value}")]
    OutOfRange {
        key: String,
        range: String,
        value: String,
    },
    /// The controller table cannot be built (gains, `[controllers.hybrid]`, the tracking or
    /// the initial controller).
    #[error(transparent)]
    Controllers(#[from] RegistryError),
    #[error(
        "guard.tau_max: joint {joint}: {value} N m is above robot {robot}'s limit of {limit} N m \
         (set [guard] allow_beyond_robot_limits = true to allow it)"
    )]
    BeyondRobotLimit {
        robot: String,
        joint: usize,
        value: String,
        limit: String,
    },
    #[error("guard.tau_max: robot {robot} has no torque limits; set guard.tau_max")]
    NoRobotTorqueLimit { robot: String },
    #[error(
        "guard.wrench_stop_damping: robot {robot} has no default hold damping; set \
         guard.wrench_stop_damping (N m s/rad per joint) with guard.wrench_max"
    )]
    NoDefaultStopDamping { robot: String },
    #[error("{key}: CPU {cpu} does not exist (this machine has CPUs 0..={last}); -1 = no pinning")]
    NoSuchCpu {
        key: &'static str,
        cpu: i32,
        last: usize,
    },
    #[error("robot: {message}")]
    UnknownRobot { message: String },
    #[error("instance: {message}")]
    Instance { message: String },
    /// A section parsed by another component (`[recording]`, `[trajectory]`, `[executor]`);
    /// the message names the key.
    #[error("{message}")]
    Section { message: String },
}

pub use armd_ipc::config_file::fmt_value;

impl From<OutOfRange> for ConfigError {
    fn from(e: OutOfRange) -> Self {
        ConfigError::OutOfRange {
            key: e.key,
            range: e.range,
            value: e.value,
        }
    }
}

/// `v` in `[min, max]` (NaN is outside every range).
pub fn check_f64(key: &str, v: f64, min: f64, max: f64, unit: &str) -> Result<(), ConfigError> {
    Ok(config_file::check_f64(key, v, min, max, unit)?)
}

/// Every value of a per-joint list in `[min, max]`; the key names the joint (1-based).
fn check_each(
    key: &str,
    values: &[f64],
    min: f64,
    max: f64,
    unit: &str,
) -> Result<(), ConfigError> {
    for (i, &v) in values.iter().enumerate() {
        let k = if values.len() == 1 {
            key.to_owned()
        } else {
            format!("{key}[{}]", i + 1)
        };
        check_f64(&k, v, min, max, unit)?;
    }
    Ok(())
}

fn check_int<T: PartialOrd + std::fmt::Display>(
    key: &str,
    v: T,
    min: T,
    max: T,
    unit: &str,
) -> Result<(), ConfigError> {
    Ok(config_file::check_int(key, v, min, max, unit)?)
}

/// Expands a per-joint setting: one value applies to every joint; otherwise exactly `n`.
pub fn per_joint(field: &str, values: &[f64], n: usize) -> Result<Vec<f64>, ConfigError> {
    Ok(registry::per_joint(field, values, n)?)
}

/// The documented ranges (docs/runtime.md, "Configuration"). Bounds that depend on the
/// machine or the robot (CPUs, torque limits, joint counts) are checked in
/// [`DaemonConfig::check`].
pub mod range {
    /// `loop.period`, s.
    pub const PERIOD: (f64, f64) = (1e-4, 0.1);
    /// `loop.plant_lost_after`, cycles; also at most [`PLANT_LOST_MAX_S`] of loop time.
    pub const PLANT_LOST_AFTER: (u32, u32) = (1, 1000);
    /// Longest plant silence before `plant_lost`, s: longer effectively disables detection
    /// (the plant brakes after 20 ms by default).
    pub const PLANT_LOST_MAX_S: f64 = 1.0;
    /// `loop.fast_sample_timeout`, s of wall time (also bounds how long SIGTERM waits).
    pub const FAST_SAMPLE_TIMEOUT: (f64, f64) = (1e-3, 10.0);
    /// `loop.recorder_ring`, cycle records of 1648 B: at most 65 536 (108 MB, 65 s at 1 kHz).
    pub const RECORDER_RING: (usize, usize) = (2, 65_536);
    /// `loop.command_ring`, commands.
    pub const COMMAND_RING: (usize, usize) = (2, 4096);
    /// `rt.priority` (SCHED_FIFO).
    pub const PRIORITY: (i32, i32) = (1, 99);
    /// `rt.cpu_dma_latency_us`, us (-1 = no request; the kernel's largest is 2000 s).
    pub const CPU_DMA_LATENCY_US: (i32, i32) = (-1, armd_ipc::cpu_latency::MAX_US);
    /// `guard.tau_max`, N m (and at most the robot's limit without the override).
    pub const TAU_MAX: (f64, f64) = (1e-3, 1e5);
    /// `guard.tau_rate_max`, N m/s.
    pub const TAU_RATE_MAX: (f64, f64) = (1.0, 1e7);
    /// `guard.wrench_max.force`, N.
    pub const WRENCH_MAX_FORCE: (f64, f64) = (0.1, 1e4);
    /// `guard.wrench_max.moment`, N m.
    pub const WRENCH_MAX_MOMENT: (f64, f64) = (0.01, 1e3);
    /// `guard.wrench_stop_damping`, N m s/rad: positive (zero damping would let the arm float
    /// away under the load).
    pub const WRENCH_STOP_DAMPING: (f64, f64) = (1e-3, 1e5);
    /// `status.rate`, Hz.
    pub const STATUS_RATE: (f64, f64) = (1.0, 1000.0);
    /// `status.watchdog_fraction`: the watchdog is petted at this fraction of WatchdogSec.
    pub const WATCHDOG_FRACTION: (f64, f64) = (0.05, 0.9);
    /// `controllers.hold.kp`, N m/rad.
    pub const HOLD_KP: (f64, f64) = (0.0, 1e6);
    /// `controllers.hold.kd`, N m s/rad.
    pub const HOLD_KD: (f64, f64) = (0.0, 1e5);
    /// `controllers.joint.kp`, 1/s^2.
    pub const JOINT_KP: (f64, f64) = (0.0, 1e7);
    /// `controllers.joint.kv`, 1/s.
    pub const JOINT_KV: (f64, f64) = (0.0, 1e4);
}

fn check_cpu(key: &'static str, cpu: i32) -> Result<(), ConfigError> {
    let n = armd_ipc::rt::cpu_count();
    if cpu == -1 || (cpu >= 0 && (cpu as usize) < n) {
        return Ok(());
    }
    Err(ConfigError::NoSuchCpu {
        key,
        cpu,
        last: n - 1,
    })
}

/// Top-level sections other components own; any other unknown key is reported.
pub const KNOWN_EXTRA_SECTIONS: &[&str] = &[
    "recording",
    "trajectory",
    "executor",
    "control",
    "plant",
    "access",
];

impl DaemonConfig {
    /// Unknown top-level keys (probably typos), for a warning.
    pub fn unknown_keys(&self) -> Vec<&str> {
        self.extra
            .keys()
            .map(String::as_str)
            .filter(|k| !KNOWN_EXTRA_SECTIONS.contains(k))
            .collect()
    }

    /// The embedded defaults, overridden by `text`.
    pub fn from_toml(text: &str) -> Result<Self, toml::de::Error> {
        toml::from_str(text)
    }

    /// Reads and parses a configuration file (bounded: see `armd_ipc::bounded_read`) over
    /// the defaults. Not checked yet: see [`Self::check`].
    pub fn from_file(path: &Path) -> Result<Self, ConfigError> {
        Ok(config_file::load(path)?)
    }

    /// The range checks that need neither the robot model nor other components' sections.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let c = &self.cycle;
        check_f64(
            "loop.period",
            c.period,
            range::PERIOD.0,
            range::PERIOD.1,
            " s",
        )?;
        // At most PLANT_LOST_MAX_S of silence, whatever the period.
        let lost_max = range::PLANT_LOST_AFTER
            .1
            .min((range::PLANT_LOST_MAX_S / c.period).floor() as u32)
            .max(range::PLANT_LOST_AFTER.0);
        check_int(
            "loop.plant_lost_after",
            c.plant_lost_after,
            range::PLANT_LOST_AFTER.0,
            lost_max,
            &format!(
                " cycles (at most {} s at loop.period = {} s)",
                range::PLANT_LOST_MAX_S,
                fmt_value(c.period)
            ),
        )?;
        check_f64(
            "loop.fast_sample_timeout",
            c.fast_sample_timeout,
            range::FAST_SAMPLE_TIMEOUT.0,
            range::FAST_SAMPLE_TIMEOUT.1,
            " s",
        )?;
        check_int(
            "loop.recorder_ring",
            c.recorder_ring,
            range::RECORDER_RING.0,
            range::RECORDER_RING.1,
            " records",
        )?;
        check_int(
            "loop.command_ring",
            c.command_ring,
            range::COMMAND_RING.0,
            range::COMMAND_RING.1,
            " commands",
        )?;
        check_cpu("rt.cpu", self.rt.cpu)?;
        check_cpu("rt.housekeeping_cpu", self.rt.housekeeping_cpu)?;
        check_int(
            "rt.priority",
            self.rt.priority,
            range::PRIORITY.0,
            range::PRIORITY.1,
            "",
        )?;
        check_int(
            "rt.cpu_dma_latency_us",
            self.rt.cpu_dma_latency_us,
            range::CPU_DMA_LATENCY_US.0,
            range::CPU_DMA_LATENCY_US.1,
            " us",
        )?;
        let g = &self.guard;
        check_each(
            "guard.tau_max",
            &g.tau_max,
            range::TAU_MAX.0,
            range::TAU_MAX.1,
            " N m",
        )?;
        if g.tau_rate_max.is_empty() {
            return Err(ConfigError::OutOfRange {
                key: "guard.tau_rate_max".into(),
                range: "1 or one per joint values".into(),
                value: "[]".into(),
            });
        }
        check_each(
            "guard.tau_rate_max",
            &g.tau_rate_max,
            range::TAU_RATE_MAX.0,
            range::TAU_RATE_MAX.1,
            " N m/s",
        )?;
        if let Some(w) = &g.wrench_max {
            check_f64(
                "guard.wrench_max.force",
                w.force,
                range::WRENCH_MAX_FORCE.0,
                range::WRENCH_MAX_FORCE.1,
                " N",
            )?;
            check_f64(
                "guard.wrench_max.moment",
                w.moment,
                range::WRENCH_MAX_MOMENT.0,
                range::WRENCH_MAX_MOMENT.1,
                " N m",
            )?;
        }
        check_each(
            "guard.wrench_stop_damping",
            &g.wrench_stop_damping,
            range::WRENCH_STOP_DAMPING.0,
            range::WRENCH_STOP_DAMPING.1,
            " N m s/rad",
        )?;
        check_f64(
            "status.rate",
            self.status.rate,
            range::STATUS_RATE.0,
            range::STATUS_RATE.1,
            " Hz",
        )?;
        check_f64(
            "status.watchdog_fraction",
            self.status.watchdog_fraction,
            range::WATCHDOG_FRACTION.0,
            range::WATCHDOG_FRACTION.1,
            "",
        )?;
        let h = &self.controllers.hold;
        let j = &self.controllers.joint;
        check_each(
            "controllers.hold.kp",
            &h.kp,
            range::HOLD_KP.0,
            range::HOLD_KP.1,
            " N m/rad",
        )?;
        check_each(
            "controllers.hold.kd",
            &h.kd,
            range::HOLD_KD.0,
            range::HOLD_KD.1,
            " N m s/rad",
        )?;
        check_each(
            "controllers.joint.kp",
            &j.kp,
            range::JOINT_KP.0,
            range::JOINT_KP.1,
            " 1/s^2",
        )?;
        check_each(
            "controllers.joint.kv",
            &j.kv,
            range::JOINT_KV.0,
            range::JOINT_KV.1,
            " 1/s",
        )?;
        self.control.validate()?;
        Ok(())
    }

    /// Everything start-up needs to know is usable, checked before any thread, ring or
    /// service exists: [`Self::validate`], the robot, the per-joint settings against its joint
    /// count and torque limits, the controller table (gains, `[controllers.hybrid]`), the
    /// initial controller, and the sections of other components (`[recording]`,
    /// `[trajectory]`, `[executor]`).
    pub fn check(&self) -> Result<ConfigCheck, ConfigError> {
        self.validate()?;
        if let Some(message) = armd_ipc::node::instance_problem(&self.instance) {
            return Err(ConfigError::Instance { message });
        }
        let robot = robot_by_name(&self.robot).map_err(|e| ConfigError::UnknownRobot {
            message: e.to_string(),
        })?;
        let check = robot.visit(RobotChecks { cfg: self })?;
        crate::recorder::RecordingConfig::from_section(self.extra.get("recording")).map_err(
            |e| ConfigError::Section {
                message: e.to_string(),
            },
        )?;
        access::AccessConfig::from_section(self.extra.get("access")).map_err(|e| {
            ConfigError::Section {
                message: e.to_string(),
            }
        })?;
        trajectory::trajectory_configs(&self.extra, self.cycle.period).map_err(|e| {
            ConfigError::Section {
                message: format!("{e:#}"),
            }
        })?;
        Ok(check)
    }

    /// Fills empty controller gains with the robot's built-in defaults, so that the
    /// effective configuration (recorded with every file) names the gains actually used.
    pub fn resolve_robot_defaults(&mut self) {
        self.controllers.resolve_robot_defaults(&self.robot);
    }
}

/// What [`DaemonConfig::check`] found worth saying at start.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ConfigCheck {
    /// Settings beyond the robot's own limits, accepted because of
    /// `[guard] allow_beyond_robot_limits` (one line each, for the log). Non-empty raises
    /// the `safety_override` status flag.
    pub overrides: Vec<String>,
}

/// The torque guard's per-joint limits for robot `model`.
#[derive(Clone, Debug, PartialEq)]
pub struct GuardLimits<const N: usize> {
    pub tau_max: JVec<N>,
    pub tau_rate_max: JVec<N>,
    /// The joints whose `tau_max` exceeds the robot's limit (allowed by the override).
    pub overrides: Vec<String>,
    /// The wrench guard (`wrench_max` with its stop damping per joint), if configured.
    pub wrench: Option<WrenchGuard<N>>,
}

impl GuardConfig {
    /// Resolves `tau_max` (default: the model's limits) and `tau_rate_max` per joint, refusing
    /// a torque limit above the robot's unless `allow_beyond_robot_limits`.
    pub fn limits_for<const N: usize>(
        &self,
        model: &dyn RobotModel<N>,
    ) -> Result<GuardLimits<N>, ConfigError> {
        let robot_max = model.limits().tau_max;
        let mut overrides = Vec::new();
        let tau_max = if self.tau_max.is_empty() {
            if robot_max.iter().any(|t| !t.is_finite()) {
                return Err(ConfigError::NoRobotTorqueLimit {
                    robot: model.name().to_owned(),
                });
            }
            robot_max
        } else {
            let v = JVec::<N>::from_column_slice(&per_joint("guard.tau_max", &self.tau_max, N)?);
            for i in 0..N {
                // `v` is finite (range-checked); a NaN robot limit lets nothing through.
                if v[i] > robot_max[i] || robot_max[i].is_nan() {
                    if !self.allow_beyond_robot_limits {
                        return Err(ConfigError::BeyondRobotLimit {
                            robot: model.name().to_owned(),
                            joint: i + 1,
                            value: fmt_value(v[i]),
                            limit: fmt_value(robot_max[i]),
                        });
                    }
                    overrides.push(format!(
                        "guard.tau_max: joint {}: {} N m above robot {}'s limit of {} N m",
                        i + 1,
                        fmt_value(v[i]),
                        model.name(),
                        fmt_value(robot_max[i])
                    ));
                }
            }
            v
        };
        let tau_rate_max =
            JVec::<N>::from_column_slice(&per_joint("guard.tau_rate_max", &self.tau_rate_max, N)?);
        let wrench = match &self.wrench_max {
            None => None,
            Some(w) => {
                let damping = if self.wrench_stop_damping.is_empty() {
                    let gains = registry::default_gains(model.name()).ok_or_else(|| {
                        ConfigError::NoDefaultStopDamping {
                            robot: model.name().to_owned(),
                        }
                    })?;
                    per_joint("guard.wrench_stop_damping", gains.hold_kd, N)?
                } else {
                    per_joint("guard.wrench_stop_damping", &self.wrench_stop_damping, N)?
                };
                Some(WrenchGuard {
                    force_max: w.force,
                    moment_max: w.moment,
                    damping: JVec::<N>::from_column_slice(&damping),
                })
            }
        };
        Ok(GuardLimits {
            tau_max,
            tau_rate_max,
            overrides,
            wrench,
        })
    }
}

/// The robot-dependent part of [`DaemonConfig::check`], run once per joint count.
struct RobotChecks<'a> {
    cfg: &'a DaemonConfig,
}

impl RobotVisitor for RobotChecks<'_> {
    type Output = Result<ConfigCheck, ConfigError>;

    fn visit<const N: usize>(self, model: &dyn RobotModel<N>) -> Self::Output {
        let cfg = self.cfg;
        let guard = cfg.guard.limits_for::<N>(model)?;
        let table = build_table::<N>(&cfg.controllers, &cfg.robot)?;
        if table.index_of(&cfg.controller).is_none() {
            return Err(RegistryError::UnknownController {
                name: cfg.controller.clone(),
                available: table.names().collect::<Vec<_>>().join(", "),
            }
            .into());
        }
        Ok(ConfigCheck {
            overrides: guard.overrides,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn err(toml: &str) -> String {
        let c = DaemonConfig::from_toml(toml).unwrap();
        c.check().expect_err("refused").to_string()
    }

    #[test]
    fn embedded_defaults_parse_and_match_the_code() {
        let file = DaemonConfig::from_toml(DEFAULT_CONFIG_TOML).unwrap();
        let code = DaemonConfig::default();
        file.check().unwrap();
        assert_eq!(file.robot, code.robot);
        assert_eq!(file.cycle.period, code.cycle.period);
        assert_eq!(file.cycle.plant_lost_after, code.cycle.plant_lost_after);
        assert_eq!(
            file.cycle.fast_sample_timeout,
            code.cycle.fast_sample_timeout
        );
        assert_eq!(file.cycle.recorder_ring, code.cycle.recorder_ring);
        assert_eq!(file.cycle.command_ring, code.cycle.command_ring);
        assert_eq!(file.rt.cpu, code.rt.cpu);
        assert_eq!(file.rt.priority, code.rt.priority);
        assert_eq!(file.rt.housekeeping_cpu, code.rt.housekeeping_cpu);
        assert_eq!(file.rt.cpu_dma_latency_us, code.rt.cpu_dma_latency_us);
        assert_eq!(file.status.rate, code.status.rate);
        assert_eq!(file.status.watchdog_fraction, code.status.watchdog_fraction);
        // Gains are left to the robot's defaults in the file, as in the code.
        assert_eq!(file.controllers.joint.kp, code.controllers.joint.kp);
        assert_eq!(file.controllers.hold.kd, code.controllers.hold.kd);
        assert!(code.controllers.hold.kp.is_empty());
        assert_eq!(file.controllers.tracking, code.controllers.tracking);
        assert_eq!(file.guard.tau_rate_max, code.guard.tau_rate_max);
        assert_eq!(
            file.guard.allow_beyond_robot_limits,
            code.guard.allow_beyond_robot_limits
        );
        code.check().unwrap();
    }

    #[test]
    fn empty_file_is_fine_and_other_sections_are_kept() {
        let c =
            DaemonConfig::from_toml("[recording]\ndir = \"/tmp\"\n[controllers.hybrid]\nx = 1\n")
                .unwrap();
        assert!(c.extra.contains_key("recording"));
        assert!(c.controllers.extra.contains_key("hybrid"));
    }

    #[test]
    fn bad_values_are_named_with_their_range() {
        assert_eq!(
            err("[loop]\nperiod = 2.0\n"),
            "loop.period: must be in [0.0001, 0.1] s, got 2"
        );
        let e = DaemonConfig::from_toml("[loop]\nperiodd = 1\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("periodd"), "{e}");
        assert_eq!(
            per_joint("guard.tau_max", &[1.0, 2.0], 6)
                .unwrap_err()
                .to_string(),
            "guard.tau_max: 2 values given, the robot has 6 joints (give 1 or 6)"
        );
        assert_eq!(
            err("[guard]\ntau_max = [1.0, 2.0]\n"),
            "guard.tau_max: 2 values given, the robot has 6 joints (give 1 or 6)"
        );
        assert_eq!(
            err("[status]\nrate = nan\n"),
            "status.rate: must be in [1, 1000] Hz, got NaN"
        );
        assert_eq!(
            err("[controllers.joint]\nkv = [1, 1, 1, 1, 1, -1]\n"),
            "controllers.joint.kv[6]: must be in [0, 10000] 1/s, got -1"
        );
    }

    #[test]
    fn regression_huge_recorder_ring_aborted_the_process_on_allocation() {
        assert_eq!(
            err("[loop]\nrecorder_ring = 9223372036854775807\n"),
            "loop.recorder_ring: must be in 2..=65536 records, got 9223372036854775807"
        );
        assert_eq!(
            err("[loop]\ncommand_ring = 1000000000000\n"),
            "loop.command_ring: must be in 2..=4096 commands, got 1000000000000"
        );
    }

    #[test]
    fn regression_fast_sample_timeout_1e308_panicked_in_duration() {
        assert_eq!(
            err("[loop]\nfast_sample_timeout = 1e308\n"),
            "loop.fast_sample_timeout: must be in [0.001, 10] s, got 1e308"
        );
        assert_eq!(
            err("[loop]\nfast_sample_timeout = -inf\n"),
            "loop.fast_sample_timeout: must be in [0.001, 10] s, got -inf"
        );
    }

    #[test]
    fn regression_plant_lost_after_u32_max_disabled_plant_loss_detection() {
        assert_eq!(
            err("[loop]\nplant_lost_after = 4294967295\n"),
            "loop.plant_lost_after: must be in 1..=1000 cycles (at most 1 s at loop.period = 0.001 s), got 4294967295"
        );
        // The bound is one second of loop time whatever the period.
        assert_eq!(
            err("[loop]\nperiod = 0.01\nplant_lost_after = 101\n"),
            "loop.plant_lost_after: must be in 1..=100 cycles (at most 1 s at loop.period = 0.01 s), got 101"
        );
        assert!(DaemonConfig::from_toml("[loop]\nplant_lost_after = 20\n")
            .unwrap()
            .check()
            .is_ok());
    }

    #[test]
    fn regression_watchdog_fraction_5_was_accepted() {
        assert_eq!(
            err("[status]\nwatchdog_fraction = 5\n"),
            "status.watchdog_fraction: must be in [0.05, 0.9], got 5"
        );
    }

    #[test]
    fn cpu_dma_latency_is_a_request_in_us_or_minus_1_for_none() {
        assert_eq!(
            err("[rt]\ncpu_dma_latency_us = -2\n"),
            "rt.cpu_dma_latency_us: must be in -1..=2000000000 us, got -2"
        );
        let none = DaemonConfig::from_toml("[rt]\ncpu_dma_latency_us = -1\n").unwrap();
        none.check().unwrap();
        assert_eq!(none.rt.settings().cpu_dma_latency_us, None);
        assert_eq!(
            DaemonConfig::default().rt.settings().cpu_dma_latency_us,
            Some(0)
        );
    }

    #[test]
    fn regression_rt_cpu_minus_5_was_accepted() {
        assert_eq!(
            err("[rt]\ncpu = -5\n"),
            format!(
                "rt.cpu: CPU -5 does not exist (this machine has CPUs 0..={}); -1 = no pinning",
                armd_ipc::rt::cpu_count() - 1
            )
        );
        let e = err("[rt]\nhousekeeping_cpu = 4096\n");
        assert!(
            e.starts_with("rt.housekeeping_cpu: CPU 4096 does not exist"),
            "{e}"
        );
        assert!(
            DaemonConfig::from_toml("[rt]\ncpu = -1\nhousekeeping_cpu = 0\n")
                .unwrap()
                .check()
                .is_ok()
        );
    }

    #[test]
    fn the_wrench_guard_is_off_unless_set_and_its_values_are_range_checked() {
        let model = armd_core::model::puma560();
        let c = DaemonConfig::from_toml("").unwrap();
        assert_eq!(c.guard.limits_for::<6>(&model).unwrap().wrench, None);
        let c =
            DaemonConfig::from_toml("[guard]\nwrench_max = { force = 40, moment = 5 }\n").unwrap();
        c.check().unwrap();
        let w = c.guard.limits_for::<6>(&model).unwrap().wrench.unwrap();
        assert_eq!((w.force_max, w.moment_max), (40.0, 5.0));
        // The stop damping defaults to the robot's hold damping.
        assert_eq!(
            w.damping.as_slice(),
            armd_core::control::registry::default_gains("puma560")
                .unwrap()
                .hold_kd
        );
        let c = DaemonConfig::from_toml(
            "[guard]\nwrench_max = { force = 40, moment = 5 }\nwrench_stop_damping = [10]\n",
        )
        .unwrap();
        let w = c.guard.limits_for::<6>(&model).unwrap().wrench.unwrap();
        assert_eq!(w.damping, JVec::<6>::repeat(10.0));
        assert_eq!(
            err("[guard]\nwrench_max = { force = nan, moment = 5 }\n"),
            "guard.wrench_max.force: must be in [0.1, 10000] N, got NaN"
        );
        assert_eq!(
            err("[guard]\nwrench_max = { force = 40, moment = -1 }\n"),
            "guard.wrench_max.moment: must be in [0.01, 1000] N m, got -1"
        );
        assert_eq!(
            err("[guard]\nwrench_max = { force = 40, moment = 5 }\nwrench_stop_damping = [40, 0, 40, 4, 4, 4]\n"),
            "guard.wrench_stop_damping[2]: must be in [0.001, 100000] N m s/rad, got 0"
        );
        assert_eq!(
            err("[guard]\nwrench_max = { force = 40, moment = 5 }\nwrench_stop_damping = [1, 2]\n"),
            "guard.wrench_stop_damping: 2 values given, the robot has 6 joints (give 1 or 6)"
        );
        let refused = DaemonConfig::from_toml("[guard]\nwrench_max = { force = 40 }\n")
            .unwrap_err()
            .to_string();
        assert!(refused.contains("missing field `moment`"), "{refused}");
    }

    #[test]
    fn regression_guard_tau_max_1e308_disabled_the_torque_limit() {
        assert_eq!(
            err("[guard]\ntau_max = [1e308]\n"),
            "guard.tau_max: must be in [0.001, 100000] N m, got 1e308"
        );
        // Within the absolute range but above the PUMA 560's 186.4 N m on joint 2.
        assert_eq!(
            err("[guard]\ntau_max = [97.6, 250, 89.4, 24.2, 20.1, 21.3]\n"),
            "guard.tau_max: joint 2: 250 N m is above robot puma560's limit of 186.4 N m \
             (set [guard] allow_beyond_robot_limits = true to allow it)"
        );
    }

    #[test]
    fn the_override_accepts_limits_beyond_the_robots_and_reports_them() {
        let c = DaemonConfig::from_toml(
            "[guard]\ntau_max = [97.6, 250, 89.4, 24.2, 20.1, 21.3]\nallow_beyond_robot_limits = true\n",
        )
        .unwrap();
        assert_eq!(
            c.check().unwrap().overrides,
            ["guard.tau_max: joint 2: 250 N m above robot puma560's limit of 186.4 N m"]
        );
        // Set but not needed: nothing to report.
        let c = DaemonConfig::from_toml("[guard]\nallow_beyond_robot_limits = true\n").unwrap();
        assert!(c.check().unwrap().overrides.is_empty());
        // Lower limits never need it.
        let c = DaemonConfig::from_toml("[guard]\ntau_max = [10]\n").unwrap();
        assert!(c.check().unwrap().overrides.is_empty());
    }

    #[test]
    fn robot_controller_and_other_sections_are_part_of_the_check() {
        assert_eq!(
            err("robot = \"puma600\"\n"),
            "robot: unknown robot 'puma600' (known robots: puma560, elbow2, ddarm, hyriso)"
        );
        assert_eq!(
            err("controller = \"pid\"\n"),
            "controller: unknown controller \"pid\" (available: hold, joint, hybrid, task, dls, \
             sharifi2015)"
        );
        assert_eq!(
            err("[recording]\nchunk_interval_ms = 5000\n"),
            "[recording].chunk_interval_ms: must be in 1..=1000 ms (a SIGKILL loses at most this much), got 5000"
        );
        let e = err("[trajectory]\nmax_points = \"many\"\n");
        assert!(e.contains("max_points"), "{e}");
        let e = err("[controllers.hybrid]\nmu = [0.05]\n");
        assert!(e.starts_with("[controllers.hybrid]:"), "{e}");
    }

    #[test]
    fn an_instance_that_cannot_name_the_services_is_a_config_error() {
        assert_eq!(err("instance = \"\"\n"), "instance: must not be empty");
        let long = "x".repeat(300);
        let e = err(&format!("instance = \"{long}\"\n"));
        assert!(e.starts_with("instance: \"xxx"), "{e}");
        assert!(e.contains("cannot name an iceoryx2"), "{e}");
    }

    #[test]
    fn every_built_in_robot_passes_the_check_with_the_defaults() {
        for robot in armd_core::model::ROBOT_NAMES {
            let mut c = DaemonConfig {
                robot: robot.into(),
                ..DaemonConfig::default()
            };
            c.check().unwrap_or_else(|e| panic!("{robot}: {e}"));
            c.resolve_robot_defaults();
            let n = robot_by_name(robot).unwrap().dof();
            assert_eq!(c.controllers.hold.kp.len(), n, "{robot}");
            c.check().unwrap();
        }
    }
}
