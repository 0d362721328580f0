//! armd-plant configuration (TOML). Every field has a default, so no file is needed.

use serde::Deserialize;

/// How the plant advances time.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum PlantMode {
    /// Advance one period each time a command arrives (the daemon owns the clock).
    Stepped,
    /// Own absolute 1 kHz clock with the latest command held, like a real robot.
    Freerun,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PlantConfig {
    /// Robot registry name.
    pub robot: String,
    /// iceoryx2 instance name (services `armd/<instance>/...`).
    pub instance: String,
    pub mode: PlantMode,
    /// Initial joint positions, rad. Empty = the robot's documented default pose.
    pub q0: Vec<f64>,
    /// Control period, s.
    pub period: f64,
    /// Integration substep, s (RK4). The period is split into `round(period / substep)` steps.
    pub substep: f64,
    /// Brake after this long without a command, s.
    pub brake_after: f64,
    /// Joint damping applied while braking, N m s/rad per joint (one value = all joints).
    pub brake_damping: Vec<f64>,
    pub environment: EnvironmentConfig,
    pub faults: FaultConfig,
}

impl Default for PlantConfig {
    fn default() -> Self {
        Self {
            robot: "puma560".into(),
            instance: "arm0".into(),
            mode: PlantMode::Stepped,
            q0: Vec::new(),
            period: 1e-3,
            substep: 0.25e-3,
            brake_after: 20e-3,
            brake_damping: vec![200.0],
            environment: EnvironmentConfig::default(),
            faults: FaultConfig::default(),
        }
    }
}

/// What the environment does to the end effector.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EnvironmentConfig {
    /// Constant wrench `[fx, fy, fz, nx, ny, nz]` on the end effector, base frame, N and N m.
    pub wrench: Option<[f64; 6]>,
    /// Time-profiled wrench: rows `[t, fx, fy, fz, nx, ny, nz]` with increasing `t` (s, plant
    /// time), linearly interpolated, held before the first and after the last row. Added to
    /// `wrench`.
    pub wrench_profile: Vec<[f64; 7]>,
    /// A stiff wall.
    pub wall: Option<WallConfig>,
}

/// A plane the end effector cannot pass without a penalty force: spring-damper along the
/// normal, pushing only (never pulling).
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WallConfig {
    /// A point on the wall surface, base frame, m.
    pub point: [f64; 3],
    /// Normal pointing out of the wall into free space (normalised on load).
    pub normal: [f64; 3],
    /// Contact stiffness, N/m.
    #[serde(default = "default_wall_stiffness")]
    pub stiffness: f64,
    /// Contact damping, N s/m.
    #[serde(default = "default_wall_damping")]
    pub damping: f64,
}

fn default_wall_stiffness() -> f64 {
    1e5
}
fn default_wall_damping() -> f64 {
    500.0
}

/// Fault injection, for tests.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FaultConfig {
    /// Standard deviation of Gaussian noise added to the published q (rad) and qd (rad/s).
    pub noise_q: f64,
    pub noise_qd: f64,
    /// Seed of the noise generator (runs are reproducible).
    pub noise_seed: u64,
    /// Delay every publication by this long, s.
    pub delay: f64,
    /// Drop every Nth sample (0 = never).
    pub drop_every: u64,
    /// Stop publishing after this much plant time, s (the process keeps running).
    pub stop_publishing_after: Option<f64>,
    /// Exit (code 0) after this much plant time, s.
    pub exit_after: Option<f64>,
}

impl PlantConfig {
    /// Parse a TOML document on top of the defaults.
    pub fn from_toml(text: &str) -> Result<Self, toml::de::Error> {
        toml::from_str(text)
    }

    /// Reject values that make no sense, naming the field.
    pub fn validate(&self) -> Result<(), String> {
        if !(self.period.is_finite() && self.period > 0.0) {
            return Err(format!("period: must be > 0 s, got {}", self.period));
        }
        if !(self.substep.is_finite() && self.substep > 0.0 && self.substep <= self.period) {
            return Err(format!(
                "substep: must be in (0, period], got {}",
                self.substep
            ));
        }
        if !(self.brake_after.is_finite() && self.brake_after > 0.0) {
            return Err(format!(
                "brake_after: must be > 0 s, got {}",
                self.brake_after
            ));
        }
        if self.brake_damping.is_empty()
            || self
                .brake_damping
                .iter()
                .any(|d| !d.is_finite() || *d < 0.0)
        {
            return Err("brake_damping: needs one or more finite values >= 0".into());
        }
        if let Some(w) = &self.environment.wall {
            let n = (w.normal[0].powi(2) + w.normal[1].powi(2) + w.normal[2].powi(2)).sqrt();
            if !(n.is_finite() && n > 1e-9) {
                return Err("environment.wall.normal: must be a non-zero vector".into());
            }
            if w.stiffness < 0.0 || w.damping < 0.0 {
                return Err("environment.wall: stiffness and damping must be >= 0".into());
            }
        }
        let p = &self.environment.wrench_profile;
        for i in 1..p.len() {
            if p[i][0] <= p[i - 1][0] {
                return Err(format!(
                    "environment.wrench_profile: row {i}: times must increase"
                ));
            }
        }
        if self.faults.noise_q < 0.0 || self.faults.noise_qd < 0.0 || self.faults.delay < 0.0 {
            return Err("faults: noise and delay must be >= 0".into());
        }
        Ok(())
    }

    /// Integration substeps per period.
    pub fn substeps(&self) -> usize {
        ((self.period / self.substep).round() as usize).max(1)
    }

    /// Periods without a command after which the plant brakes.
    pub fn brake_after_periods(&self) -> u32 {
        ((self.brake_after / self.period).round() as u32).max(1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_need_no_file() {
        let c = PlantConfig::from_toml("").unwrap();
        assert_eq!(c.robot, "puma560");
        assert_eq!(c.substeps(), 4);
        assert_eq!(c.brake_after_periods(), 20);
        c.validate().unwrap();
    }

    #[test]
    fn shipped_example_config_matches_the_defaults() {
        let c = PlantConfig::from_toml(include_str!("../../systemd/plant.toml")).unwrap();
        c.validate().unwrap();
        let d = PlantConfig::default();
        assert_eq!(
            (c.period, c.substep, c.brake_after),
            (d.period, d.substep, d.brake_after)
        );
        assert_eq!(c.brake_damping, d.brake_damping);
        assert_eq!(c.mode, d.mode);
    }

    #[test]
    fn environment_parses() {
        let c = PlantConfig::from_toml(
            "[environment]\nwrench = [0, 0, -10, 0, 0, 0]\nwrench_profile = [[0, 0,0,0,0,0,0], [1, 5,0,0,0,0,0]]\n\
             [environment.wall]\npoint = [0.5, 0, 0]\nnormal = [-1, 0, 0]\n",
        )
        .unwrap();
        c.validate().unwrap();
        assert_eq!(c.environment.wall.unwrap().stiffness, 1e5);
    }

    #[test]
    fn bad_values_are_named() {
        let c = PlantConfig::from_toml("substep = 0.002").unwrap();
        assert_eq!(
            c.validate().unwrap_err(),
            "substep: must be in (0, period], got 0.002"
        );
        assert!(PlantConfig::from_toml("bogus = 1")
            .unwrap_err()
            .to_string()
            .contains("bogus"));
    }
}
