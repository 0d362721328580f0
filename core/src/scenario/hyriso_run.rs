//! The offline closed loop of the HyRiSo scenarios (spec §3.2): the true `hyriso` plant, one
//! of the two passivity-based laws on a nominal model off the truth by `uncertainty`, a
//! planar reference (the circle of HY1a/b/HY3 or the polyline of HY2), an optional constant
//! tip force (HY1b), the null-space subtasks (HY2 obstacles, HY3 joint limits), and the
//! series the claims are checked on.
//!
//! Actuation: the controller sends τ_cmd = A_nom p (its nominal A, the wire's convention,
//! docs/hyriso.md); the plant applies A_true p = (A_true A_nom⁻¹) τ_cmd, so the actuator
//! factors of `uncertainty` are exercised here as in `armd-plant`. The torque guard clamps
//! τ_cmd to the limits first (as the daemon's guard does), then the ratio is applied.

use crate::control::hyriso::{
    control_points, HyrisoPassivity, JointLimitBarrier, JointLimitForm, PassivityLaw,
    PassivityParams, PointObstacle, SampledDamping, SubtaskSet, CONTROL_POINT_NAMES,
};
use crate::control::{
    ControlDiagnostics, ControlInput, ControlOutput, Controller, Reference, TaskReference,
};
use crate::model::{hyriso, hyriso_from, HyrisoParams, HyrisoPerturbation, JVec, RobotModel};
use crate::scenario::closed_loop::{
    run_closed_loop, velocity_divergence, Cycle, LoopHooks, LoopSettings,
};
use crate::scenario::path::quintic;
use crate::sim::{ConstantWrench, PlantState};
use nalgebra::{Isometry3, Translation3, Vector2, Vector6};

/// The spec's start (DLS IK of (0.3, 0.5, 0.3, 0.4, 0.3, 0.4), tip at (0.55, 0.25)).
pub const SPEC_Q0: [f64; 6] = [-0.2966, 0.4820, 0.5247, 0.6474, 0.5419, 0.5335];

/// The planar reference.
#[derive(Clone, Debug, PartialEq)]
pub enum PlanarPath {
    /// X_d = c + r (cos ωt, sin ωt), ω = 2π / period.
    Circle {
        center: [f64; 2],
        radius: f64,
        period: f64,
    },
    /// Quintic rest-to-rest segments between the points, `segment_s` each, then held.
    Polyline {
        points: Vec<[f64; 2]>,
        segment_s: f64,
    },
}

impl PlanarPath {
    /// X_d, Ẋ_d, Ẍ_d at `t`.
    pub fn at(&self, t: f64) -> (Vector2<f64>, Vector2<f64>, Vector2<f64>) {
        match self {
            Self::Circle {
                center,
                radius,
                period,
            } => {
                let w = 2.0 * std::f64::consts::PI / period;
                let (s, c) = (w * t).sin_cos();
                let r = *radius;
                (
                    Vector2::new(center[0] + r * c, center[1] + r * s),
                    Vector2::new(-r * w * s, r * w * c),
                    Vector2::new(-r * w * w * c, -r * w * w * s),
                )
            }
            Self::Polyline { points, segment_s } => {
                let last = points.len() - 1;
                let k = ((t / segment_s).floor().max(0.0) as usize).min(last.saturating_sub(1));
                let (a, b) = (Vector2::from(points[k]), Vector2::from(points[k + 1]));
                let t0 = k as f64 * segment_s;
                let (s, ds, dds) = quintic(t, t0, t0 + segment_s);
                let d = b - a;
                (a + d * s, d * ds, d * dds)
            }
        }
    }
}

/// What to run.
#[derive(Clone, Debug, PartialEq)]
pub struct HyrisoSetup {
    pub law: PassivityLaw,
    pub params: PassivityParams,
    /// How the laws' damping is applied over the period (default implicit; explicit is the
    /// published law as sampled, docs/hyriso.md).
    pub damping: SampledDamping,
    pub path: PlanarPath,
    pub duration: f64,
    /// Constant force on the tip, base frame (x, y), N.
    pub tip_force: [f64; 2],
    /// Point obstacles (always measured; avoided only with `subtask`).
    pub obstacles: Vec<PointObstacle>,
    /// The null-space subtasks on.
    pub subtask: bool,
    /// k_ψ of the obstacle subtask, rad²/s.
    pub k_psi_obstacles: f64,
    /// The joint-limit subtask (with `subtask`) and its k_ψ and form.
    pub joint_limit_subtask: bool,
    pub k_psi_joint_limits: f64,
    pub form: JointLimitForm,
    /// The limits measured (and, with the subtask, kept), rad.
    pub joint_limit_max: [f64; 6],
    pub joint_limit_min: [f64; 6],
    /// The controller's nominal model relative to the true robot.
    pub uncertainty: HyrisoPerturbation,
    pub q0: [f64; 6],
    pub dt: f64,
    pub substeps: usize,
}

impl HyrisoSetup {
    /// The spec's HY1a for `law`: the circle c = (0.45, 0.25) m, r = 0.1 m, 5 s per
    /// revolution, 10 s, the spec's nominal model and starting gains.
    pub fn spec_circle(law: PassivityLaw) -> Self {
        let q = HyrisoParams::nominal().q_limit;
        Self {
            law,
            params: PassivityParams::default(),
            damping: SampledDamping::Implicit,
            path: PlanarPath::Circle {
                center: [0.45, 0.25],
                radius: 0.1,
                period: 5.0,
            },
            duration: 10.0,
            tip_force: [0.0, 0.0],
            obstacles: Vec::new(),
            subtask: false,
            k_psi_obstacles: 0.01,
            joint_limit_subtask: false,
            k_psi_joint_limits: 10.0,
            form: JointLimitForm::Product,
            joint_limit_max: q,
            joint_limit_min: q.map(|v| -v),
            uncertainty: HyrisoPerturbation::spec_nominal(),
            q0: SPEC_Q0,
            dt: 1e-3,
            substeps: 2,
        }
    }

    /// The subtask set the controller runs with.
    pub fn subtasks(&self) -> Result<SubtaskSet, String> {
        if !self.subtask {
            return Ok(SubtaskSet::none());
        }
        let mut set = SubtaskSet::none()
            .with_obstacles(&self.obstacles, self.k_psi_obstacles)
            .map_err(|e| e.to_string())?;
        if self.joint_limit_subtask {
            let b = JointLimitBarrier::new(
                JVec::from(self.joint_limit_min),
                JVec::from(self.joint_limit_max),
                self.form,
            )
            .map_err(|e| e.to_string())?;
            set = set
                .with_joint_limits(b, self.k_psi_joint_limits)
                .map_err(|e| e.to_string())?;
        }
        Ok(set)
    }
}

/// The recorded series (one entry per control cycle).
#[derive(Clone, Debug, Default)]
pub struct HyrisoRun {
    pub t: Vec<f64>,
    pub x_d: Vec<Vector2<f64>>,
    pub x: Vec<Vector2<f64>>,
    /// ‖X_d − X‖ of the true tip, m.
    pub error: Vec<f64>,
    pub sliding: Vec<f64>,
    pub estimate_norm: Vec<f64>,
    pub q: Vec<[f64; 6]>,
    /// min over control points and obstacles of the true body's distance, m (∞: none).
    pub min_distance: Vec<f64>,
    /// Which control point was closest (index into `CONTROL_POINT_NAMES`).
    pub closest_point: Vec<usize>,
    /// Commanded τ_cmd = A_nom p (before the guard), N m.
    pub tau: Vec<[f64; 6]>,
    /// H11's cross term sᵀY_2(Θ̃_0 + δu) and the bound it must stay under (ερ/4 inside the
    /// boundary layer, 0 outside), robust law only.
    pub cross_term: Vec<(f64, f64)>,
    pub abort_reason: Option<String>,
    pub torque_limits: [f64; 6],
    pub ultimate_bound: f64,
    /// ‖Θ_0 − Θ_2‖, normalised units (the spec's ρ is 1.2 × this).
    pub nominal_distance: f64,
}

/// The controller as the plant sees it: τ_applied = (A_true A_nom⁻¹) τ_cmd.
struct Actuated {
    law: HyrisoPassivity,
    ratio: JVec<6>,
    /// The last τ_cmd before the guard.
    command: JVec<6>,
}

impl Controller<6> for Actuated {
    fn name(&self) -> &'static str {
        self.law.name()
    }
    fn reset(&mut self, model: &dyn RobotModel<6>, q: &JVec<6>, qd: &JVec<6>) {
        self.law.reset(model, q, qd)
    }
    fn takes_task_references(&self) -> bool {
        true
    }
    fn step(&mut self, model: &dyn RobotModel<6>, input: &ControlInput<6>) -> ControlOutput<6> {
        let mut out = self.law.step(model, input);
        self.command = out.tau;
        // Guard first (the daemon's), then the actuators' true gains.
        let lim = crate::model::hyriso().limits().tau_max;
        out.tau =
            crate::scenario::closed_loop::guard_torque(&out.tau, &lim).component_mul(&self.ratio);
        out
    }
}

struct Hooks<'a> {
    setup: &'a HyrisoSetup,
    plant: &'a crate::model::Hyriso,
    /// Θ̃_0 = Θ_0 − Θ_2 (normalised).
    theta_error: crate::control::hyriso::regressor::RowParameters,
    run: HyrisoRun,
}

impl LoopHooks<6, Actuated> for Hooks<'_> {
    fn input(&mut self, input: &mut ControlInput<6>, _: &PlantState<6>) {
        let (x, v, a) = self.setup.path.at(input.t);
        let r = Reference::Task(TaskReference {
            pose: Isometry3::from_parts(Translation3::new(x.x, x.y, 0.0), Default::default()),
            twist: Vector6::new(v.x, v.y, 0.0, 0.0, 0.0, 0.0),
            accel: Vector6::new(a.x, a.y, 0.0, 0.0, 0.0, 0.0),
        });
        input.reference = r;
        input.goal = r;
    }

    fn record(&mut self, c: &Actuated, cycle: &Cycle<6>) {
        let (xd, _, _) = self.setup.path.at(cycle.t);
        let tip = self.plant.fk(&cycle.state.q).translation.vector;
        let x = Vector2::new(tip.x, tip.y);
        let d: &ControlDiagnostics = &cycle.output.diagnostics;
        let run = &mut self.run;
        run.t.push(cycle.t);
        run.x_d.push(xd);
        run.x.push(x);
        run.error.push((xd - x).norm());
        run.sliding.push(d.extra[3]);
        run.estimate_norm.push(c.law.estimate().norm());
        let q = cycle.state.q;
        run.q.push([q[0], q[1], q[2], q[3], q[4], q[5]]);
        let (mut best, mut which) = (f64::INFINITY, 0);
        if !self.setup.obstacles.is_empty() {
            for (j, p) in control_points(self.plant, &q).iter().enumerate() {
                for o in &self.setup.obstacles {
                    let dist = o.distance(&p.position);
                    if dist < best {
                        (best, which) = (dist, j);
                    }
                }
            }
        }
        run.min_distance.push(best);
        run.closest_point.push(which);
        let tau = c.command;
        run.tau
            .push([tau[0], tau[1], tau[2], tau[3], tau[4], tau[5]]);
        if self.setup.law == PassivityLaw::Robust {
            let (y2t_s, du) = c.law.last_cross_term_factors();
            let cross = y2t_s.dot(&(self.theta_error + du));
            let p = &self.setup.params;
            let bound = if y2t_s.norm() <= p.epsilon {
                p.epsilon * p.rho / 4.0
            } else {
                0.0
            };
            run.cross_term.push((cross, bound));
        }
    }

    fn check(&mut self, c: &Cycle<6>) -> Option<String> {
        velocity_divergence(c.state, self.plant.limits(), 4.0, c.t)
    }
}

/// Run `setup`.
pub fn run_hyriso(setup: &HyrisoSetup) -> Result<HyrisoRun, String> {
    let truth_params = HyrisoParams::nominal();
    let plant = hyriso();
    setup.uncertainty.validate().map_err(|e| e.to_string())?;
    let nominal = setup.uncertainty.apply(&truth_params);
    let model = hyriso_from(&nominal);
    let law = HyrisoPassivity::new(setup.law, &setup.params, &nominal)
        .with_damping(setup.damping)
        .with_subtasks(setup.subtasks()?);
    let theta_true = law.regressor().row_parameters(&truth_params);
    let theta_error = crate::control::hyriso::regressor::RowParameters::repeat(1.0) - theta_true;
    let u = &setup.uncertainty;
    // A_true / A_nom = 1 / factor (the controller believes A_nom = factor × A_true).
    let ratio = JVec::<6>::from([
        1.0 / u.joint_actuation,
        1.0 / u.joint_actuation,
        1.0 / u.joint_actuation,
        1.0 / u.soft_actuation,
        1.0 / u.joint_actuation,
        1.0 / u.soft_actuation,
    ]);
    let ultimate_bound = law.ultimate_bound();
    let mut controller = Actuated {
        law,
        ratio,
        command: JVec::zeros(),
    };
    let lim = plant.limits().tau_max;
    let mut hooks = Hooks {
        setup,
        plant: &plant,
        theta_error,
        run: HyrisoRun {
            torque_limits: [lim[0], lim[1], lim[2], lim[3], lim[4], lim[5]],
            ultimate_bound,
            nominal_distance: theta_error.norm(),
            ..HyrisoRun::default()
        },
    };
    let env = ConstantWrench(Vector6::new(
        setup.tip_force[0],
        setup.tip_force[1],
        0.0,
        0.0,
        0.0,
        0.0,
    ));
    let end = run_closed_loop(
        &plant,
        &model,
        &env,
        &mut controller,
        &mut hooks,
        JVec::from(setup.q0),
        &LoopSettings {
            dt: setup.dt,
            cycles: (setup.duration / setup.dt).round() as usize,
            substeps: setup.substeps.max(1),
        },
    );
    hooks.run.abort_reason = end.abort_reason;
    Ok(hooks.run)
}

/// The name of control point `index`.
pub fn control_point_name(index: usize) -> &'static str {
    CONTROL_POINT_NAMES[index]
}
