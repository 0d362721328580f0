//! `[controllers]` of the daemon's configuration: the gains of the controllers built at start
//! and the tracking controller. Recorded with every file (the effective configuration), so
//! that a recording's controllers can be rebuilt exactly.

use serde::{Deserialize, Serialize};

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

/// `hold`: `tau = Kp (q_hold - q) - Kd qd + g(q)`. Empty gains = the robot's defaults
/// ([`super::default_gains`]).
#[derive(Clone, Debug, Default, Deserialize, Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct HoldConfig {
    /// N m/rad per joint (one value = all joints).
    pub kp: Vec<f64>,
    /// N m s/rad per joint (one value = all joints).
    pub kd: Vec<f64>,
}

/// `joint`: computed torque, gains on the error acceleration. Empty gains = the robot's
/// defaults.
#[derive(Clone, Debug, Default, Deserialize, Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct JointConfig {
    /// 1/s^2 per joint (one value = all joints).
    pub kp: Vec<f64>,
    /// 1/s per joint (one value = all joints).
    pub kv: Vec<f64>,
}

impl ControllersConfig {
    /// Fills empty gains with robot `robot`'s built-in defaults (if it has any), so that the
    /// effective configuration names the gains actually used.
    pub fn resolve_robot_defaults(&mut self, robot: &str) {
        if let Some(d) = super::default_gains(robot) {
            let fill = |v: &mut Vec<f64>, d: &[f64]| {
                if v.is_empty() {
                    *v = d.to_vec();
                }
            };
            fill(&mut self.hold.kp, d.hold_kp);
            fill(&mut self.hold.kd, d.hold_kd);
            fill(&mut self.joint.kp, d.joint_kp);
            fill(&mut self.joint.kv, d.joint_kv);
        }
    }
}
