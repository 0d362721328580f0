//! The HyRiSo review's experiments (spec §3.2) on the `hyriso` robot with `hyriso-adaptive`
//! or `hyriso-robust`: `hyriso-circle` (HY1a), `hyriso-circle-disturbed` (HY1b, a constant
//! tip force), `hyriso-obstacles` (HY2, line segments past two point obstacles, subtask
//! on/off) and `hyriso-joint-limits` (HY3, θ3 ≤ 0.70 rad, subtask on/off). One parameter
//! table for all four, with each scenario's defaults (docs/hyriso.md, docs/scenarios.md).

use super::catalog::{
    param, MetricSpec, RunRequest, ScenarioDefinition, ScenarioInfo, ScenarioReport, SeriesSpec,
};
use super::definition::ScenarioError;
use super::figure::{Figure, FigurePanel, FigureSeries};
use super::hyriso_run::{control_point_name, run_hyriso, HyrisoRun, HyrisoSetup, PlanarPath};
use super::params::{ParamSet, ParamSpec, ParamTable, Range};
use crate::control::hyriso::{
    JointLimitForm, PassivityLaw, PassivityParams, PointObstacle, SampledDamping,
};
use crate::model::{HyrisoPerturbation, HYRISO_COORDINATES};
use nalgebra::Vector2;
use serde::Serialize;

/// The controllers (the default first).
pub const CONTROLLERS: [&str; 2] = ["hyriso-adaptive", "hyriso-robust"];

/// Which experiment.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Experiment {
    Circle,
    CircleDisturbed,
    Obstacles,
    JointLimits,
}

pub struct HyrisoScenario {
    experiment: Experiment,
    info: ScenarioInfo,
}

const fn metric(key: &'static str, unit: &'static str, doc: &'static str) -> MetricSpec {
    MetricSpec { key, unit, doc }
}

pub const METRICS: &[MetricSpec] = &[
    metric("scenario", "", "scenario name"),
    metric("controller", "", "controller name"),
    metric("duration_s", "s", "simulated time the run was meant to last"),
    metric("simulated_s", "s", "simulated time actually run"),
    metric("completed", "", "the run reached its end"),
    metric("diverged", "", "the run was aborted (state ran away)"),
    metric("abort_reason", "", "why it was aborted, or null"),
    metric("saturated_cycles", "", "cycles with a commanded torque clamped"),
    metric("max_abs_torque", "N m", "largest |commanded torque| per variable"),
    metric("torque_limits", "N m", "the robot's torque limits"),
    metric("rms_error_final_m", "m", "RMS |X_d - X| over the last 2 s"),
    metric("rms_error_early_m", "m", "RMS |X_d - X| over [1, 3] s (H1's reference)"),
    metric("rms_error_after_2s_m", "m", "RMS |X_d - X| over [2 s, end] (H3)"),
    metric("max_error_m", "m", "max |X_d - X| over [2 s, end]"),
    metric("min_obstacle_distance_m", "m", "min over time, control points and obstacles of the distance (null: no obstacles)"),
    metric("min_obstacle_distance_point", "", "the control point where it was reached"),
    metric("min_obstacle_distance_at_s", "s", "when"),
    metric("collision", "", "some control point came inside an obstacle's safe distance r"),
    metric("joint_limit_violation", "", "some variable left [joint_limit_min, joint_limit_max]"),
    metric("joint_limit_max_excess_rad", "rad", "largest excess past a limit (0: none)"),
    metric("max_q", "rad", "largest value per variable"),
    metric("sliding_norm_final", "", "|s| at the end"),
    metric("max_sliding_norm_late", "", "max |s| over [5 s, end] (H2)"),
    metric("ultimate_bound", "", "delta = sqrt(eps rho / (4 lambda_min(Q))) (robust; null otherwise)"),
    metric("parameter_estimate_norm_max", "", "max |Theta_2 hat| (adaptive; null otherwise)"),
    metric("parameter_estimate_norm_initial", "", "|Theta_0| = sqrt(96)"),
    metric("nominal_parameter_distance", "", "|Theta_0 - Theta_2| of the chosen uncertainty (the spec's rho is 1.2 x this)"),
    metric("h11_violations", "", "robust: cycles where s^T Y_2 (Theta_0 tilde + du) exceeded its bound (22) (null otherwise)"),
    metric("h11_cycles", "", "robust: cycles checked"),
];

pub static CIRCLE: HyrisoScenario = HyrisoScenario::new(
    Experiment::Circle,
    "hyriso-circle",
    "HyRiSo HY1a: the 2R2S hybrid robot tracks a 0.1 m circle about (0.45, 0.25) m, two revolutions in 10 s, with the passivity-based law on a model off in masses, K, D and actuators",
);
pub static CIRCLE_DISTURBED: HyrisoScenario = HyrisoScenario::new(
    Experiment::CircleDisturbed,
    "hyriso-circle-disturbed",
    "HyRiSo HY1b: HY1a under a constant tip force (0.5, -0.5) N from t = 0",
);
pub static OBSTACLES: HyrisoScenario = HyrisoScenario::new(
    Experiment::Obstacles,
    "hyriso-obstacles",
    "HyRiSo HY2: line segments past two point obstacles (R = 6 cm, r = 3 cm), the avoidance subtask on the body's control points on or off",
);
pub static JOINT_LIMITS: HyrisoScenario = HyrisoScenario::new(
    Experiment::JointLimits,
    "hyriso-joint-limits",
    "HyRiSo HY3: HY1a with theta3 <= 0.70 rad, the joint-limit subtask (25) on or off",
);

impl HyrisoScenario {
    const fn new(experiment: Experiment, name: &'static str, description: &'static str) -> Self {
        Self {
            experiment,
            info: ScenarioInfo {
                name,
                description,
                robot: "hyriso",
                controllers: &CONTROLLERS,
                primary: SeriesSpec {
                    key: "task_error",
                    label: "|X_d - X|",
                    unit: "m",
                },
                metrics: METRICS,
            },
        }
    }

    /// The spec's setup of this experiment for `law`.
    pub fn spec_setup(&self, law: PassivityLaw) -> HyrisoSetup {
        let mut s = HyrisoSetup::spec_circle(law);
        match self.experiment {
            Experiment::Circle => {}
            Experiment::CircleDisturbed => s.tip_force = [0.5, -0.5],
            Experiment::Obstacles => {
                s.path = PlanarPath::Polyline {
                    points: vec![[0.55, 0.25], [0.55, 0.50], [0.30, 0.60], [0.05, 0.60]],
                    segment_s: 3.0,
                };
                s.obstacles = vec![
                    PointObstacle {
                        center: Vector2::new(0.62, 0.30),
                        avoid_distance: 0.06,
                        safe_distance: 0.03,
                    },
                    PointObstacle {
                        center: Vector2::new(0.36, 0.33),
                        avoid_distance: 0.06,
                        safe_distance: 0.03,
                    },
                ];
                s.subtask = true;
            }
            Experiment::JointLimits => {
                s.joint_limit_max[2] = 0.70;
                s.subtask = true;
                s.joint_limit_subtask = true;
            }
        }
        s
    }
}

fn table(s: &HyrisoSetup, experiment: Experiment) -> ParamTable {
    let p = PassivityParams::default();
    let u = HyrisoPerturbation::spec_nominal();
    let obstacles: Vec<Vec<f64>> = s
        .obstacles
        .iter()
        .map(|o| vec![o.center.x, o.center.y, o.avoid_distance, o.safe_distance])
        .collect();
    let obstacle_refs: Vec<&[f64]> = obstacles.iter().map(|o| o.as_slice()).collect();
    let mut t = ParamTable::new(6)
        .with(ParamSpec::number("lambda", "1/s", p.lambda, "Lambda = lambda I").range(Range::Positive))
        .with(
            ParamSpec::per_joint("ks", "actuator units s/rad", &p.ks, "K_s per row")
                .range(Range::Positive),
        )
        .with(ParamSpec::number("gamma", "1", p.gamma, "Gamma = gamma I (adaptive)").range(Range::NonNegative))
        .with(ParamSpec::number("rho", "1", p.rho, "rho of the robust term (normalised units)").range(Range::NonNegative))
        .with(ParamSpec::number("epsilon", "1", p.epsilon, "boundary layer epsilon of the robust term").range(Range::Positive))
        .with(ParamSpec::choice(
            "damping",
            &["implicit", "explicit"],
            "implicit",
            "the laws' damping over the period: backward-Euler (G^-1 + T M^-1)^-1 s, or the published K_s s held (unstable where T lambda_max(M^-1 A K_s) > 2)",
        ))
        .with(ParamSpec::number("duration", "s", s.duration, "simulated time").range(Range::Between(0.01, 600.0)))
        .with(ParamSpec::vector(
            "uncertainty",
            "1",
            &[u.mass, u.inertia, u.stiffness, u.damping, u.joint_actuation, u.soft_actuation],
            "the controller's model / the robot: mass, inertia, stiffness, damping, joint_actuation, soft_actuation",
        ).range(Range::Between(0.1, 10.0)))
        .with(ParamSpec::vector("tip_force", "N", &s.tip_force, "constant force on the tip (x, y), base frame"))
        .with(ParamSpec::tuples(
            "obstacles",
            "m",
            4,
            &obstacle_refs,
            "point obstacles x,y,R,r (';'-separated): measured always, avoided with subtask=on",
        ))
        .with(ParamSpec::choice(
            "subtask",
            &["on", "off"],
            if s.subtask { "on" } else { "off" },
            "the null-space subtasks (obstacles; joint limits in hyriso-joint-limits)",
        ))
        .with(ParamSpec::number("k_psi_obstacles", "rad^2/s", s.k_psi_obstacles, "gain of the obstacle subtask").range(Range::NonNegative))
        .with(ParamSpec::number("k_psi_joint_limits", "", s.k_psi_joint_limits, "gain of the joint-limit subtask").range(Range::NonNegative))
        .with(ParamSpec::choice("form", &["product", "sum"], "product", "joint-limit function (25): the printed product or the sum"))
        .with(ParamSpec::per_joint("joint_limit_max", "rad", &s.joint_limit_max, "upper limits (measured; kept by the subtask)"))
        .with(ParamSpec::per_joint("joint_limit_min", "rad", &s.joint_limit_min, "lower limits"));
    if matches!(experiment, Experiment::Obstacles) {
        t = t.with(
            ParamSpec::number("segment_time", "s", 3.0, "time per line segment")
                .range(Range::Positive),
        );
    } else {
        t = t
            .with(ParamSpec::vector(
                "center",
                "m",
                &[0.45, 0.25],
                "circle centre (x, y)",
            ))
            .with(ParamSpec::number("radius", "m", 0.1, "circle radius").range(Range::Positive))
            .with(
                ParamSpec::number("period", "s", 5.0, "time of one revolution")
                    .range(Range::Positive),
            );
    }
    t
}

/// The setup `params` describe for `controller`.
pub fn setup_of(
    scenario: &HyrisoScenario,
    controller: &str,
    params: &ParamSet,
) -> Result<HyrisoSetup, ScenarioError> {
    let name = scenario.info.name;
    let law = match controller {
        "hyriso-adaptive" => PassivityLaw::Adaptive,
        "hyriso-robust" => PassivityLaw::Robust,
        _ => {
            return Err(ScenarioError::Controller {
                controller: controller.into(),
                known: CONTROLLERS.join(", "),
            })
        }
    };
    let mut s = scenario.spec_setup(law);
    let p = &mut s.params;
    p.lambda = param(name, params.number("lambda"))?;
    p.ks = param(name, params.array::<6>("ks"))?;
    p.gamma = param(name, params.number("gamma"))?;
    p.rho = param(name, params.number("rho"))?;
    p.epsilon = param(name, params.number("epsilon"))?;
    s.damping = SampledDamping::from_name(param(name, params.text("damping"))?)
        .unwrap_or(SampledDamping::Implicit);
    s.duration = param(name, params.number("duration"))?;
    let u = param(name, params.array::<6>("uncertainty"))?;
    s.uncertainty = HyrisoPerturbation {
        mass: u[0],
        inertia: u[1],
        stiffness: u[2],
        damping: u[3],
        joint_actuation: u[4],
        soft_actuation: u[5],
    };
    s.tip_force = param(name, params.array::<2>("tip_force"))?;
    s.obstacles = Vec::new();
    for (i, o) in param(name, params.tuples("obstacles"))?.iter().enumerate() {
        s.obstacles.push(
            PointObstacle::new(Vector2::new(o[0], o[1]), o[2], o[3]).map_err(|e| {
                ScenarioError::Invalid {
                    name,
                    message: format!("obstacles[{}]: {e}", i + 1),
                }
            })?,
        );
    }
    s.subtask = param(name, params.text("subtask"))? == "on";
    s.k_psi_obstacles = param(name, params.number("k_psi_obstacles"))?;
    s.k_psi_joint_limits = param(name, params.number("k_psi_joint_limits"))?;
    s.form = JointLimitForm::from_name(param(name, params.text("form"))?)
        .unwrap_or(JointLimitForm::Product);
    s.joint_limit_max = param(name, params.array::<6>("joint_limit_max"))?;
    s.joint_limit_min = param(name, params.array::<6>("joint_limit_min"))?;
    match &mut s.path {
        PlanarPath::Polyline { segment_s, .. } => {
            *segment_s = param(name, params.number("segment_time"))?;
        }
        PlanarPath::Circle {
            center,
            radius,
            period,
        } => {
            *center = param(name, params.array::<2>("center"))?;
            *radius = param(name, params.number("radius"))?;
            *period = param(name, params.number("period"))?;
        }
    }
    Ok(s)
}

/// A run's metrics (metrics.json).
#[derive(Clone, Debug, Serialize)]
pub struct HyrisoMetrics {
    pub scenario: String,
    pub controller: String,
    pub duration_s: f64,
    pub simulated_s: f64,
    pub completed: bool,
    pub diverged: bool,
    pub abort_reason: Option<String>,
    pub saturated_cycles: usize,
    pub max_abs_torque: Vec<f64>,
    pub torque_limits: Vec<f64>,
    pub rms_error_final_m: f64,
    pub rms_error_early_m: f64,
    pub rms_error_after_2s_m: f64,
    pub max_error_m: f64,
    pub min_obstacle_distance_m: Option<f64>,
    pub min_obstacle_distance_point: Option<String>,
    pub min_obstacle_distance_at_s: Option<f64>,
    pub collision: bool,
    pub joint_limit_violation: bool,
    pub joint_limit_max_excess_rad: f64,
    pub max_q: Vec<f64>,
    pub sliding_norm_final: f64,
    pub max_sliding_norm_late: f64,
    pub ultimate_bound: Option<f64>,
    pub parameter_estimate_norm_max: Option<f64>,
    pub parameter_estimate_norm_initial: f64,
    pub nominal_parameter_distance: f64,
    pub h11_violations: Option<usize>,
    pub h11_cycles: Option<usize>,
}

fn window(run: &HyrisoRun, series: &[f64], from: f64, to: f64) -> Vec<f64> {
    run.t
        .iter()
        .zip(series)
        .filter(|(t, _)| **t >= from && **t <= to)
        .map(|(_, v)| *v)
        .collect()
}

fn rms(v: &[f64]) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt()
}

fn max(v: &[f64]) -> f64 {
    v.iter().copied().fold(f64::NAN, f64::max)
}

/// Metrics of a finished run.
pub fn metrics(name: &str, setup: &HyrisoSetup, run: &HyrisoRun) -> HyrisoMetrics {
    let n = run.t.len();
    let end = setup.duration;
    let lim = run.torque_limits;
    let mut saturated = 0;
    let mut max_tau = [0.0f64; 6];
    let mut max_q = [f64::NEG_INFINITY; 6];
    let mut excess = 0.0f64;
    for k in 0..n {
        let mut clamped = false;
        for i in 0..6 {
            max_tau[i] = max_tau[i].max(run.tau[k][i].abs());
            clamped |= run.tau[k][i].abs() > lim[i] || run.tau[k][i].is_nan();
            let q = run.q[k][i];
            max_q[i] = max_q[i].max(q);
            excess = excess
                .max(q - setup.joint_limit_max[i])
                .max(setup.joint_limit_min[i] - q);
        }
        saturated += usize::from(clamped);
    }
    let (mut best, mut at) = (f64::INFINITY, None);
    for k in 0..n {
        if run.min_distance[k] < best {
            best = run.min_distance[k];
            at = Some(k);
        }
    }
    let measured = !setup.obstacles.is_empty() && at.is_some();
    let collision = measured
        && (0..n).any(|k| {
            let p = run.min_distance[k];
            setup.obstacles.iter().any(|o| p < o.safe_distance)
        });
    let robust = setup.law == PassivityLaw::Robust;
    let violations = run.cross_term.iter().filter(|(c, b)| c > b).count();
    HyrisoMetrics {
        scenario: name.into(),
        controller: setup.law.name().into(),
        duration_s: setup.duration,
        simulated_s: n as f64 * setup.dt,
        completed: run.abort_reason.is_none(),
        diverged: run.abort_reason.is_some(),
        abort_reason: run.abort_reason.clone(),
        saturated_cycles: saturated,
        max_abs_torque: max_tau.to_vec(),
        torque_limits: lim.to_vec(),
        rms_error_final_m: rms(&window(run, &run.error, end - 2.0, end)),
        rms_error_early_m: rms(&window(run, &run.error, 1.0, 3.0)),
        rms_error_after_2s_m: rms(&window(run, &run.error, 2.0, end)),
        max_error_m: max(&window(run, &run.error, 2.0, end)),
        min_obstacle_distance_m: measured.then_some(best),
        min_obstacle_distance_point: at
            .filter(|_| measured)
            .map(|k| control_point_name(run.closest_point[k]).to_string()),
        min_obstacle_distance_at_s: at.filter(|_| measured).map(|k| run.t[k]),
        collision,
        joint_limit_violation: excess > 0.0,
        joint_limit_max_excess_rad: excess.max(0.0),
        max_q: max_q.to_vec(),
        sliding_norm_final: run.sliding.last().copied().unwrap_or(f64::NAN),
        max_sliding_norm_late: max(&window(run, &run.sliding, 5.0, end)),
        ultimate_bound: robust.then_some(run.ultimate_bound),
        parameter_estimate_norm_max: (!robust).then(|| max(&run.estimate_norm)),
        parameter_estimate_norm_initial: 96f64.sqrt(),
        nominal_parameter_distance: run.nominal_distance,
        h11_violations: robust.then_some(violations),
        h11_cycles: robust.then_some(run.cross_term.len()),
    }
}

fn figures(run: &HyrisoRun, m: &HyrisoMetrics, setup: &HyrisoSetup) -> Vec<Figure> {
    let n = run.t.len();
    let series = |f: &dyn Fn(usize) -> f64| (0..n).map(f).collect::<Vec<f64>>();
    let tip = FigurePanel::new("desired (dashed) and actual tip (Fig. 4, 5)", "m")
        .with(FigureSeries::dashed("x_d", series(&|k| run.x_d[k].x)))
        .with(FigureSeries::solid("x", series(&|k| run.x[k].x)))
        .with(FigureSeries::dashed("y_d", series(&|k| run.x_d[k].y)))
        .with(FigureSeries::solid("y", series(&|k| run.x[k].y)));
    let error = FigurePanel::new("tip error and |s|", "m")
        .with(FigureSeries::solid("|X_d - X|", run.error.clone()))
        .with(FigureSeries::dashed(
            "|s| / 1000",
            series(&|k| run.sliding[k] * 1e-3),
        ));
    let mut joints = FigurePanel::new("joints and curvatures, with the measured limits", "rad");
    for (i, name) in HYRISO_COORDINATES.iter().enumerate() {
        joints = joints.with(FigureSeries::solid(*name, series(&|k| run.q[k][i])));
    }
    if setup.joint_limit_max[2] < crate::model::HyrisoParams::nominal().q_limit[2] {
        joints = joints.threshold("theta3 limit", setup.joint_limit_max[2]);
    }
    let mut panels = vec![tip, error, joints];
    if m.min_obstacle_distance_m.is_some() {
        let mut d = FigurePanel::new("closest control point to an obstacle", "m").with(
            FigureSeries::solid("min distance", run.min_distance.clone()),
        );
        if let Some(o) = setup.obstacles.first() {
            d = d
                .threshold("r", o.safe_distance)
                .threshold("R", o.avoid_distance);
        }
        panels.push(d);
    }
    vec![Figure {
        file: "hyriso.png".into(),
        title: format!("{} ({})", m.scenario, m.controller),
        panels,
        panel_height: 240,
    }]
}

fn summary(m: &HyrisoMetrics) -> Vec<String> {
    let status = if m.completed { "completed" } else { "ABORTED" };
    let mut out = vec![format!(
        "{} with {}: {status} after {:.3} s of {:.3} s",
        m.scenario, m.controller, m.simulated_s, m.duration_s
    )];
    if let Some(r) = &m.abort_reason {
        out.push(format!("  abort: {r}"));
    }
    out.push(format!(
        "  tip error: max {:.2} mm after 2 s, rms {:.2} mm over [1, 3] s, {:.2} mm over the last 2 s; |s| final {:.3}",
        m.max_error_m * 1e3,
        m.rms_error_early_m * 1e3,
        m.rms_error_final_m * 1e3,
        m.sliding_norm_final
    ));
    if let Some(d) = m.min_obstacle_distance_m {
        out.push(format!(
            "  closest approach {:.1} mm ({} at {:.2} s){}",
            d * 1e3,
            m.min_obstacle_distance_point.as_deref().unwrap_or("?"),
            m.min_obstacle_distance_at_s.unwrap_or(f64::NAN),
            if m.collision {
                ": COLLISION (inside r)"
            } else {
                ""
            }
        ));
    }
    out.push(format!(
        "  joint limits: {} (max excess {:.3} rad)",
        if m.joint_limit_violation {
            "EXCEEDED"
        } else {
            "kept"
        },
        m.joint_limit_max_excess_rad
    ));
    if let (Some(v), Some(c)) = (m.h11_violations, m.h11_cycles) {
        out.push(format!(
            "  robust: ultimate bound {:.4}, max |s| over [5 s, end] {:.4}; (22) violated in {v} of {c} cycles",
            m.ultimate_bound.unwrap_or(f64::NAN),
            m.max_sliding_norm_late
        ));
    }
    out
}

impl ScenarioDefinition for HyrisoScenario {
    fn info(&self) -> &'static ScenarioInfo {
        // `&self.info` is not `'static` in this signature: the four statics are.
        match self.experiment {
            Experiment::Circle => &CIRCLE.info,
            Experiment::CircleDisturbed => &CIRCLE_DISTURBED.info,
            Experiment::Obstacles => &OBSTACLES.info,
            Experiment::JointLimits => &JOINT_LIMITS.info,
        }
    }

    fn parameters(&self) -> ParamTable {
        table(&self.spec_setup(PassivityLaw::Adaptive), self.experiment)
    }

    fn run(&self, request: &RunRequest) -> Result<ScenarioReport, ScenarioError> {
        super::catalog::check_controller(&self.info, request.controller)?;
        let mut s = setup_of(self, request.controller, request.params)?;
        if let Some(d) = request.config.duration {
            s.duration = d;
        }
        s.substeps = request.config.substeps.max(1);
        let run = run_hyriso(&s).map_err(|message| ScenarioError::Invalid {
            name: self.info.name,
            message,
        })?;
        let m = metrics(self.info.name, &s, &run);
        Ok(ScenarioReport {
            scenario: self.info().name,
            controller: m.controller.clone(),
            completed: m.completed,
            summary: summary(&m),
            figures: figures(&run, &m, &s),
            t: run.t.clone(),
            primary: run.error.clone(),
            metrics: Box::new(m),
        })
    }
}
