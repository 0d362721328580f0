//! Registering the HyRiSo passivity-based laws (`hyriso-adaptive`, `hyriso-robust`) from
//! `[controllers.hyriso]` (docs/hyriso.md).
//!
//! Registered for the built-in `hyriso` robot, by default and with the section; on any other
//! robot the section is refused (the laws need hyriso's regressor), and without it they are
//! simply absent. The controller's nominal model is the robot's parameters scaled by
//! `uncertainty` (identity by default: the daemon's controller knows the robot).

use super::{per_joint, RegistryError};
use crate::control::hyriso::{
    HyrisoPassivity, JointLimitBarrier, JointLimitForm, PassivityLaw, PassivityParams,
    PointObstacle, SubtaskSet,
};
use crate::control::Controller;
use crate::model::{HyrisoParams, HyrisoPerturbation, JVec};
use crate::trajectory::Compact;
use nalgebra::Vector2;
use serde::{Deserialize, Serialize};
use std::any::Any;

/// The robot the laws are built for.
pub const HYRISO_ROBOT: &str = "hyriso";

/// `[controllers.hyriso]`.
#[derive(Clone, Debug, PartialEq, Deserialize, Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct HyrisoConfig {
    /// Λ = λ I, 1/s.
    pub lambda: f64,
    /// K_s per row (one value = every row), actuator units per rad/s.
    pub ks: Vec<f64>,
    /// γ of Γ = γ I (adaptive), normalised parameter ratios per second per unit of Y_2ᵀ s.
    pub gamma: f64,
    /// ρ (robust), normalised units.
    pub rho: f64,
    /// ε (robust), actuator units × rad/s.
    pub epsilon: f64,
    /// The controller's nominal model relative to the robot, one factor per group.
    pub uncertainty: HyrisoPerturbation,
    pub subtasks: HyrisoSubtasksConfig,
}

impl Default for HyrisoConfig {
    fn default() -> Self {
        let p = PassivityParams::default();
        Self {
            lambda: p.lambda,
            ks: p.ks.to_vec(),
            gamma: p.gamma,
            rho: p.rho,
            epsilon: p.epsilon,
            uncertainty: HyrisoPerturbation::default(),
            subtasks: HyrisoSubtasksConfig::default(),
        }
    }
}

/// `[controllers.hyriso.subtasks]`.
#[derive(Clone, Debug, PartialEq, Deserialize, Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct HyrisoSubtasksConfig {
    /// Point obstacles `[x, y, R, r]`, m (R: avoidance distance, r: minimum safe distance).
    pub obstacles: Vec<[f64; 4]>,
    /// k_ψ of the obstacle subtask, rad²/s (the spec's HY2 middle value 0.01).
    pub k_psi_obstacles: f64,
    /// The joint-limit subtask on.
    pub joint_limits: bool,
    /// k_ψ of the joint-limit subtask (the spec's HY3 value 10 with the product).
    pub k_psi_joint_limits: f64,
    /// `product` (as printed) or `sum`.
    pub form: String,
    /// Upper limits per variable, rad (one value = every variable); empty: the robot's.
    pub joint_limit_max: Vec<f64>,
    /// Lower limits per variable, rad; empty: the robot's.
    pub joint_limit_min: Vec<f64>,
}

impl Default for HyrisoSubtasksConfig {
    fn default() -> Self {
        Self {
            obstacles: Vec::new(),
            k_psi_obstacles: 0.01,
            joint_limits: false,
            k_psi_joint_limits: 10.0,
            form: "product".into(),
            joint_limit_max: Vec::new(),
            joint_limit_min: Vec::new(),
        }
    }
}

fn error(message: String) -> RegistryError {
    RegistryError::Hyriso { message }
}

fn check(key: &str, value: f64, ok: bool, range: &str) -> Result<f64, RegistryError> {
    if ok && value.is_finite() {
        Ok(value)
    } else {
        Err(RegistryError::OutOfRange {
            key: format!("controllers.hyriso.{key}"),
            range: range.into(),
            value: Compact(value).to_string(),
        })
    }
}

impl HyrisoConfig {
    /// The laws' constants, checked.
    pub fn params(&self) -> Result<PassivityParams, RegistryError> {
        let ks = per_joint("controllers.hyriso.ks", &self.ks, 6)?;
        let mut out = PassivityParams {
            lambda: check(
                "lambda",
                self.lambda,
                self.lambda > 0.0,
                "finite values > 0 (1/s)",
            )?,
            ks: [0.0; 6],
            gamma: check("gamma", self.gamma, self.gamma >= 0.0, "finite values >= 0")?,
            rho: check("rho", self.rho, self.rho >= 0.0, "finite values >= 0")?,
            epsilon: check(
                "epsilon",
                self.epsilon,
                self.epsilon > 0.0,
                "finite values > 0",
            )?,
        };
        for (i, k) in ks.iter().enumerate() {
            out.ks[i] = check(
                &format!("ks[{}]", i + 1),
                *k,
                *k > 0.0,
                "finite values > 0 (actuator units per rad/s)",
            )?;
        }
        Ok(out)
    }

    /// The subtask set for a robot with parameters `robot`, checked.
    pub fn subtasks(&self, robot: &HyrisoParams) -> Result<SubtaskSet, RegistryError> {
        let s = &self.subtasks;
        let mut obstacles = Vec::with_capacity(s.obstacles.len());
        for (i, [x, y, big_r, r]) in s.obstacles.iter().enumerate() {
            obstacles.push(
                PointObstacle::new(Vector2::new(*x, *y), *big_r, *r)
                    .map_err(|e| error(format!("subtasks.obstacles[{}]: {e}", i + 1)))?,
            );
        }
        let mut set = SubtaskSet::none()
            .with_obstacles(&obstacles, s.k_psi_obstacles)
            .map_err(|e| error(format!("subtasks: {e}")))?;
        if s.joint_limits {
            let form =
                JointLimitForm::from_name(&s.form).ok_or_else(|| RegistryError::OutOfRange {
                    key: "controllers.hyriso.subtasks.form".into(),
                    range: "product, sum".into(),
                    value: format!("{:?}", s.form),
                })?;
            let limits = |key: &str, given: &[f64], default: JVec<6>| {
                if given.is_empty() {
                    Ok(default)
                } else {
                    per_joint(key, given, 6).map(|v| JVec::<6>::from_column_slice(&v))
                }
            };
            let max = limits(
                "controllers.hyriso.subtasks.joint_limit_max",
                &s.joint_limit_max,
                JVec::from(robot.q_limit),
            )?;
            let min = limits(
                "controllers.hyriso.subtasks.joint_limit_min",
                &s.joint_limit_min,
                -JVec::from(robot.q_limit),
            )?;
            let barrier = JointLimitBarrier::new(min, max, form)
                .map_err(|e| error(format!("subtasks: {e}")))?;
            set = set
                .with_joint_limits(barrier, s.k_psi_joint_limits)
                .map_err(|e| error(format!("subtasks: {e}")))?;
        }
        Ok(set)
    }

    /// The controller-side (nominal) parameters: the robot's scaled by `uncertainty`.
    pub fn nominal(&self, robot: &HyrisoParams) -> Result<HyrisoParams, RegistryError> {
        self.uncertainty
            .validate()
            .map_err(|e| error(e.to_string()))?;
        Ok(self.uncertainty.apply(robot))
    }

    /// Both laws for a robot with parameters `robot`.
    pub fn build(&self, robot: &HyrisoParams) -> Result<[HyrisoPassivity; 2], RegistryError> {
        let params = self.params()?;
        let subtasks = self.subtasks(robot)?;
        let nominal = self.nominal(robot)?;
        Ok([PassivityLaw::Adaptive, PassivityLaw::Robust]
            .map(|law| HyrisoPassivity::new(law, &params, &nominal).with_subtasks(subtasks)))
    }
}

/// `hyriso-adaptive` and `hyriso-robust` for `robot` (none when it is another robot and no
/// section is given).
pub fn build<const N: usize>(
    section: Option<&toml::Value>,
    robot: &str,
) -> Result<Vec<Box<dyn Controller<N>>>, RegistryError> {
    let config: HyrisoConfig = match section {
        Some(v) => v
            .clone()
            .try_into()
            .map_err(|e: toml::de::Error| error(e.to_string().trim_end().to_owned()))?,
        None if robot == HYRISO_ROBOT => HyrisoConfig::default(),
        None => return Ok(Vec::new()),
    };
    if robot != HYRISO_ROBOT {
        return Err(error(format!(
            "the hyriso laws are built on the regressor of the robot {HYRISO_ROBOT}; robot {robot} has none (remove the section)"
        )));
    }
    let mut out = Vec::new();
    for c in config.build(&HyrisoParams::nominal())? {
        let boxed: Box<dyn Controller<6>> = Box::new(RuntimeObstacles(c));
        let any: Box<dyn Any> = Box::new(boxed);
        let same = any.downcast::<Box<dyn Controller<N>>>().map_err(|_| {
            error(format!(
                "robot {HYRISO_ROBOT} has 6 configuration variables, the table {N}"
            ))
        })?;
        out.push(*same);
    }
    Ok(out)
}

// The table's entries must agree with the wire's capacity (one set fits every law).
const _: () = assert!(crate::wire::MAX_OBSTACLES == crate::control::hyriso::MAX_OBSTACLES);

/// A HyRiSo law as the daemon's table holds it: the law itself, plus its obstacles exposed
/// through [`Controller::obstacles`] / [`Controller::set_obstacles`], so that a
/// `SetObstacles` request (issue 13) replaces them between cycles. Every other method is the
/// law's own (a method added to [`Controller`] and overridden by [`HyrisoPassivity`] must be
/// forwarded here too).
pub struct RuntimeObstacles(pub HyrisoPassivity);

impl Controller<6> for RuntimeObstacles {
    fn name(&self) -> &'static str {
        self.0.name()
    }
    fn reset(&mut self, model: &dyn crate::model::RobotModel<6>, q: &JVec<6>, qd: &JVec<6>) {
        self.0.reset(model, q, qd)
    }
    fn step(
        &mut self,
        model: &dyn crate::model::RobotModel<6>,
        input: &crate::control::ControlInput<6>,
    ) -> crate::control::ControlOutput<6> {
        self.0.step(model, input)
    }
    fn tracks_trajectories(&self) -> bool {
        self.0.tracks_trajectories()
    }
    fn diagnostic_names(&self) -> &'static [&'static str] {
        self.0.diagnostic_names()
    }
    fn takes_task_references(&self) -> bool {
        self.0.takes_task_references()
    }
    fn obstacles(&self) -> Option<crate::wire::ObstacleSet> {
        let mut items = [crate::wire::Obstacle::default(); crate::wire::MAX_OBSTACLES];
        let present = self.0.subtasks().obstacles();
        for (slot, o) in items.iter_mut().zip(present) {
            *slot = crate::wire::Obstacle::new(
                o.center.x,
                o.center.y,
                o.avoid_distance,
                o.safe_distance,
            );
        }
        // The subtask checked them as the wire does (finite, 0 < r < R, at most 8), so this
        // is the same set.
        Some(crate::wire::ObstacleSet::new(&items[..present.len()]).unwrap_or_default())
    }
    /// The obstacles replaced, the obstacle gain and the joint-limit subtask kept (the gain is
    /// the configured `k_psi_obstacles`). No allocation: the set and the subtasks are `Copy`.
    fn set_obstacles(&mut self, obstacles: &crate::wire::ObstacleSet) {
        let mut points = [PointObstacle {
            center: Vector2::zeros(),
            avoid_distance: 0.0,
            safe_distance: 0.0,
        }; crate::wire::MAX_OBSTACLES];
        for (slot, o) in points.iter_mut().zip(obstacles.as_slice()) {
            *slot = PointObstacle {
                center: Vector2::new(o.x, o.y),
                avoid_distance: o.avoid_distance,
                safe_distance: o.safe_distance,
            };
        }
        let current = *self.0.subtasks();
        // A checked set (ObstacleSet::new: finite, 0 < r < R, at most MAX_OBSTACLES) passes the
        // subtask's own check; should it not, the obstacles stay as they were.
        if let Ok(next) =
            current.with_obstacles(&points[..obstacles.len()], current.obstacle_gain())
        {
            self.0.set_subtasks(next);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::registry::{build_table, ControllersConfig};
    use crate::control::{ControlInput, JointReference, Reference};
    use crate::model::{hyriso, RobotModel};
    use crate::sim::{integrate_period, FreeSpace, PlantState};

    fn config(section: &str) -> ControllersConfig {
        toml::from_str(section).unwrap()
    }

    fn err(section: &str) -> String {
        build_table::<6>(&config(section), "hyriso")
            .err()
            .expect("must be refused")
            .to_string()
    }

    #[test]
    fn the_laws_are_registered_for_hyriso_only() {
        let t = build_table::<6>(&ControllersConfig::default(), "hyriso").unwrap();
        assert!(t.index_of("hyriso-adaptive").is_some());
        assert!(t.index_of("hyriso-robust").is_some());
        let t = build_table::<6>(&ControllersConfig::default(), "puma560").unwrap();
        assert!(t.index_of("hyriso-adaptive").is_none());
        let e = build_table::<6>(&config("[hyriso]\n"), "puma560")
            .err()
            .unwrap()
            .to_string();
        assert_eq!(
            e,
            "[controllers.hyriso]: the hyriso laws are built on the regressor of the robot hyriso; robot puma560 has none (remove the section)"
        );
        let e = build_table::<2>(&config("[hyriso]\n"), "elbow2")
            .err()
            .unwrap()
            .to_string();
        assert!(e.contains("robot elbow2 has none"), "{e}");
    }

    #[test]
    fn bad_sections_are_refused_naming_the_key() {
        assert_eq!(
            err("[hyriso]\nlambda = -1\n"),
            "controllers.hyriso.lambda: must be in finite values > 0 (1/s), got -1"
        );
        assert_eq!(
            err("[hyriso]\nks = [1.0, 0.5, 0.0, 2.5, 0.05, 1.0]\n"),
            "controllers.hyriso.ks[3]: must be in finite values > 0 (actuator units per rad/s), got 0"
        );
        assert_eq!(
            err("[hyriso]\nks = [1.0, 2.0]\n"),
            "controllers.hyriso.ks: 2 values given, the robot has 6 joints (give 1 or 6)"
        );
        assert_eq!(
            err("[hyriso]\nepsilon = 0\n"),
            "controllers.hyriso.epsilon: must be in finite values > 0, got 0"
        );
        assert_eq!(
            err("[hyriso.uncertainty]\nmass = 0\n"),
            "[controllers.hyriso]: uncertainty.mass: the factor must be finite and > 0, got 0"
        );
        assert_eq!(
            err("[hyriso.subtasks]\nobstacles = [[0.6, 0.3, 0.06, 0.03], [0.1, 0.2, 0.03, 0.06]]\n"),
            "[controllers.hyriso]: subtasks.obstacles[2]: obstacle at (0.1, 0.2) m: need 0 < r < R (minimum safe distance below the avoidance distance), got R = 0.03 m, r = 0.06 m"
        );
        assert_eq!(
            err("[hyriso.subtasks]\njoint_limits = true\nform = \"max\"\n"),
            "controllers.hyriso.subtasks.form: must be in product, sum, got \"max\""
        );
        assert_eq!(
            err("[hyriso.subtasks]\njoint_limits = true\njoint_limit_max = [2.8, 2.4, -3.0, 3.1, 2.0, 3.1]\n"),
            "[controllers.hyriso]: subtasks: joint 3: the limits must be finite with min < max, got [-2, -3]"
        );
        assert_eq!(
            err("[hyriso.subtasks]\nk_psi_obstacles = -0.1\n"),
            "[controllers.hyriso]: subtasks: obstacle gain k_psi: must be finite and >= 0, got -0.1"
        );
        assert!(err("[hyriso]\nstiffness = 3\n")
            .starts_with("[controllers.hyriso]: unknown field `stiffness`"));
    }

    /// Regression-style check of the run-time path (issue 13): the table's entries expose
    /// the configured obstacles, take a new set (gain and joint limits kept) and then step
    /// exactly as a law built with that set does.
    #[test]
    fn table_entries_take_run_time_obstacles_and_step_as_a_law_built_with_them() {
        use crate::wire::{Obstacle, ObstacleSet};
        let section = "[subtasks]\nobstacles = [[0.62, 0.3, 0.06, 0.03]]\njoint_limits = true\n";
        let c: HyrisoConfig = toml::from_str(section).unwrap();
        let robot = HyrisoParams::nominal();
        let [law, _] = c.build(&robot).unwrap();
        let mut entry = RuntimeObstacles(law);
        assert_eq!(
            entry.obstacles().unwrap().as_slice(),
            [Obstacle::new(0.62, 0.3, 0.06, 0.03)]
        );
        let set = ObstacleSet::new(&[
            Obstacle::new(0.5, 0.2, 0.3, 0.01),
            Obstacle::new(-0.1, 0.45, 0.1, 0.02),
        ])
        .unwrap();
        entry.set_obstacles(&set);
        assert_eq!(entry.obstacles().unwrap(), set);
        let subtasks = entry.0.subtasks();
        assert_eq!(subtasks.obstacle_gain(), 0.01);
        assert!(subtasks.joint_limits().is_some());
        // The same law built with those obstacles in its section.
        let other: HyrisoConfig = toml::from_str(
            "[subtasks]\nobstacles = [[0.5, 0.2, 0.3, 0.01], [-0.1, 0.45, 0.1, 0.02]]\njoint_limits = true\n",
        )
        .unwrap();
        let [mut built, _] = other.build(&robot).unwrap();
        let truth = hyriso();
        let q = JVec::<6>::from([-0.2966, 0.4820, 0.5247, 0.6474, 0.5419, 0.5335]);
        let reference = Reference::Joint(JointReference {
            q,
            qd: JVec::zeros(),
            qdd: JVec::zeros(),
        });
        let input = ControlInput {
            t: 0.0,
            dt: 1e-3,
            q,
            qd: JVec::zeros(),
            tau_measured: JVec::zeros(),
            wrench: Default::default(),
            reference,
            goal: reference,
        };
        let a = entry.step(&truth, &input);
        let b = built.step(&truth, &input);
        assert_eq!(a.tau, b.tau);
        // ψ_s differs from the configured set's: the obstacles are in the law.
        let [mut configured, _] = c.build(&robot).unwrap();
        assert_ne!(configured.step(&truth, &input).tau, a.tau);
        // Cleared: no obstacle left, the law's distance diagnostic is infinite (joint limits
        // still active).
        entry.set_obstacles(&ObstacleSet::empty());
        assert!(entry.obstacles().unwrap().is_empty());
        assert_eq!(
            entry.step(&truth, &input).diagnostics.extra[8],
            f64::INFINITY
        );
    }

    #[test]
    fn the_section_sets_the_subtasks_and_the_nominal_model() {
        let c: HyrisoConfig = toml::from_str(
            "[uncertainty]\nmass = 0.8\nsoft_actuation = 0.7\n[subtasks]\nobstacles = [[0.62, 0.3, 0.06, 0.03]]\njoint_limits = true\nform = \"sum\"\njoint_limit_max = [2.8, 2.4, 0.7, 3.14, 2.0, 3.14]\n",
        )
        .unwrap();
        let robot = HyrisoParams::nominal();
        let set = c.subtasks(&robot).unwrap();
        assert_eq!(set.obstacles().len(), 1);
        let (barrier, gain) = set.joint_limits().unwrap();
        assert_eq!((barrier.max[2], barrier.min[2], *gain), (0.7, -2.0, 10.0));
        assert_eq!(barrier.form, JointLimitForm::Sum);
        let nominal = c.nominal(&robot).unwrap();
        assert_eq!(nominal.rigid_mass[0], robot.rigid_mass[0] * 0.8);
        assert_eq!(nominal.soft_actuation[1], robot.soft_actuation[1] * 0.7);
        assert_eq!(nominal.stiffness, robot.stiffness);
    }

    /// From rest at the spec's bent q0 with the reference the loop gives a controller it
    /// switches to (a joint reference at the measured q), `seconds` on the true plant with the
    /// torque clamped to the robot's limits: (max tip motion m, max |q − q0| rad, final
    /// max |q̇| rad/s).
    fn at_rest(law: &mut HyrisoPassivity, seconds: f64) -> (f64, f64, f64) {
        let truth = hyriso();
        let q0 = JVec::<6>::from([-0.2966, 0.4820, 0.5247, 0.6474, 0.5419, 0.5335]);
        let x0 = truth.fk(&q0).translation.vector;
        let reference = Reference::Joint(JointReference {
            q: q0,
            qd: JVec::zeros(),
            qdd: JVec::zeros(),
        });
        let mut s = PlantState::at_rest(q0);
        let lim = truth.limits().tau_max;
        let (mut tip_moved, mut q_moved) = (0.0f64, 0.0f64);
        for k in 0..(seconds * 1e3) as usize {
            let input = ControlInput {
                t: k as f64 * 1e-3,
                dt: 1e-3,
                q: s.q,
                qd: s.qd,
                tau_measured: JVec::zeros(),
                wrench: Default::default(),
                reference,
                goal: reference,
            };
            let out = law.step(&truth, &input);
            let tau = JVec::<6>::from_fn(|i, _| out.tau[i].clamp(-lim[i], lim[i]));
            integrate_period(&truth, &FreeSpace, &mut s, &tau, 1e-3, 2);
            tip_moved = tip_moved.max((truth.fk(&s.q).translation.vector - x0).norm());
            q_moved = q_moved.max((s.q - q0).amax());
        }
        (tip_moved, q_moved, s.qd.amax())
    }

    /// Switching to either law at rest holds the arm still (the project's rule) with the
    /// daemon's default (exact) model, also with an obstacle near the body; the adaptive law
    /// also with the spec's perturbed nominal model (the stiffness error moves the tip by
    /// 1.4 mm before the estimate and the task loop pull it back; the live switch tests'
    /// bound is 5 mm).
    #[test]
    fn switching_to_either_law_at_rest_holds_still() {
        let perturbed =
            "[uncertainty]\nmass = 0.8\ninertia = 0.8\nstiffness = 1.3\ndamping = 0.7\n";
        for (section, laws, bound) in [
            ("", 2, 0.0),
            (
                "[subtasks]\nobstacles = [[0.62, 0.3, 0.06, 0.03]]\n",
                2,
                0.0,
            ),
            (perturbed, 1, 5e-3),
        ] {
            let c: HyrisoConfig = toml::from_str(section).unwrap();
            for mut law in c
                .build(&HyrisoParams::nominal())
                .unwrap()
                .into_iter()
                .take(laws)
            {
                let (tip, q, qd) = at_rest(&mut law, 6.0);
                println!(
                    "{} [{}]: tip moved {tip:.2e} m, q moved {q:.2e} rad, final |qd| {qd:.2e} rad/s",
                    law.name(),
                    section.replace('\n', " ")
                );
                assert!(tip <= bound, "{}: tip moved {tip} m", law.name());
                assert!(
                    q <= 0.05 && qd < 1e-6,
                    "{}: q moved {q} rad, |qd| {qd}",
                    law.name()
                );
            }
        }
    }

    /// A limitation of the task-space laws, kept as a reported result (docs/hyriso.md): the
    /// robust law (no adaptation) with an overestimated stiffness (K × 1.3) does *not* hold
    /// still at rest. Its excess 0.3 K κ pushes the curvatures outward in the null space of
    /// the task, where nothing stiffens the arm (s → 0 bounds q̇ − v, not q): the curvatures
    /// run to the torque limits (κ3 to 4 rad, past its π limit) and the tip moves by
    /// centimetres on the way. The same with ρ = 0 (the nominal law); the adaptive law
    /// learns the stiffness and holds.
    #[test]
    fn the_robust_law_with_an_overestimated_stiffness_drifts_in_the_null_space() {
        for rho in [0.0, 1.0] {
            let c: HyrisoConfig =
                toml::from_str(&format!("rho = {rho}\n[uncertainty]\nstiffness = 1.3\n")).unwrap();
            let [_, mut robust] = c.build(&HyrisoParams::nominal()).unwrap();
            let (tip, q, _) = at_rest(&mut robust, 3.0);
            println!("robust, rho = {rho}: tip moved {tip:.2e} m, q moved {q:.2e} rad");
            assert!(
                q > 1.0 && tip > 0.01,
                "rho = {rho}: q moved {q} rad, tip {tip} m"
            );
        }
    }
}
