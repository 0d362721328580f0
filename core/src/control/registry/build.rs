//! Building the controller table from `[controllers]`: `hold` and `joint` first (`hold` must
//! stay in the table: it is the fault hold), then the Tan, Xi & Wang (2004) controllers, then
//! the tracking controller is designated.

use super::{default_gains, ControllerTable, ControllersConfig, RegistryError, RobotGains};
use crate::control::{Hold, HoldGains, JointComputedTorque, JointGains, Tan2004Params};
use crate::model::JVec;
use crate::trajectory::Compact;

/// Expands a per-joint setting: one value applies to every joint; otherwise exactly `n`.
pub fn per_joint(key: &str, values: &[f64], n: usize) -> Result<Vec<f64>, RegistryError> {
    match values.len() {
        1 => Ok(vec![values[0]; n]),
        l if l == n => Ok(values.to_vec()),
        l => Err(RegistryError::JointCount {
            key: key.to_owned(),
            given: l,
            joints: n,
        }),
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
) -> Result<JVec<N>, RegistryError> {
    let values = if configured.is_empty() {
        default_gains(robot)
            .map(|g| default(&g))
            .ok_or_else(|| RegistryError::NoDefault {
                key: key.to_owned(),
                robot: robot.to_owned(),
            })?
    } else {
        configured
    };
    let v = per_joint(key, values, N)?;
    for (i, x) in v.iter().enumerate() {
        if !(x.is_finite() && *x >= 0.0) {
            return Err(RegistryError::OutOfRange {
                key: format!("{key}[{}]", i + 1),
                range: "finite values >= 0".into(),
                value: Compact(*x).to_string(),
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
) -> Result<ControllerTable<N>, RegistryError> {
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
            .map_err(|e: toml::de::Error| RegistryError::Hybrid {
                message: e.to_string().trim_end().to_owned(),
            })?,
        None => Tan2004Params::default(),
    };
    hybrid.validate().map_err(|e| RegistryError::Hybrid {
        message: e.to_string(),
    })?;
    // The replanning IK runs inside a control cycle: its iteration count bounds that cycle.
    if !(1..=HYBRID_IK_ITERATIONS_MAX).contains(&hybrid.ik_iterations) {
        return Err(RegistryError::OutOfRange {
            key: "controllers.hybrid.ik_iterations".into(),
            range: format!("1..={HYBRID_IK_ITERATIONS_MAX} (it runs inside a control cycle)"),
            value: hybrid.ik_iterations.to_string(),
        });
    }
    crate::control::tan2004::register(&mut table, &hybrid);
    // Sharifi, Talebi & Doustmohammadi (2015): `sharifi2015`, parameters from
    // [controllers.sharifi2015], its hybrid part from [controllers.hybrid].
    if let Some(controller) =
        super::sharifi2015::build::<N>(cfg.extra.get("sharifi2015"), robot, &hybrid)?
    {
        table.push(Box::new(controller));
    }
    // Soltanpour & Shafiei (2009): the four robust backstepping laws, parameters from
    // [controllers.backstepping].
    for controller in super::soltanpour2009::build::<N>(cfg.extra.get("backstepping"), robot)? {
        table.push(Box::new(controller));
    }
    // Kazerooni (1990): `compliance`, parameters from [controllers.compliance].
    if let Some(controller) = super::kazerooni1990::build::<N>(cfg.extra.get("compliance"), robot)?
    {
        table.push(Box::new(controller));
    }
    // The HyRiSo review: `hyriso-adaptive`, `hyriso-robust`, parameters from
    // [controllers.hyriso]; only on the hyriso robot.
    for controller in super::hyriso::build::<N>(cfg.extra.get("hyriso"), robot)? {
        table.push(controller);
    }
    select_tracking_controller(&mut table, &cfg.tracking)?;
    Ok(table)
}

/// Resolve `[controllers] tracking` (a controller name; empty: off) in `table` and designate
/// it. The controller must exist and track trajectories.
pub fn select_tracking_controller<const N: usize>(
    table: &mut ControllerTable<N>,
    name: &str,
) -> Result<(), RegistryError> {
    if name.is_empty() {
        table.set_tracking(None);
        return Ok(());
    }
    let trackers: Vec<&str> = (0..table.len())
        .filter_map(|i| table.get(i))
        .filter(|c| c.tracks_trajectories())
        .map(|c| c.name())
        .collect();
    let index = table
        .index_of(name)
        .ok_or_else(|| RegistryError::UnknownTracking {
            name: name.to_owned(),
            trackers: trackers.join(", "),
        })?;
    if !table.get(index).is_some_and(|c| c.tracks_trajectories()) {
        return Err(RegistryError::NotTracking {
            name: name.to_owned(),
            trackers: trackers.join(", "),
        });
    }
    table.set_tracking(Some(index));
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::{ControlInput, Controller, JointReference, Reference};
    use crate::model::{default_pose, robot_by_name, AnyRobot, RobotModel, ROBOT_NAMES};
    use crate::sim::{integrate_period, FreeSpace, PlantState};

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
            crate::with_robot!(&robot, m => check_robot(name, m, default_pose(m)));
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
