//! armd-plant configuration (TOML). Every field has a default, so no file is needed.
//!
//! Every numeric setting has a documented range (docs/runtime.md, "Configuration"), checked
//! by [`PlantConfig::validate`] before the plant starts; a value outside it is a
//! [`PlantConfigError`] naming the key, the range and the value (exit code 2).

use std::path::Path;

use armd_core::model::{
    default_pose, hyriso_from, robot_by_name, AnyRobot, HyrisoParams, HyrisoPerturbation, JVec,
    RobotModel, RobotVisitor, UnknownRobotError,
};
use armd_ipc::config_file::{self, check_f64, fmt_value, ConfigFileError, OutOfRange};
use armd_ipc::node::instance_problem;
use serde::Deserialize;
use thiserror::Error;

use crate::rt_config::PlantRtConfig;

/// The robot whose parameters `[uncertainty]` perturbs.
const HYRISO: &str = "hyriso";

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
    /// Brake after this long without a command while a fast-mode daemon drives the plant
    /// (its commands carry `TorqueCommand::FLAG_DAEMON_SPINNING`), s of wall time. The
    /// simulated time of a stepped plant does not pass while it waits, so only a daemon that
    /// is gone should brake it, not a stall of the machine (which would make two runs of the
    /// same commands differ).
    pub fast_brake_after: f64,
    /// Joint damping applied while braking, N m s/rad per joint (one value = all joints).
    pub brake_damping: Vec<f64>,
    /// `[uncertainty]`: the simulated robot's parameters relative to the robot's nominal ones
    /// (the daemon's model), one factor per group, for the built-in `hyriso` only: masses,
    /// inertias, K, D and the actuator gains (docs/hyriso.md, "Actuators"). Identity by default.
    pub uncertainty: HyrisoPerturbation,
    pub environment: EnvironmentConfig,
    pub faults: FaultConfig,
    /// Real-time set-up of the step thread (`[rt]`, `crate::rt_config`).
    pub rt: PlantRtConfig,
    /// `[ipc]`: the private iceoryx2 root directory, the daemon's (docs/runtime.md).
    pub ipc: armd_ipc::iceoryx::IpcConfig,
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
            fast_brake_after: 1.0,
            brake_damping: vec![200.0],
            uncertainty: HyrisoPerturbation::default(),
            environment: EnvironmentConfig::default(),
            faults: FaultConfig::default(),
            rt: PlantRtConfig::default(),
            ipc: armd_ipc::iceoryx::IpcConfig::default(),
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
    /// A sinusoidal torque acting on the joints themselves (the disturbance and unmodelled
    /// dynamics `T_d` of Soltanpour & Shafiei 2009 on elbow2).
    pub joint_disturbance: Option<JointDisturbanceConfig>,
}

/// `T_d,i(t) = amplitude_i sin(omega t)`, t the plant time (s): the time course
/// `armd_core::model::Elbow2Disturbance` gives the paper's Table-1 amplitudes offline.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JointDisturbanceConfig {
    /// Amplitude per joint, N m (one value per joint).
    pub amplitude: Vec<f64>,
    /// Angular frequency, rad/s.
    #[serde(default = "default_disturbance_omega")]
    pub omega: f64,
}

fn default_disturbance_omega() -> f64 {
    1.0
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
    /// Bound of the force sensor's noise: each force component of the published wrench gets
    /// an independent value uniform in `[-noise_force, noise_force]`, N (0 = none).
    pub noise_force: f64,
    /// The same for each moment component, N m (0 = none).
    pub noise_moment: f64,
    /// Seed of the noise generators (runs are reproducible).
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

/// A plant configuration that cannot be used (exit code 2 in `armd-plant`).
#[derive(Debug, Error)]
pub enum PlantConfigError {
    /// The file was refused before parsing (not a regular file, too large, unreadable) or is
    /// not the expected TOML.
    #[error(transparent)]
    File(#[from] ConfigFileError),
    #[error(transparent)]
    OutOfRange(#[from] OutOfRange),
    #[error("{key}: {given} values given, robot {robot} has {joints} joints (give {expected})")]
    JointCount {
        key: &'static str,
        given: usize,
        robot: String,
        joints: usize,
        expected: String,
    },
    #[error("{key}: {message}")]
    Invalid { key: String, message: String },
    #[error("robot: {message}")]
    UnknownRobot { message: String },
}

/// The documented ranges (docs/runtime.md, "Configuration").
pub mod range {
    /// `period`, s.
    pub const PERIOD: (f64, f64) = (1e-4, 0.1);
    /// Largest number of RK4 substeps per period (`substep >= period / 100`).
    pub const SUBSTEPS_MAX: f64 = 100.0;
    /// `brake_after`, s: at least one period; longer than 10 s is no brake.
    pub const BRAKE_AFTER_MAX_S: f64 = 10.0;
    /// `brake_damping`, N m s/rad: 0 would be no brake.
    pub const BRAKE_DAMPING: (f64, f64) = (1e-6, 1e4);
    /// Wrench components (`environment.wrench`, `wrench_profile`), N and N m.
    pub const WRENCH: f64 = 1e4;
    /// Times of `wrench_profile`, `stop_publishing_after`, `exit_after`, s.
    pub const TIME_MAX_S: f64 = 1e9;
    /// `environment.wall.point` coordinates, m.
    pub const WALL_POINT: f64 = 100.0;
    /// `environment.wall.stiffness`, N/m.
    pub const WALL_STIFFNESS: (f64, f64) = (0.0, 1e7);
    /// `environment.wall.damping`, N s/m.
    pub const WALL_DAMPING: (f64, f64) = (0.0, 1e5);
    /// `faults.noise_q` (rad) and `faults.noise_qd` (rad/s).
    pub const NOISE: (f64, f64) = (0.0, 1.0);
    /// `faults.delay`, s.
    pub const DELAY: (f64, f64) = (0.0, 1.0);
    /// `faults.noise_force`, N per force component.
    pub const NOISE_FORCE: (f64, f64) = (0.0, 1e3);
    /// `faults.noise_moment`, N m per moment component.
    pub const NOISE_MOMENT: (f64, f64) = (0.0, 1e2);
    /// `environment.joint_disturbance.amplitude`, N m per joint.
    pub const JOINT_DISTURBANCE: f64 = 1e4;
    /// `environment.joint_disturbance.omega`, rad/s.
    pub const JOINT_DISTURBANCE_OMEGA: (f64, f64) = (0.0, 1e4);
}

/// `v` in `[min, max]` (NaN is outside every range).
fn check(key: &str, v: f64, min: f64, max: f64, unit: &str) -> Result<(), PlantConfigError> {
    Ok(check_f64(key, v, min, max, unit)?)
}

fn check_all(
    key: &str,
    values: &[f64],
    min: f64,
    max: f64,
    unit: &str,
) -> Result<(), PlantConfigError> {
    for (i, &v) in values.iter().enumerate() {
        check(&format!("{key}[{}]", i + 1), v, min, max, unit)?;
    }
    Ok(())
}

impl PlantConfig {
    /// Parse a TOML document on top of the defaults.
    pub fn from_toml(text: &str) -> Result<Self, toml::de::Error> {
        toml::from_str(text)
    }

    /// Reads (bounded: see `armd_ipc::bounded_read`) and parses a configuration file.
    pub fn from_file(path: &Path) -> Result<Self, PlantConfigError> {
        Ok(config_file::load(path)?)
    }

    /// Reject values that make no sense or disable the brake, naming the key and its range;
    /// checks the robot and the per-joint settings against it.
    pub fn validate(&self) -> Result<(), PlantConfigError> {
        check(
            "period",
            self.period,
            range::PERIOD.0,
            range::PERIOD.1,
            " s",
        )?;
        check(
            "substep",
            self.substep,
            self.period / range::SUBSTEPS_MAX,
            self.period,
            " s (period / 100 to period)",
        )?;
        check(
            "brake_after",
            self.brake_after,
            self.period,
            range::BRAKE_AFTER_MAX_S,
            " s (one period to 10 s)",
        )?;
        check(
            "fast_brake_after",
            self.fast_brake_after,
            self.period,
            range::BRAKE_AFTER_MAX_S,
            " s (one period to 10 s)",
        )?;
        check_all(
            "brake_damping",
            &self.brake_damping,
            range::BRAKE_DAMPING.0,
            range::BRAKE_DAMPING.1,
            " N m s/rad",
        )?;
        check_all("q0", &self.q0, -1e3, 1e3, " rad")?;
        let env = &self.environment;
        if let Some(w) = &env.wrench {
            check_all(
                "environment.wrench",
                w,
                -range::WRENCH,
                range::WRENCH,
                " N, N m",
            )?;
        }
        let p = &env.wrench_profile;
        for (i, row) in p.iter().enumerate() {
            let key = format!("environment.wrench_profile[{}]", i + 1);
            check(&format!("{key}: t"), row[0], 0.0, range::TIME_MAX_S, " s")?;
            check_all(&key, &row[1..], -range::WRENCH, range::WRENCH, " N, N m")?;
            // Both times are finite here (range-checked above), so `<=` cannot miss a NaN.
            if i > 0 && row[0] <= p[i - 1][0] {
                return Err(PlantConfigError::Invalid {
                    key,
                    message: format!(
                        "times must increase ({} after {})",
                        fmt_value(row[0]),
                        fmt_value(p[i - 1][0])
                    ),
                });
            }
        }
        if let Some(w) = &env.wall {
            check_all(
                "environment.wall.point",
                &w.point,
                -range::WALL_POINT,
                range::WALL_POINT,
                " m",
            )?;
            check_all("environment.wall.normal", &w.normal, -1e3, 1e3, "")?;
            let n = (w.normal[0].powi(2) + w.normal[1].powi(2) + w.normal[2].powi(2)).sqrt();
            // Finite: every component was range-checked above.
            if n <= 1e-9 {
                return Err(PlantConfigError::Invalid {
                    key: "environment.wall.normal".into(),
                    message: "must be a non-zero vector".into(),
                });
            }
            check(
                "environment.wall.stiffness",
                w.stiffness,
                range::WALL_STIFFNESS.0,
                range::WALL_STIFFNESS.1,
                " N/m",
            )?;
            check(
                "environment.wall.damping",
                w.damping,
                range::WALL_DAMPING.0,
                range::WALL_DAMPING.1,
                " N s/m",
            )?;
        }
        if let Some(d) = &env.joint_disturbance {
            check_all(
                "environment.joint_disturbance.amplitude",
                &d.amplitude,
                -range::JOINT_DISTURBANCE,
                range::JOINT_DISTURBANCE,
                " N m",
            )?;
            check(
                "environment.joint_disturbance.omega",
                d.omega,
                range::JOINT_DISTURBANCE_OMEGA.0,
                range::JOINT_DISTURBANCE_OMEGA.1,
                " rad/s",
            )?;
        }
        let f = &self.faults;
        check(
            "faults.noise_q",
            f.noise_q,
            range::NOISE.0,
            range::NOISE.1,
            " rad",
        )?;
        check(
            "faults.noise_qd",
            f.noise_qd,
            range::NOISE.0,
            range::NOISE.1,
            " rad/s",
        )?;
        check(
            "faults.noise_force",
            f.noise_force,
            range::NOISE_FORCE.0,
            range::NOISE_FORCE.1,
            " N",
        )?;
        check(
            "faults.noise_moment",
            f.noise_moment,
            range::NOISE_MOMENT.0,
            range::NOISE_MOMENT.1,
            " N m",
        )?;
        check(
            "faults.delay",
            f.delay,
            range::DELAY.0,
            range::DELAY.1,
            " s",
        )?;
        for (key, t) in [
            ("faults.stop_publishing_after", f.stop_publishing_after),
            ("faults.exit_after", f.exit_after),
        ] {
            if let Some(t) = t {
                check(key, t, 0.0, range::TIME_MAX_S, " s")?;
            }
        }
        if let Some(message) = instance_problem(&self.instance) {
            return Err(PlantConfigError::Invalid {
                key: "instance".into(),
                message,
            });
        }
        self.rt.validate()?;
        if let Err(e) = self.uncertainty.validate() {
            return Err(PlantConfigError::Invalid {
                key: format!("uncertainty.{}", e.group),
                message: format!("the factor must be finite and > 0, got {}", e.value),
            });
        }
        if !self.uncertainty.is_identity() && self.robot != HYRISO {
            return Err(PlantConfigError::Invalid {
                key: "uncertainty".into(),
                message: format!(
                    "the parameter factors apply to the robot {HYRISO} only, not {}",
                    self.robot
                ),
            });
        }
        let robot = self
            .plant_robot()
            .map_err(|e| PlantConfigError::UnknownRobot {
                message: e.to_string(),
            })?;
        robot.visit(RobotChecks { cfg: self })
    }

    /// The simulated robot: the registry's (or the robot file's), with `uncertainty`
    /// applied for hyriso.
    pub fn plant_robot(&self) -> Result<AnyRobot, UnknownRobotError> {
        if self.robot == HYRISO && !self.uncertainty.is_identity() {
            let truth = self.uncertainty.apply(&HyrisoParams::nominal());
            return Ok(AnyRobot::Hyriso(Box::new(hyriso_from(&truth))));
        }
        robot_by_name(&self.robot)
    }

    /// The plant's actuators relative to the nominal ones, per row (A_true A_nom⁻¹, diagonal):
    /// a command is the nominal generalised force τ_cmd = A_nom p, the plant applies
    /// A_true p = (A_true A_nom⁻¹) τ_cmd. Empty: 1 on every row (rigid robots, exact
    /// actuators).
    pub fn actuation_ratio(&self) -> Vec<f64> {
        if self.robot != HYRISO || self.uncertainty.is_identity() {
            return Vec::new();
        }
        let (j, s) = (
            self.uncertainty.joint_actuation,
            self.uncertainty.soft_actuation,
        );
        // q = [θ1, θ2, θ3, κ3, θ4, κ4] (model::HYRISO_COORDINATES).
        vec![j, j, j, s, j, s]
    }

    /// Integration substeps per period.
    pub fn substeps(&self) -> usize {
        ((self.period / self.substep).round() as usize).max(1)
    }

    /// Periods without a command after which the plant brakes.
    pub fn brake_after_periods(&self) -> u32 {
        ((self.brake_after / self.period).round() as u32).max(1)
    }

    /// Periods without a command after which the plant brakes while a fast-mode daemon
    /// drives it.
    pub fn fast_brake_after_periods(&self) -> u32 {
        ((self.fast_brake_after / self.period).round() as u32).max(1)
    }
}

/// The start pose (`q0`, or the robot's default pose) must not put the end effector inside
/// the configured wall: the plant would start with a penalty force of `stiffness × depth`
/// (1e6 N/m × 1 cm = 10 kN) and throw the arm out of it.
fn start_outside_wall<const N: usize>(
    model: &dyn RobotModel<N>,
    cfg: &PlantConfig,
) -> Result<(), PlantConfigError> {
    let Some(wall) = crate::environment::PlantEnvironment::from_config(&cfg.environment).wall
    else {
        return Ok(());
    };
    let q = if cfg.q0.is_empty() {
        default_pose(model)
    } else {
        JVec::<N>::from_column_slice(&cfg.q0)
    };
    let p = model.fk(&q).translation.vector;
    let depth = wall.depth(&p);
    if depth <= 0.0 {
        return Ok(());
    }
    let v3 = |v: &nalgebra::Vector3<f64>| format!("[{:.4}, {:.4}, {:.4}]", v[0], v[1], v[2]);
    Err(PlantConfigError::Invalid {
        key: if cfg.q0.is_empty() {
            "q0 (the robot's default pose)".into()
        } else {
            "q0".into()
        },
        message: format!(
            "the start pose puts the end effector {:.3} mm inside [environment.wall] (end \
             effector at {} m; wall point {} m, normal {}): start outside the wall",
            depth * 1e3,
            v3(&p),
            v3(&wall.point),
            v3(&wall.normal)
        ),
    })
}

/// The per-joint settings against the configured robot.
struct RobotChecks<'a> {
    cfg: &'a PlantConfig,
}

impl RobotVisitor for RobotChecks<'_> {
    type Output = Result<(), PlantConfigError>;

    fn visit<const N: usize>(self, model: &dyn RobotModel<N>) -> Self::Output {
        let cfg = self.cfg;
        let d = cfg.brake_damping.len();
        if d != 1 && d != N {
            return Err(PlantConfigError::JointCount {
                key: "brake_damping",
                given: d,
                robot: model.name().to_owned(),
                joints: N,
                expected: format!("1 or {N}"),
            });
        }
        if let Some(td) = &cfg.environment.joint_disturbance {
            if td.amplitude.len() != N {
                return Err(PlantConfigError::JointCount {
                    key: "environment.joint_disturbance.amplitude",
                    given: td.amplitude.len(),
                    robot: model.name().to_owned(),
                    joints: N,
                    expected: format!("{N}"),
                });
            }
        }
        if !cfg.q0.is_empty() {
            if cfg.q0.len() != N {
                return Err(PlantConfigError::JointCount {
                    key: "q0",
                    given: cfg.q0.len(),
                    robot: model.name().to_owned(),
                    joints: N,
                    expected: format!("{N}, or none for the default pose"),
                });
            }
            let l = model.limits();
            for (i, &q) in cfg.q0.iter().enumerate() {
                check(&format!("q0[{}]", i + 1), q, l.q_min[i], l.q_max[i], " rad")?;
            }
        }
        start_outside_wall(model, cfg)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn err(toml: &str) -> String {
        PlantConfig::from_toml(toml)
            .unwrap()
            .validate()
            .expect_err("refused")
            .to_string()
    }

    #[test]
    fn the_uncertainty_applies_to_hyriso_only_and_is_checked() {
        assert_eq!(
            err("[uncertainty]\nmass = 0.8\n"),
            "uncertainty: the parameter factors apply to the robot hyriso only, not puma560"
        );
        assert_eq!(
            err("robot = \"hyriso\"\n[uncertainty]\nsoft_actuation = -0.7\n"),
            "uncertainty.soft_actuation: the factor must be finite and > 0, got -0.7"
        );
        let c = PlantConfig::from_toml(
            "robot = \"hyriso\"\n[uncertainty]\nmass = 0.8\ninertia = 0.8\njoint_actuation = 1.1\nsoft_actuation = 0.7\n",
        )
        .unwrap();
        c.validate().unwrap();
        assert_eq!(c.actuation_ratio(), vec![1.1, 1.1, 1.1, 0.7, 1.1, 0.7]);
        let armd_core::model::AnyRobot::Hyriso(truth) = c.plant_robot().unwrap() else {
            panic!("hyriso has six variables")
        };
        let nominal = armd_core::model::hyriso();
        let q = JVec::<6>::from([-0.3, 0.5, 0.5, 0.6, 0.5, 0.5]);
        let (mt, mn) = (truth.mass_matrix(&q), nominal.mass_matrix(&q));
        assert!(
            (mt - mn * 0.8).norm() < 1e-12 * mn.norm(),
            "masses and inertias × 0.8"
        );
        assert!(PlantConfig::from_toml("robot = \"hyriso\"\n")
            .unwrap()
            .actuation_ratio()
            .is_empty());
    }

    #[test]
    fn the_wall_paths_start_is_outside_the_wall() {
        // kin⁻¹(0.62, −0.15) on the elbow branch (the kazerooni1990-wall start, 3 cm before the
        // wall at x = 0.65 m): accepted; the default pose of ddarm with the wall at 0.3 m: not.
        let wall =
            "[environment.wall]\npoint = [0.65, 0, 0]\nnormal = [-1, 0, 0]\nstiffness = 1e6\n";
        let q0 = armd_core::scenario::kazerooni1990_run::WallSetup::spec(0.0003)
            .q0(&armd_core::model::ddarm());
        let ok = format!("robot = \"ddarm\"\nq0 = [{}, {}]\n{wall}", q0[0], q0[1]);
        PlantConfig::from_toml(&ok).unwrap().validate().unwrap();
        let e = err(
            "robot = \"ddarm\"\n[environment.wall]\npoint = [0.3, 0, 0]\nnormal = [-1, 0, 0]\n",
        );
        assert!(
            e.starts_with("q0 (the robot's default pose): the start pose puts the end effector "),
            "{e}"
        );
    }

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
        assert_eq!(c.rt, d.rt);
    }

    #[test]
    fn environment_parses() {
        let c = PlantConfig::from_toml(
            "[environment]\nwrench = [0, 0, -10, 0, 0, 0]\nwrench_profile = [[0, 0,0,0,0,0,0], [1, 5,0,0,0,0,0]]\n\
             [environment.wall]\npoint = [0.7, 0, 0]\nnormal = [-1, 0, 0]\n",
        )
        .unwrap();
        // (0.7 m: the puma560's default pose has its end effector at x = 0.596 m, outside.)
        c.validate().unwrap();
        assert_eq!(c.environment.wall.unwrap().stiffness, 1e5);
    }

    #[test]
    fn bad_values_are_named_with_their_range() {
        assert_eq!(
            err("substep = 0.002"),
            "substep: must be in [1e-5, 0.001] s (period / 100 to period), got 0.002"
        );
        assert!(PlantConfig::from_toml("bogus = 1")
            .unwrap_err()
            .to_string()
            .contains("bogus"));
        assert_eq!(
            err("robot = \"elbow3\""),
            "robot: unknown robot 'elbow3' (known robots: puma560, elbow2, ddarm, hyriso)"
        );
        assert_eq!(
            err("robot = \"elbow2\"\n[environment.joint_disturbance]\namplitude = [50, 10, 1]"),
            "environment.joint_disturbance.amplitude: 3 values given, robot elbow2 has 2 joints (give 2)"
        );
        assert_eq!(
            err("robot = \"elbow2\"\n[environment.joint_disturbance]\namplitude = [50, 1e5]"),
            "environment.joint_disturbance.amplitude[2]: must be in [-10000, 10000] N m, got 100000"
        );
        assert_eq!(
            err("robot = \"elbow2\"\nq0 = [0, 0, 0]"),
            "q0: 3 values given, robot elbow2 has 2 joints (give 2, or none for the default pose)"
        );
        assert_eq!(
            err("brake_damping = [1, 2, 3]"),
            "brake_damping: 3 values given, robot puma560 has 6 joints (give 1 or 6)"
        );
    }

    #[test]
    fn regression_nan_settings_passed_the_plant_checks() {
        assert_eq!(
            err("[faults]\nnoise_q = nan"),
            "faults.noise_q: must be in [0, 1] rad, got NaN"
        );
        assert_eq!(
            err("[faults]\nnoise_force = nan"),
            "faults.noise_force: must be in [0, 1000] N, got NaN"
        );
        assert_eq!(
            err("[faults]\nnoise_force = -0.5"),
            "faults.noise_force: must be in [0, 1000] N, got -0.5"
        );
        assert_eq!(
            err("[faults]\nnoise_moment = 1e9"),
            "faults.noise_moment: must be in [0, 100] N m, got 1e9"
        );
        assert_eq!(
            err("[environment.wall]\npoint = [0.5, 0, 0]\nnormal = [-1, 0, 0]\nstiffness = nan"),
            "environment.wall.stiffness: must be in [0, 1e7] N/m, got NaN"
        );
        assert_eq!(
            err("[environment]\nwrench_profile = [[0, 0,0,0,0,0,0], [nan, 5,0,0,0,0,0]]"),
            "environment.wrench_profile[2]: t: must be in [0, 1e9] s, got NaN"
        );
        assert_eq!(
            err("[environment]\nwrench = [0, 0, inf, 0, 0, 0]"),
            "environment.wrench[3]: must be in [-10000, 10000] N, N m, got inf"
        );
    }

    #[test]
    fn regression_file_exists_printed_twice_plant_config_errors() {
        // The cause is part of the message and not also a `source()`: anyhow's `{:#}` would
        // print it twice (docs/architecture.md, Conventions).
        let e = PlantConfig::from_file(Path::new("/dev/zero")).unwrap_err();
        assert!(std::error::Error::source(&e).is_none(), "{e}");
        assert_eq!(
            format!("{:#}", anyhow::Error::new(e)),
            "/dev/zero: is a character device, not a regular file; a configuration file must be a regular file"
        );
    }

    #[test]
    fn regression_settings_that_disable_the_brake_are_refused() {
        assert_eq!(
            err("brake_damping = [0]"),
            "brake_damping[1]: must be in [1e-6, 10000] N m s/rad, got 0"
        );
        assert_eq!(
            err("brake_after = 1e308"),
            "brake_after: must be in [0.001, 10] s (one period to 10 s), got 1e308"
        );
        assert_eq!(
            err("[faults]\ndelay = 1e308"),
            "faults.delay: must be in [0, 1] s, got 1e308"
        );
        // 1e-300 s substeps would integrate forever.
        assert_eq!(
            err("substep = 1e-300"),
            "substep: must be in [1e-5, 0.001] s (period / 100 to period), got 1e-300"
        );
    }
}
