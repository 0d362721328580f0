//! `soltanpour2009-circle`: the circle experiment of Soltanpour & Shafiei (2009) (spec §3.1,
//! Sims 1–3) with any of the four backstepping laws: radius 0.5 m about (0.95, 0.95), one
//! counter-clockwise revolution in 5 s from angle 0 (chosen), start at rest with the end
//! effector at (1, 1), the true elbow2 under T_d = [50, 10] sin(t) N m, the controller's
//! model 0.9 × the true one (kinematics and dynamics).

use super::catalog::{
    param, MetricSpec, RunRequest, ScenarioDefinition, ScenarioInfo, ScenarioReport, SeriesSpec,
};
use super::definition::ScenarioError;
use super::figure::{Figure, FigurePanel, FigureSeries};
use super::params::{ParamSet, ParamSpec, ParamTable, Range};
use super::soltanpour2009_run::{planar_ik, run_circle, CircleRun, CircleSetup};
use crate::control::soltanpour2009::{BacksteppingParams, Law};
use crate::model::{elbow2, JVec, RobotModel};
use nalgebra::Vector2;
use serde::Serialize;

/// The controllers of the scenario (the default first: the task-space law (28)).
pub const CONTROLLERS: [&str; 4] = [
    "backstepping-task",
    "backstepping-joint",
    "backstepping-task-jhat",
    "backstepping-sensorless",
];

/// Start of the error windows: the metrics skip the first second (the e^{−λt} transient
/// from the 0.45 m initial error).
pub const ERROR_WINDOW_START_S: f64 = 1.0;
/// Start of the torque window, s (the initial step of the reference).
pub const TORQUE_WINDOW_START_S: f64 = 0.5;

pub const METRICS: &[MetricSpec] = &[
    MetricSpec {
        key: "scenario",
        unit: "",
        doc: "scenario name",
    },
    MetricSpec {
        key: "controller",
        unit: "",
        doc: "controller name",
    },
    MetricSpec {
        key: "duration_s",
        unit: "s",
        doc: "simulated time the run was meant to last",
    },
    MetricSpec {
        key: "simulated_s",
        unit: "s",
        doc: "simulated time actually run",
    },
    MetricSpec {
        key: "completed",
        unit: "",
        doc: "the run reached its end",
    },
    MetricSpec {
        key: "diverged",
        unit: "",
        doc: "the run was aborted (state or torque ran away)",
    },
    MetricSpec {
        key: "abort_reason",
        unit: "",
        doc: "why it was aborted, or null",
    },
    MetricSpec {
        key: "torque_limit_hit",
        unit: "",
        doc: "some commanded torque exceeded its limit after 0.5 s",
    },
    MetricSpec {
        key: "torque_limit_hit_at_s",
        unit: "s",
        doc: "when first (after 0.5 s), or null",
    },
    MetricSpec {
        key: "saturated_cycles",
        unit: "",
        doc: "cycles with a joint clamped (whole run)",
    },
    MetricSpec {
        key: "max_abs_torque",
        unit: "N m",
        doc: "largest |commanded torque| per joint over [0.5 s, end]",
    },
    MetricSpec {
        key: "torque_limits",
        unit: "N m",
        doc: "the plant's torque limits",
    },
    MetricSpec {
        key: "max_abs_joint_velocity",
        unit: "rad/s",
        doc: "largest |joint velocity| per joint",
    },
    MetricSpec {
        key: "initial_task_error_m",
        unit: "m",
        doc: "|X_d(0) - X(0)|",
    },
    MetricSpec {
        key: "max_task_error_m",
        unit: "m",
        doc: "max |X_d - X| (true) over [1 s, end]",
    },
    MetricSpec {
        key: "rms_task_error_m",
        unit: "m",
        doc: "RMS of |X_d - X| over [1 s, end]",
    },
    MetricSpec {
        key: "final_task_error_m",
        unit: "m",
        doc: "|X_d - X| at the end",
    },
    MetricSpec {
        key: "max_task_error_last_second_m",
        unit: "m",
        doc: "max |X_d - X| over the last second (the spec's [4, 5] s window)",
    },
    MetricSpec {
        key: "computed_vs_true_error_max_m",
        unit: "m",
        doc: "max |e_true - e_computed| ((31)) over [1 s, end]",
    },
    MetricSpec {
        key: "eta_bound_joint_rad_s2",
        unit: "rad/s^2",
        doc: "sup |eta| (9) along the desired circle: suggested alpha of the joint law (unit_vector)",
    },
    MetricSpec {
        key: "eta_bound_task_m_s2",
        unit: "m/s^2",
        doc: "sup |J eta| along the desired circle: suggested alpha of the task laws (exact kinematics)",
    },
    MetricSpec {
        key: "robust",
        unit: "",
        doc: "reading of the robust term (22)",
    },
    MetricSpec {
        key: "alpha",
        unit: "",
        doc: "alpha (m/s^2 or rad/s^2 for unit_vector, 1/s for linear)",
    },
    MetricSpec {
        key: "beta",
        unit: "1/s^2",
        doc: "beta of (30)",
    },
    MetricSpec {
        key: "model_scale",
        unit: "1",
        doc: "the estimate's dynamic factor",
    },
    MetricSpec {
        key: "kinematic_scale",
        unit: "1",
        doc: "the estimate's kinematic factor",
    },
];

/// A run's metrics (metrics.json).
#[derive(Clone, Debug, Serialize)]
pub struct CircleMetrics {
    pub scenario: String,
    pub controller: String,
    pub duration_s: f64,
    pub simulated_s: f64,
    pub completed: bool,
    pub diverged: bool,
    pub abort_reason: Option<String>,
    pub torque_limit_hit: bool,
    pub torque_limit_hit_at_s: Option<f64>,
    pub saturated_cycles: usize,
    pub max_abs_torque: Vec<f64>,
    pub torque_limits: Vec<f64>,
    pub max_abs_joint_velocity: Vec<f64>,
    pub initial_task_error_m: f64,
    pub max_task_error_m: f64,
    pub rms_task_error_m: f64,
    pub final_task_error_m: f64,
    pub max_task_error_last_second_m: f64,
    pub computed_vs_true_error_max_m: f64,
    pub eta_bound_joint_rad_s2: f64,
    pub eta_bound_task_m_s2: f64,
    pub robust: String,
    pub alpha: f64,
    pub beta: f64,
    pub model_scale: f64,
    pub kinematic_scale: f64,
}

pub struct CircleScenario;

pub static CIRCLE: CircleScenario = CircleScenario;

static INFO: ScenarioInfo = ScenarioInfo {
    name: "soltanpour2009-circle",
    description: "Soltanpour & Shafiei 2009 Sims 1-3: the elbow arm tracks a 0.5 m circle with \
                  robust backstepping on a 0.9-scaled model (kinematics and dynamics) under \
                  T_d = [50, 10] sin(t) N m",
    robot: "elbow2",
    controllers: &CONTROLLERS,
    primary: SeriesSpec {
        key: "task_error",
        label: "|X_d - X|",
        unit: "m",
    },
    metrics: METRICS,
};

fn table() -> ParamTable {
    let p = BacksteppingParams::default();
    let s = CircleSetup::paper(Law::Task);
    ParamTable::new(2)
        .with(ParamSpec::choice(
            "robust",
            &["unit_vector", "linear"],
            "unit_vector",
            "reading of the lost robust term (22): R2 unit vector or R1 linear",
        ))
        .with(
            ParamSpec::number(
                "alpha",
                "m/s^2",
                p.alpha,
                "robust gain alpha (1/s for linear)",
            )
            .range(Range::Between(0.0, 1e4)),
        )
        .with(
            ParamSpec::number(
                "beta",
                "1/s^2",
                p.beta,
                "beta of (30) on the computed position error",
            )
            .range(Range::Between(0.0, 1e4)),
        )
        .with(
            ParamSpec::number(
                "lambda",
                "1/s",
                p.lambda,
                "lambda of the virtual control (13)",
            )
            .range(Range::Positive),
        )
        .with(ParamSpec::number("k", "1/s", p.k, "k of the z feedback").range(Range::NonNegative))
        .with(
            ParamSpec::number(
                "phi",
                "m/s",
                p.phi,
                "boundary layer of the unit vector (0 = none)",
            )
            .range(Range::Between(0.0, 10.0)),
        )
        .with(
            ParamSpec::number(
                "model_scale",
                "1",
                p.model_scale,
                "the estimate's dynamic factor",
            )
            .range(Range::Between(0.5, 2.0)),
        )
        .with(
            ParamSpec::number(
                "kinematic_scale",
                "1",
                p.model_scale,
                "the estimate's kinematic factor (not set: = model_scale; 1 = exact kinematics)",
            )
            .range(Range::Between(0.5, 2.0)),
        )
        .with(
            ParamSpec::number(
                "singular_damping",
                "m",
                p.singular_damping,
                "sigma_eps of the task laws' damped inverse of J_hat (0 = plain inverse)",
            )
            .range(Range::Between(0.0, 1.0)),
        )
        .with(ParamSpec::choice(
            "initial_error",
            &["estimated", "measured"],
            "estimated",
            "X_hat(0) of (30): FK of the estimate, or one measurement",
        ))
        .with(ParamSpec::number("radius", "m", s.radius, "circle radius").range(Range::Positive))
        .with(ParamSpec::vector(
            "center",
            "m",
            &s.center,
            "circle centre (x, y)",
        ))
        .with(
            ParamSpec::number("period", "s", s.period, "time of one revolution")
                .range(Range::Positive),
        )
        .with(
            ParamSpec::number("duration", "s", s.duration, "simulated time")
                .range(Range::Between(0.01, 600.0)),
        )
        .with(ParamSpec::vector(
            "disturbance",
            "N m",
            &s.disturbance,
            "amplitudes of T_d = a sin(w t) (plant only)",
        ))
        .with(
            ParamSpec::number(
                "disturbance_omega",
                "rad/s",
                s.disturbance_omega,
                "angular frequency w of T_d",
            )
            .range(Range::NonNegative),
        )
        .with(ParamSpec::flag(
            "start_on_circle",
            false,
            "start at rest at X_d(0) (no initial error) instead of (1, 1)",
        ))
}

/// The setup `params` describe for `controller`.
pub fn circle_setup(controller: &str, params: &ParamSet) -> Result<CircleSetup, ScenarioError> {
    let name = INFO.name;
    let law = Law::from_name(controller).ok_or_else(|| ScenarioError::Controller {
        controller: controller.to_string(),
        known: CONTROLLERS.join(", "),
    })?;
    let mut s = CircleSetup::paper(law);
    let p = &mut s.params;
    p.robust = param(name, params.text("robust"))?.to_string();
    p.alpha = param(name, params.number("alpha"))?;
    p.beta = param(name, params.number("beta"))?;
    p.lambda = param(name, params.number("lambda"))?;
    p.k = param(name, params.number("k"))?;
    p.phi = param(name, params.number("phi"))?;
    p.model_scale = param(name, params.number("model_scale"))?;
    p.kinematic_scale = if params.is_set("kinematic_scale") {
        Some(param(name, params.number("kinematic_scale"))?)
    } else {
        None
    };
    p.initial_error = param(name, params.text("initial_error"))?.to_string();
    p.singular_damping = param(name, params.number("singular_damping"))?;
    s.radius = param(name, params.number("radius"))?;
    s.center = param(name, params.array::<2>("center"))?;
    s.period = param(name, params.number("period"))?;
    s.duration = param(name, params.number("duration"))?;
    s.disturbance = param(name, params.array::<2>("disturbance"))?;
    s.disturbance_omega = param(name, params.number("disturbance_omega"))?;
    if param(name, params.flag("start_on_circle"))? {
        let plant = elbow2();
        let (x0, _, _) = s.circle(0.0);
        let q = planar_ik(&plant, &x0, JVec::from(s.q0));
        let reached = plant.fk(&q).translation.vector;
        let residual = (Vector2::new(reached.x, reached.y) - x0).norm();
        if !(0.0..1e-9).contains(&residual) {
            return Err(ScenarioError::StartUnreachable { name, residual });
        }
        s.q0 = [q[0], q[1]];
    }
    Ok(s)
}

/// Metrics of a finished run.
pub fn metrics(setup: &CircleSetup, run: &CircleRun) -> CircleMetrics {
    let n = run.t.len();
    let lim = run.torque_limits;
    let (mut saturated, mut hit_at) = (0, None);
    let (mut max_tau, mut max_qd) = ([0.0f64; 2], [0.0f64; 2]);
    for k in 0..n {
        let late = run.t[k] >= TORQUE_WINDOW_START_S;
        let mut clamped = false;
        for i in 0..2 {
            let a = run.tau[k][i].abs();
            max_qd[i] = max_qd[i].max(run.qd[k][i].abs());
            if late {
                max_tau[i] = max_tau[i].max(a);
            }
            if !(a >= 0.0 && a <= lim[i]) {
                clamped = true;
            }
        }
        if clamped {
            saturated += 1;
            if late {
                hit_at.get_or_insert(run.t[k]);
            }
        }
    }
    let window: Vec<usize> = (0..n)
        .filter(|&k| run.t[k] >= ERROR_WINDOW_START_S)
        .collect();
    let last: Vec<usize> = (0..n)
        .filter(|&k| run.t[k] >= setup.duration - 1.0)
        .collect();
    let max_of = |ks: &[usize], s: &[f64]| ks.iter().map(|&k| s[k]).fold(f64::NAN, f64::max);
    let rms = if window.is_empty() {
        f64::NAN
    } else {
        (window
            .iter()
            .map(|&k| run.task_error[k].powi(2))
            .sum::<f64>()
            / window.len() as f64)
            .sqrt()
    };
    let dt = if n > 1 { run.t[1] - run.t[0] } else { setup.dt };
    CircleMetrics {
        scenario: INFO.name.into(),
        controller: setup.law.name().into(),
        duration_s: setup.duration,
        simulated_s: n as f64 * dt,
        completed: run.abort_reason.is_none(),
        diverged: run.abort_reason.is_some(),
        abort_reason: run.abort_reason.clone(),
        torque_limit_hit: hit_at.is_some(),
        torque_limit_hit_at_s: hit_at,
        saturated_cycles: saturated,
        max_abs_torque: max_tau.to_vec(),
        torque_limits: lim.to_vec(),
        max_abs_joint_velocity: max_qd.to_vec(),
        initial_task_error_m: run.task_error.first().copied().unwrap_or(f64::NAN),
        max_task_error_m: max_of(&window, &run.task_error),
        rms_task_error_m: rms,
        final_task_error_m: run.task_error.last().copied().unwrap_or(f64::NAN),
        max_task_error_last_second_m: max_of(&last, &run.task_error),
        computed_vs_true_error_max_m: max_of(&window, &run.error_difference),
        eta_bound_joint_rad_s2: run.eta.as_ref().map_or(f64::NAN, |e| e.joint.bound),
        eta_bound_task_m_s2: run.eta.as_ref().map_or(f64::NAN, |e| e.task.bound),
        robust: setup.params.robust.clone(),
        alpha: setup.params.alpha,
        beta: setup.params.beta,
        model_scale: setup.params.model_scale,
        kinematic_scale: setup.params.kinematic_scale(),
    }
}

fn figures(run: &CircleRun, m: &CircleMetrics) -> Vec<Figure> {
    let n = run.t.len();
    let series = |f: &dyn Fn(usize) -> f64| (0..n).map(f).collect::<Vec<f64>>();
    let circle = FigurePanel::new("desired (dashed) and actual end effector (Figs. 2, 4)", "m")
        .with(FigureSeries::dashed("x_d", series(&|k| run.x_d[k].x)))
        .with(FigureSeries::solid("x", series(&|k| run.x[k].x)))
        .with(FigureSeries::dashed("y_d", series(&|k| run.x_d[k].y)))
        .with(FigureSeries::solid("y", series(&|k| run.x[k].y)));
    let error = FigurePanel::new("task error norm (Figs. 3, 5, 7)", "m")
        .with(FigureSeries::solid(
            "|X_d - X| (true)",
            run.task_error.clone(),
        ))
        .with(FigureSeries::dashed("computed", run.computed_error.clone()));
    let torques = FigurePanel::new("joint torques (Fig. 6)", "N m")
        .with(FigureSeries::solid("tau1", series(&|k| run.tau[k][0])))
        .with(FigureSeries::solid("tau2", series(&|k| run.tau[k][1])))
        .threshold("paper: 40 N m", 40.0);
    vec![Figure {
        file: "soltanpour2009.png".into(),
        title: format!("{} ({})", m.scenario, m.controller),
        panels: vec![circle, error, torques],
        panel_height: 260,
    }]
}

fn summary(m: &CircleMetrics) -> Vec<String> {
    let status = if m.completed { "completed" } else { "ABORTED" };
    let mut out = vec![format!(
        "{} with {} ({} alpha {} beta {}, model x{}, kinematics x{}): {status} after {:.3} s of {:.3} s",
        m.scenario, m.controller, m.robust, m.alpha, m.beta, m.model_scale, m.kinematic_scale,
        m.simulated_s, m.duration_s
    )];
    if let Some(reason) = &m.abort_reason {
        out.push(format!("  abort: {reason}"));
    }
    out.push(format!(
        "  task error: initial {:.4} m; over [1 s, end] max {:.4} m, rms {:.4} m; last second max \
         {:.4} m; final {:.4} m",
        m.initial_task_error_m,
        m.max_task_error_m,
        m.rms_task_error_m,
        m.max_task_error_last_second_m,
        m.final_task_error_m
    ));
    out.push(format!(
        "  computed vs true error max {:.4} m; max |tau| after 0.5 s {:.1?} N m (paper: under 40 N m)",
        m.computed_vs_true_error_max_m, m.max_abs_torque
    ));
    out.push(format!(
        "  lumped uncertainty along the circle: sup |eta| {:.2} rad/s^2, sup |J eta| {:.2} m/s^2 \
         (suggested alpha, unit_vector)",
        m.eta_bound_joint_rad_s2, m.eta_bound_task_m_s2
    ));
    out
}

/// The report of a run.
pub fn report_of_run(setup: &CircleSetup, run: &CircleRun) -> ScenarioReport {
    let m = metrics(setup, run);
    ScenarioReport {
        scenario: INFO.name,
        controller: m.controller.clone(),
        completed: m.completed,
        summary: summary(&m),
        figures: figures(run, &m),
        t: run.t.clone(),
        primary: run.task_error.clone(),
        metrics: Box::new(m),
    }
}

impl ScenarioDefinition for CircleScenario {
    fn info(&self) -> &'static ScenarioInfo {
        &INFO
    }

    fn parameters(&self) -> ParamTable {
        table()
    }

    fn run(&self, request: &RunRequest) -> Result<ScenarioReport, ScenarioError> {
        super::catalog::check_controller(&INFO, request.controller)?;
        let mut s = circle_setup(request.controller, request.params)?;
        if let Some(d) = request.config.duration {
            s.duration = d;
        }
        s.substeps = request.config.substeps.max(1);
        let run = run_circle(&s).map_err(|e| ScenarioError::Invalid {
            name: INFO.name,
            message: e.to_string(),
        })?;
        Ok(report_of_run(&s, &run))
    }
}
