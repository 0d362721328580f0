//! The controller table, built once before the loop starts (switching selects an index and
//! never allocates). Controllers from other components are added here, after `hold` and
//! `joint`; `hold` must stay in the table (it is the fault hold).
//!
//! Gains left empty in the configuration are the robot's built-in defaults
//! ([`default_gains`]), so every built-in robot runs without a configuration file.

use armd_core::control::{
    ControllerTable, Hold, HoldGains, JointComputedTorque, JointGains, Tan2004Params,
};
use armd_core::model::JVec;

use crate::config::{per_joint, ConfigError, ControllersConfig};

/// Default gains of the built-in controllers for one robot, per joint.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RobotGains {
    /// `hold` position gain, N m/rad.
    pub hold_kp: &'static [f64],
    /// `hold` damping, N m s/rad.
    pub hold_kd: &'static [f64],
    /// `joint` (computed torque) gain on the position error, 1/s^2.
    pub joint_kp: &'static [f64],
    /// `joint` gain on the velocity error, 1/s.
    pub joint_kv: &'static [f64],
}

/// The built-in default gains of robot `robot` (a registry name), if it has any.
///
/// - `puma560`: `hold` as before (about 10-20 rad/s against the diagonal of M at Corke's
///   `qn`), `joint` the paper's KPq and KVq (Tan, Xi & Wang 2004, Section 5).
/// - `elbow2`, `ddarm`: `hold` from the diagonal of the mass matrix at the default pose,
///   `kp = M_ii w^2`, `kd = 2 zeta w M_ii` with w = 15 rad/s, zeta = 0.7, rounded to two
///   digits; `joint` kp = 400 1/s^2, kv = 40 1/s (w = 20 rad/s, critically damped).
/// - `hyriso`: its inertia is strongly coupled (M's smallest eigenvalue is 1.5e-5 kg m^2
///   at q = 0, the largest of M^-1 6.8e4), and a joint PD held over a 1 ms period is stable
///   only while `kd * T * lambda_max(M^-1) < 2`: the diagonal rule above diverges. `hold`
///   uses uniform kd = 0.014 N m s/rad (0.95 of that bound) and kp = 5 N m/rad; it holds the
///   pose but damps the light distal modes slowly (docs/runtime.md). `joint` (computed
///   torque, which multiplies by M) uses kp = 400, kv = 40 like the planar arms.
pub fn default_gains(robot: &str) -> Option<RobotGains> {
    match robot {
        "puma560" => Some(RobotGains {
            hold_kp: &[400.0, 600.0, 400.0, 40.0, 40.0, 40.0],
            hold_kd: &[40.0, 60.0, 40.0, 4.0, 4.0, 4.0],
            joint_kp: &[2400.0, 2400.0, 2400.0, 1100.0, 1100.0, 1100.0],
            joint_kv: &[50.2, 50.5, 50.1, 36.0, 36.0, 36.0],
        }),
        // M at q = 0: diag(24.25, 3.5) kg m^2.
        "elbow2" => Some(RobotGains {
            hold_kp: &[5500.0, 790.0],
            hold_kd: &[510.0, 74.0],
            joint_kp: &[400.0, 400.0],
            joint_kv: &[40.0, 40.0],
        }),
        // M at q = 0: diag(1.878, 0.1967) kg m^2.
        "ddarm" => Some(RobotGains {
            hold_kp: &[420.0, 44.0],
            hold_kd: &[39.0, 4.1],
            joint_kp: &[400.0, 400.0],
            joint_kv: &[40.0, 40.0],
        }),
        "hyriso" => Some(RobotGains {
            hold_kp: &[5.0; 6],
            hold_kd: &[0.014; 6],
            joint_kp: &[400.0; 6],
            joint_kv: &[40.0; 6],
        }),
        _ => None,
    }
}

/// Largest `[controllers.hybrid] ik_iterations` (the paper's setting uses 100).
pub const HYBRID_IK_ITERATIONS_MAX: u32 = 1000;

/// A gain vector: the configured values, or the robot's default when none are configured.
fn gains<const N: usize>(
    key: &str,
    configured: &[f64],
    robot: &str,
    default: impl Fn(&RobotGains) -> &'static [f64],
) -> Result<JVec<N>, ConfigError> {
    let values = if configured.is_empty() {
        default_gains(robot)
            .map(|g| default(&g))
            .ok_or_else(|| ConfigError::NoDefault {
                key: key.to_owned(),
                robot: robot.to_owned(),
            })?
    } else {
        configured
    };
    let v = per_joint(key, values, N)?;
    for (i, x) in v.iter().enumerate() {
        if !(x.is_finite() && *x >= 0.0) {
            return Err(ConfigError::OutOfRange {
                key: format!("{key}[{}]", i + 1),
                range: "finite values >= 0".into(),
                value: crate::config::fmt_value(*x),
            });
        }
    }
    Ok(JVec::<N>::from_column_slice(&v))
}

/// The controller table for an `N`-joint robot named `robot` (its default gains fill what
/// `cfg` leaves empty).
pub fn build_table<const N: usize>(
    cfg: &ControllersConfig,
    robot: &str,
) -> Result<ControllerTable<N>, ConfigError> {
    let mut table = ControllerTable::default();
    table.push(Box::new(Hold::new(HoldGains {
        kp: gains("controllers.hold.kp", &cfg.hold.kp, robot, |g| g.hold_kp)?,
        kd: gains("controllers.hold.kd", &cfg.hold.kd, robot, |g| g.hold_kd)?,
    })));
    table.push(Box::new(JointComputedTorque::new(JointGains {
        kp: gains("controllers.joint.kp", &cfg.joint.kp, robot, |g| g.joint_kp)?,
        kv: gains("controllers.joint.kv", &cfg.joint.kv, robot, |g| g.joint_kv)?,
    })));
    // Tan, Xi & Wang (2004): `hybrid`, `task` (u_t) and `dls` (u_d), parameters from
    // [controllers.hybrid] (the paper's values by default). Meant for the PUMA 560.
    let hybrid: Tan2004Params = match cfg.extra.get("hybrid") {
        Some(v) => v
            .clone()
            .try_into()
            .map_err(|e: toml::de::Error| ConfigError::Section {
                message: format!("[controllers.hybrid]: {}", e.to_string().trim_end()),
            })?,
        None => Tan2004Params::default(),
    };
    hybrid.validate().map_err(|e| ConfigError::Section {
        message: format!("[controllers.hybrid]: {e}"),
    })?;
    // The replanning IK runs inside a control cycle: its iteration count bounds that cycle.
    if !(1..=HYBRID_IK_ITERATIONS_MAX).contains(&hybrid.ik_iterations) {
        return Err(ConfigError::OutOfRange {
            key: "controllers.hybrid.ik_iterations".into(),
            range: format!("1..={HYBRID_IK_ITERATIONS_MAX} (it runs inside a control cycle)"),
            value: hybrid.ik_iterations.to_string(),
        });
    }
    armd_core::control::tan2004::register(&mut table, &hybrid);
    crate::tracking_switch::select_tracking_controller(&mut table, &cfg.tracking)?;
    Ok(table)
}

#[cfg(test)]
mod tests {
    use super::*;
    use armd_core::control::{ControlInput, Controller, JointReference, Reference};
    use armd_core::model::{default_pose, robot_by_name, AnyRobot, RobotModel, ROBOT_NAMES};
    use armd_core::sim::{integrate_period, FreeSpace, PlantState};

    #[test]
    fn every_built_in_robot_has_default_gains_of_its_joint_count() {
        for name in ROBOT_NAMES {
            let g = default_gains(name).unwrap_or_else(|| panic!("{name}: no default gains"));
            let n = robot_by_name(name).unwrap().dof();
            for v in [g.hold_kp, g.hold_kd, g.joint_kp, g.joint_kv] {
                assert_eq!(v.len(), n, "{name}");
            }
        }
    }

    #[test]
    fn planar_arm_hold_gains_follow_the_documented_inertia_rule() {
        // kp = M_ii w^2, kd = 2 zeta w M_ii, w = 15 rad/s, zeta = 0.7, two digits.
        for name in ["elbow2", "ddarm"] {
            let AnyRobot::Serial2(model) = robot_by_name(name).unwrap() else {
                panic!("{name} has two joints")
            };
            let q0 = default_pose(&model);
            let m = model.mass_matrix(&q0);
            let g = default_gains(name).unwrap();
            for i in 0..2 {
                let (kp, kd) = (m[(i, i)] * 225.0, m[(i, i)] * 21.0);
                assert!(
                    (g.hold_kp[i] / kp - 1.0).abs() < 0.02,
                    "{name} kp[{i}] {kp}"
                );
                assert!(
                    (g.hold_kd[i] / kd - 1.0).abs() < 0.02,
                    "{name} kd[{i}] {kd}"
                );
            }
        }
    }

    /// Closed loop at 1 kHz, torque held over the period and clamped to the robot's limits,
    /// from the default pose with 0.3 rad/s on every joint: (max |q - q0|, final max |qd|).
    fn perturbed_hold<const N: usize>(
        model: &dyn RobotModel<N>,
        q0: JVec<N>,
        controller: &mut dyn Controller<N>,
        seconds: f64,
    ) -> (f64, f64) {
        let dt = 1e-3;
        let mut s = PlantState::at_rest(q0);
        s.qd = JVec::repeat(0.3);
        controller.reset(model, &q0, &JVec::zeros());
        let lim = model.limits().tau_max;
        let r = Reference::Joint(JointReference {
            q: q0,
            qd: JVec::zeros(),
            qdd: JVec::zeros(),
        });
        let mut worst = 0.0f64;
        for k in 0..(seconds / dt) as usize {
            let input = ControlInput {
                t: k as f64 * dt,
                dt,
                q: s.q,
                qd: s.qd,
                tau_measured: JVec::zeros(),
                wrench: Default::default(),
                reference: r,
                goal: r,
            };
            let out = controller.step(model, &input);
            let tau = JVec::<N>::from_fn(|i, _| out.tau[i].clamp(-lim[i], lim[i]));
            integrate_period(model, &FreeSpace, &mut s, &tau, dt, 4);
            // `max` keeps NaN out; a diverged run shows as a non-finite state below.
            if !s.q.iter().all(|v| v.is_finite()) {
                return (f64::INFINITY, f64::INFINITY);
            }
            worst = worst.max((s.q - q0).amax());
        }
        (worst, s.qd.amax())
    }

    fn check_robot<const N: usize>(name: &str, model: &dyn RobotModel<N>, q0: JVec<N>) {
        let mut table = build_table::<N>(&ControllersConfig::default(), name).unwrap();
        for ctl in ["hold", "joint"] {
            let i = table.index_of(ctl).unwrap();
            let c = table.get_mut(i).unwrap();
            let (worst, qd) = perturbed_hold(model, q0, c, 10.0);
            println!("{name} {ctl}: max |q - q0| {worst:.2e} rad, |qd| after 10 s {qd:.2e} rad/s");
            assert!(
                worst < 0.3 && qd < 0.5,
                "{name} {ctl}: max |q - q0| {worst:.3e} rad, final |qd| {qd:.3e} rad/s"
            );
        }
    }

    #[test]
    fn regression_puma_gains_for_other_robots_default_gains_hold_every_built_in_robot() {
        for name in ROBOT_NAMES {
            let robot = robot_by_name(name).unwrap();
            armd_core::with_robot!(&robot, m => check_robot(name, m, default_pose(m)));
        }
    }

    #[test]
    fn the_puma_hold_gains_diverge_on_hyriso() {
        // Why hyriso has gains of its own (kd * T * lambda_max(M^-1) = 4e-3 * 6.8e4 > 2).
        let AnyRobot::Hyriso(model) = robot_by_name("hyriso").unwrap() else {
            panic!("hyriso has six variables")
        };
        let q0 = default_pose(model.as_ref());
        let p = default_gains("puma560").unwrap();
        let mut hold = Hold::new(HoldGains {
            kp: JVec::<6>::from_column_slice(p.hold_kp),
            kd: JVec::<6>::from_column_slice(p.hold_kd),
        });
        let (worst, _) = perturbed_hold(model.as_ref(), q0, &mut hold, 3.0);
        assert!(worst > 1.0, "{worst}");
    }

    #[test]
    fn configured_gains_override_the_defaults_and_are_checked() {
        let mut cfg = ControllersConfig::default();
        cfg.hold.kp = vec![1.0];
        assert!(build_table::<2>(&cfg, "elbow2").is_ok());
        cfg.hold.kp = vec![1.0, 2.0, 3.0];
        assert_eq!(
            build_table::<2>(&cfg, "elbow2").err().unwrap().to_string(),
            "controllers.hold.kp: 3 values given, the robot has 2 joints (give 1 or 2)"
        );
        assert_eq!(
            build_table::<2>(&ControllersConfig::default(), "robotfile")
                .err()
                .unwrap()
                .to_string(),
            "controllers.hold.kp: no built-in default for robot robotfile; set controllers.hold.kp"
        );
    }
}
