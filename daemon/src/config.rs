//! armd configuration (TOML). Every field has a serde default and [`DEFAULT_CONFIG_TOML`] is
//! embedded, so the daemon starts without any file.
//!
//! Sections owned by other parts of the daemon are added next to these (`[recording]`,
//! `[trajectory]`, `[controller.hybrid]`, ...). Unknown sections are kept as raw TOML in
//! [`DaemonConfig::extra`] so that a section added by a newer component never makes an older
//! build refuse the file; unknown keys inside a known section are errors.

use serde::{Deserialize, Serialize};

/// The configuration documented in docs/runtime.md, as a file a user can start from.
pub const DEFAULT_CONFIG_TOML: &str = include_str!("../../systemd/armd.toml");

/// How the loop is clocked.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize, Serialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum LoopMode {
    /// Absolute 1 ms deadlines on CLOCK_MONOTONIC, SCHED_FIFO where permitted.
    Realtime,
    /// No sleeping: wait for the plant's answer to every command. Simulated time.
    Fast,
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
    pub control: crate::control_config::ControlConfig,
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
            control: crate::control_config::ControlConfig::default(),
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
            plant_lost_after: 5,
            fast_sample_timeout: 0.1,
            recorder_ring: 4096,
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
}

impl Default for RtConfig {
    fn default() -> Self {
        Self {
            cpu: 1,
            priority: 80,
            mlockall: true,
            strict: false,
            housekeeping_cpu: 0,
        }
    }
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct GuardConfig {
    /// Torque limits, N m per joint. Empty = the robot model's limits.
    pub tau_max: Vec<f64>,
    /// Largest torque change per second, N m/s per joint (one value = all joints). The guard
    /// limits the change per cycle to `tau_rate_max * period`.
    pub tau_rate_max: Vec<f64>,
}

impl Default for GuardConfig {
    fn default() -> Self {
        Self {
            tau_max: Vec::new(),
            tau_rate_max: vec![20_000.0],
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

/// Gains of the controllers built at start. Other controllers add their own sub-tables.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(default)]
pub struct ControllersConfig {
    /// The controller a submitted trajectory runs on when the active controller does not
    /// track trajectories (`hold`); the loop switches back when it ends. "" = off.
    pub tracking: String,
    pub hold: HoldConfig,
    pub joint: JointConfig,
    /// Sub-tables of other controllers (`[controllers.hybrid]`, ...), kept raw.
    #[serde(flatten)]
    pub extra: toml::Table,
}

impl Default for ControllersConfig {
    fn default() -> Self {
        Self {
            tracking: "joint".into(),
            hold: HoldConfig::default(),
            joint: JointConfig::default(),
            extra: toml::Table::new(),
        }
    }
}

/// `hold`: `tau = Kp (q_hold - q) - Kd qd + g(q)`.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct HoldConfig {
    /// N m/rad per joint (one value = all joints).
    pub kp: Vec<f64>,
    /// N m s/rad per joint (one value = all joints).
    pub kd: Vec<f64>,
}

impl Default for HoldConfig {
    fn default() -> Self {
        Self {
            kp: vec![400.0, 600.0, 400.0, 40.0, 40.0, 40.0],
            kd: vec![40.0, 60.0, 40.0, 4.0, 4.0, 4.0],
        }
    }
}

/// `joint`: computed torque, gains on the error acceleration.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct JointConfig {
    /// 1/s^2 per joint (one value = all joints).
    pub kp: Vec<f64>,
    /// 1/s per joint (one value = all joints).
    pub kv: Vec<f64>,
}

impl Default for JointConfig {
    fn default() -> Self {
        // Tan, Xi & Wang (2004), Section 5: KPq and KVq for the PUMA 560.
        Self {
            kp: vec![2400.0, 2400.0, 2400.0, 1100.0, 1100.0, 1100.0],
            kv: vec![50.2, 50.5, 50.1, 36.0, 36.0, 36.0],
        }
    }
}

/// Expands a per-joint setting: one value applies to every joint; otherwise exactly `n`.
pub fn per_joint(field: &str, values: &[f64], n: usize) -> Result<Vec<f64>, String> {
    match values.len() {
        1 => Ok(vec![values[0]; n]),
        l if l == n => Ok(values.to_vec()),
        l => Err(format!(
            "{field}: {l} values given, the robot has {n} joints (give 1 or {n})"
        )),
    }
}

/// Top-level sections other components own; any other unknown key is reported.
pub const KNOWN_EXTRA_SECTIONS: &[&str] =
    &["recording", "trajectory", "executor", "control", "plant"];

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

    pub fn validate(&self) -> Result<(), String> {
        let c = &self.cycle;
        if !(c.period.is_finite() && c.period >= 1e-4 && c.period <= 0.1) {
            return Err(format!(
                "loop.period: must be in [0.0001, 0.1] s, got {}",
                c.period
            ));
        }
        if c.plant_lost_after == 0 {
            return Err("loop.plant_lost_after: must be >= 1".into());
        }
        if !(c.fast_sample_timeout.is_finite() && c.fast_sample_timeout > 0.0) {
            return Err(format!(
                "loop.fast_sample_timeout: must be > 0 s, got {}",
                c.fast_sample_timeout
            ));
        }
        if c.recorder_ring < 2 || c.command_ring < 2 {
            return Err("loop.recorder_ring and loop.command_ring: must be >= 2".into());
        }
        if !(1..=99).contains(&self.rt.priority) {
            return Err(format!(
                "rt.priority: must be in 1..=99, got {}",
                self.rt.priority
            ));
        }
        if !(self.status.rate > 0.0 && self.status.rate <= 1000.0) {
            return Err(format!(
                "status.rate: must be in (0, 1000] Hz, got {}",
                self.status.rate
            ));
        }
        if self
            .guard
            .tau_max
            .iter()
            .chain(&self.guard.tau_rate_max)
            .any(|v| !(v.is_finite() && *v > 0.0))
        {
            return Err("guard: tau_max and tau_rate_max must be finite and > 0".into());
        }
        self.control.validate().map_err(|e| e.to_string())?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn embedded_defaults_parse_and_match_the_code() {
        let file = DaemonConfig::from_toml(DEFAULT_CONFIG_TOML).unwrap();
        let code = DaemonConfig::default();
        file.validate().unwrap();
        assert_eq!(file.robot, code.robot);
        assert_eq!(file.cycle.period, code.cycle.period);
        assert_eq!(file.cycle.plant_lost_after, code.cycle.plant_lost_after);
        assert_eq!(file.rt.priority, code.rt.priority);
        assert_eq!(file.controllers.joint.kp, code.controllers.joint.kp);
        assert_eq!(file.controllers.hold.kd, code.controllers.hold.kd);
        assert_eq!(file.controllers.tracking, code.controllers.tracking);
        assert_eq!(file.guard.tau_rate_max, code.guard.tau_rate_max);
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
    fn bad_values_are_named() {
        let c = DaemonConfig::from_toml("[loop]\nperiod = 2.0\n").unwrap();
        assert_eq!(
            c.validate().unwrap_err(),
            "loop.period: must be in [0.0001, 0.1] s, got 2"
        );
        let e = DaemonConfig::from_toml("[loop]\nperiodd = 1\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("periodd"), "{e}");
        assert_eq!(
            per_joint("guard.tau_max", &[1.0, 2.0], 6).unwrap_err(),
            "guard.tau_max: 2 values given, the robot has 6 joints (give 1 or 6)"
        );
    }
}
