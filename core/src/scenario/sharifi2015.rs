//! The Sharifi, Talebi & Doustmohammadi (2015) experiments as catalogue scenarios (the spec's
//! SH1-SH3; the paper gives no values, every default is the spec's chosen one):
//! - `sharifi2015-rest`: rest at qn under a constant patient wrench for 2 s;
//! - `sharifi2015-exercise`: the `tan2004-interior-wrist` task path (into the double singular
//!   configuration and out) as the rest trajectory's path, with the same wrench;
//! - `sharifi2015-noise`: the rest scenario with bounded force-sensor noise (±0.5 N).

use super::catalog::{
    param, MetricSpec, RunRequest, ScenarioDefinition, ScenarioInfo, ScenarioReport, SeriesSpec,
};
use super::definition::{scenario, ScenarioError};
use super::figure::{Figure, FigurePanel, FigureSeries};
use super::params::{ParamSet, ParamSpec, ParamTable, Range};
use super::sharifi2015_run::{run_sharifi2015, Sharifi2015Run, Sharifi2015Setup};
use crate::control::sharifi2015::Sharifi2015Params;
use crate::control::Region;
use crate::model::{puma560, JVec, RobotModel, PUMA560_DEFAULT_POSE};
use nalgebra::Vector6;
use serde::Serialize;

/// The controller of these scenarios.
pub const CONTROLLERS: [&str; 1] = ["sharifi2015"];

/// Keys of [`Sharifi2015Metrics`], in field order.
pub const METRICS: &[MetricSpec] = &[
    MetricSpec { key: "scenario", unit: "", doc: "scenario name" },
    MetricSpec { key: "controller", unit: "", doc: "controller name" },
    MetricSpec { key: "duration_s", unit: "s", doc: "simulated time the run was meant to last" },
    MetricSpec { key: "simulated_s", unit: "s", doc: "simulated time actually run" },
    MetricSpec { key: "completed", unit: "", doc: "the run reached its end" },
    MetricSpec { key: "diverged", unit: "", doc: "the run was aborted (state or torque ran away)" },
    MetricSpec { key: "abort_reason", unit: "", doc: "why it was aborted, or null" },
    MetricSpec { key: "torque_limit_hit", unit: "", doc: "some commanded torque exceeded its limit" },
    MetricSpec { key: "torque_limit_hit_at_s", unit: "s", doc: "when first, or null" },
    MetricSpec { key: "saturated_cycles", unit: "", doc: "cycles with at least one joint clamped" },
    MetricSpec { key: "max_abs_torque", unit: "N m", doc: "largest |commanded torque| per joint" },
    MetricSpec { key: "torque_limits", unit: "N m", doc: "the plant's torque limits" },
    MetricSpec { key: "max_abs_joint_velocity", unit: "rad/s", doc: "largest |joint velocity| per joint" },
    MetricSpec { key: "deflection_rad", unit: "rad", doc: "final q - q_d per joint" },
    MetricSpec { key: "predicted_deflection_rad", unit: "rad", doc: "G_d^-1 J^T w at the final state" },
    MetricSpec { key: "impedance_error_rms", unit: "N m", doc: "RMS of |w| (7) over the second half" },
    MetricSpec { key: "impedance_error_max", unit: "N m", doc: "max of |w| (7) over the second half" },
    MetricSpec { key: "impedance_error_bound", unit: "N m", doc: "k_d |M_d| of Theorem 1 for the configured noise" },
    MetricSpec { key: "overshoot", unit: "1", doc: "per joint: peak deflection beyond the final one, fraction of it (0 for |final| < 1e-4 rad)" },
    MetricSpec { key: "max_abs_z_bar", unit: "rad/s", doc: "largest |z_bar_i| over the second half" },
    MetricSpec { key: "region_sequence", unit: "", doc: "regions of the rest trajectory, repeats removed" },
    MetricSpec { key: "replans", unit: "", doc: "joint paths planned at joint level" },
];

/// A run's metrics (metrics.json).
#[derive(Clone, Debug, Serialize)]
pub struct Sharifi2015Metrics {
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
    pub deflection_rad: Vec<f64>,
    pub predicted_deflection_rad: Vec<f64>,
    pub impedance_error_rms: f64,
    pub impedance_error_max: f64,
    pub impedance_error_bound: f64,
    pub overshoot: Vec<f64>,
    pub max_abs_z_bar: f64,
    pub region_sequence: Vec<String>,
    pub replans: u64,
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Which {
    Rest,
    Exercise,
    Noise,
}

/// One of the three scenarios.
pub struct Sharifi2015Scenario {
    which: Which,
    info: ScenarioInfo,
}

const PRIMARY: SeriesSpec = SeriesSpec {
    key: "impedance_error",
    label: "|w| (7)",
    unit: "N m",
};

pub static REST: Sharifi2015Scenario = Sharifi2015Scenario {
    which: Which::Rest,
    info: ScenarioInfo {
        name: "sharifi2015-rest",
        description: "Sharifi 2015 SH1: PUMA 560 at rest at qn under a constant patient wrench \
                      (model-free impedance control)",
        robot: "puma560",
        controllers: &CONTROLLERS,
        primary: PRIMARY,
        metrics: METRICS,
    },
};

pub static EXERCISE: Sharifi2015Scenario = Sharifi2015Scenario {
    which: Which::Exercise,
    info: ScenarioInfo {
        name: "sharifi2015-exercise",
        description: "Sharifi 2015 SH2: the tan2004-interior-wrist path as the rest trajectory \
                      (through the double singularity) under the patient wrench",
        robot: "puma560",
        controllers: &CONTROLLERS,
        primary: PRIMARY,
        metrics: METRICS,
    },
};

pub static NOISE: Sharifi2015Scenario = Sharifi2015Scenario {
    which: Which::Noise,
    info: ScenarioInfo {
        name: "sharifi2015-noise",
        description: "Sharifi 2015 SH3: the rest scenario with bounded force-sensor noise \
                      (Theorem 1's k_d bound)",
        robot: "puma560",
        controllers: &CONTROLLERS,
        primary: PRIMARY,
        metrics: METRICS,
    },
};

fn table(which: Which) -> ParamTable {
    let p = Sharifi2015Params::default();
    let (duration, noise) = match which {
        Which::Rest => (2.0, 0.0),
        Which::Exercise => (15.0, 0.0),
        Which::Noise => (2.0, 0.5),
    };
    ParamTable::new(6)
        .with(ParamSpec::vector(
            "patient_wrench",
            "N, N m",
            &[0.0, 0.0, -20.0, 0.0, 0.0, 0.0],
            "wrench the patient applies to the end effector, base frame, constant from t = 0",
        ))
        .with(ParamSpec::number("duration", "s", duration, "simulated time").range(Range::Positive))
        .with(
            ParamSpec::number(
                "noise",
                "N",
                noise,
                "force-sensor noise bound per force component (uniform)",
            )
            .range(Range::NonNegative),
        )
        .with(ParamSpec::number("seed", "", 1.0, "noise seed").range(Range::NonNegative))
        .with(
            ParamSpec::per_joint("md", "kg m^2", &p.md, "desired inertia M_d")
                .range(Range::Positive),
        )
        .with(
            ParamSpec::per_joint(
                "cd",
                "N m s/rad",
                &p.cd,
                "desired damping C_d (>= 2 sqrt(md gd))",
            )
            .range(Range::Positive),
        )
        .with(
            ParamSpec::per_joint("gd", "N m/rad", &p.gd, "desired stiffness G_d")
                .range(Range::Positive),
        )
        .with(
            ParamSpec::per_joint(
                "phi",
                "rad/s",
                &[p.phi[0]; 6],
                "boundary layer of sat(z_bar/phi) (0 = sgn)",
            )
            .range(Range::NonNegative),
        )
        .with(
            ParamSpec::per_joint("k", "N m s/rad", &p.k, "feedback gain K of (23)")
                .range(Range::Positive),
        )
        .with(
            ParamSpec::number("noise_budget", "N m", p.noise_budget, "k_d budgeted in K3")
                .range(Range::NonNegative),
        )
}

fn setup(
    which: Which,
    params: &ParamSet,
    name: &'static str,
) -> Result<Sharifi2015Setup, ScenarioError> {
    let model = puma560();
    let wrench = Vector6::from(param(name, params.array::<6>("patient_wrench"))?);
    let duration = param(name, params.number("duration"))?;
    let mut s = Sharifi2015Setup::rest(
        JVec::from_column_slice(&PUMA560_DEFAULT_POSE),
        wrench,
        duration,
    );
    if which == Which::Exercise {
        let sc = scenario("tan2004-interior-wrist", &model)?;
        s.q0 = sc.q0;
        s.path = Some(sc.path);
        s.tan = sc.params;
    }
    s.noise = param(name, params.number("noise"))?;
    s.seed = param(name, params.number("seed"))? as u64;
    s.params.md = param(name, params.numbers("md"))?.to_vec();
    s.params.cd = param(name, params.numbers("cd"))?.to_vec();
    s.params.gd = param(name, params.numbers("gd"))?.to_vec();
    s.params.phi = param(name, params.numbers("phi"))?.to_vec();
    s.params.k = param(name, params.numbers("k"))?.to_vec();
    s.params.noise_budget = param(name, params.number("noise_budget"))?;
    Ok(s)
}

/// The setup scenario `name` (one of the three) runs with `params`: what a live run
/// configures the plant and the daemon from (`armctl scenario run NAME --live`).
pub fn scenario_setup(name: &str, params: &ParamSet) -> Result<Sharifi2015Setup, ScenarioError> {
    let (which, name) = match name {
        "sharifi2015-rest" => (Which::Rest, REST.info.name),
        "sharifi2015-exercise" => (Which::Exercise, EXERCISE.info.name),
        "sharifi2015-noise" => (Which::Noise, NOISE.info.name),
        _ => {
            return Err(ScenarioError::Invalid {
                name: "sharifi2015",
                message: format!("{name} is not a sharifi2015 scenario"),
            })
        }
    };
    setup(which, params, name)
}

/// The report (metrics, summary, figures, primary series) of a run, offline or rebuilt from
/// a live recording.
pub fn report_of_run(name: &'static str, duration: f64, run: &Sharifi2015Run) -> ScenarioReport {
    let m = metrics(name, duration, run);
    ScenarioReport {
        scenario: name,
        controller: m.controller.clone(),
        completed: m.completed,
        summary: summary(&m),
        figures: figures(run, &m),
        t: run.t.clone(),
        primary: run.w_norm.clone(),
        metrics: Box::new(m),
    }
}

fn region_name(r: Region) -> &'static str {
    match r {
        Region::None => "none",
        Region::Omega0 => "Omega0",
        Region::Omega1 => "Omega1",
        Region::Omega2 => "Omega2",
    }
}

/// Metrics of a finished run.
pub fn metrics(name: &str, duration: f64, run: &Sharifi2015Run) -> Sharifi2015Metrics {
    let lim = puma560().limits().tau_max;
    let n = run.t.len();
    let dt = if n > 1 { run.t[1] - run.t[0] } else { 1e-3 };
    let mut hit_at = None;
    let mut saturated = 0;
    let mut max_tau = [0.0f64; 6];
    let mut max_qd = [0.0f64; 6];
    for k in 0..n {
        let mut clamped = false;
        for i in 0..6 {
            max_tau[i] = max_tau[i].max(run.tau[k][i].abs());
            max_qd[i] = max_qd[i].max(run.qd[k][i].abs());
            let a = run.tau[k][i].abs();
            if !(a >= 0.0 && a <= lim[i]) {
                clamped = true;
            }
        }
        if clamped {
            saturated += 1;
            hit_at.get_or_insert(run.t[k]);
        }
    }
    let half: Vec<usize> = (0..n).filter(|&k| run.t[k] >= 0.5 * duration).collect();
    let rms = if half.is_empty() {
        f64::NAN
    } else {
        (half.iter().map(|&k| run.w_norm[k].powi(2)).sum::<f64>() / half.len() as f64).sqrt()
    };
    let w_max = half.iter().map(|&k| run.w_norm[k]).fold(0.0, f64::max);
    let zbar = half
        .iter()
        .map(|&k| run.z_bar[k].amax())
        .fold(0.0, f64::max);
    let (deflection, overshoot) = if n == 0 {
        (vec![f64::NAN; 6], vec![f64::NAN; 6])
    } else {
        let fin = run.q[n - 1] - run.q_d[n - 1];
        let over = (0..6)
            .map(|i| {
                if fin[i].abs() < 1e-4 {
                    return 0.0;
                }
                let peak = (0..n)
                    .map(|k| (run.q[k][i] - run.q_d[k][i]) * fin[i].signum())
                    .fold(0.0, f64::max);
                ((peak - fin[i].abs()) / fin[i].abs()).max(0.0)
            })
            .collect();
        (fin.as_slice().to_vec(), over)
    };
    let mut seq: Vec<String> = Vec::new();
    for r in &run.region {
        let s = region_name(*r);
        if seq.last().map(String::as_str) != Some(s) {
            seq.push(s.to_string());
        }
    }
    Sharifi2015Metrics {
        scenario: name.to_string(),
        controller: "sharifi2015".into(),
        duration_s: duration,
        simulated_s: n as f64 * dt,
        completed: run.abort_reason.is_none(),
        diverged: run.abort_reason.is_some(),
        abort_reason: run.abort_reason.clone(),
        torque_limit_hit: hit_at.is_some(),
        torque_limit_hit_at_s: hit_at,
        saturated_cycles: saturated,
        max_abs_torque: max_tau.to_vec(),
        torque_limits: lim.as_slice().to_vec(),
        max_abs_joint_velocity: max_qd.to_vec(),
        deflection_rad: deflection,
        predicted_deflection_rad: run.predicted_deflection.as_slice().to_vec(),
        impedance_error_rms: rms,
        impedance_error_max: w_max,
        impedance_error_bound: run.k_d * run.md_norm,
        overshoot,
        max_abs_z_bar: zbar,
        region_sequence: seq,
        replans: run.replans,
    }
}

fn figures(run: &Sharifi2015Run, m: &Sharifi2015Metrics) -> Vec<Figure> {
    let series = |f: &dyn Fn(usize) -> f64| (0..run.t.len()).map(f).collect::<Vec<f64>>();
    let mut deflection = FigurePanel::new("joint deflection q - q_d and its prediction", "rad");
    for i in [1, 2] {
        deflection = deflection
            .with(FigureSeries::solid(
                format!("e{}", i + 1),
                series(&|k| run.q[k][i] - run.q_d[k][i]),
            ))
            .with(FigureSeries::dashed(
                format!("predicted e{}", i + 1),
                vec![m.predicted_deflection_rad[i]; run.t.len()],
            ));
    }
    let w = FigurePanel::new("impedance error |w| (7)", "N m")
        .with(FigureSeries::solid("|w|", run.w_norm.clone()))
        .threshold("k_d |M_d|", m.impedance_error_bound);
    let mut torques = FigurePanel::new("joint torques (the paper's Fig. 5)", "N m");
    for i in 0..6 {
        torques = torques.with(FigureSeries::solid(
            format!("tau{}", i + 1),
            series(&|k| run.tau[k][i]),
        ));
    }
    let regions =
        FigurePanel::new("region of the rest trajectory", "0/1/2").with(FigureSeries::solid(
            "region",
            series(&|k| match run.region[k] {
                Region::Omega1 => 1.0,
                Region::Omega2 => 2.0,
                _ => 0.0,
            }),
        ));
    vec![Figure {
        file: "sharifi2015.png".into(),
        title: format!("{} (sharifi2015)", m.scenario),
        panels: vec![deflection, w, torques, regions],
        panel_height: 260,
    }]
}

fn summary(m: &Sharifi2015Metrics) -> Vec<String> {
    let status = if m.completed { "completed" } else { "ABORTED" };
    let mut out = vec![format!(
        "{} with {}: {status} after {:.3} s of {:.3} s",
        m.scenario, m.controller, m.simulated_s, m.duration_s
    )];
    if let Some(reason) = &m.abort_reason {
        out.push(format!("  abort: {reason}"));
    }
    out.push(format!(
        "  deflection {:.4?} rad, predicted {:.4?} rad",
        m.deflection_rad, m.predicted_deflection_rad
    ));
    out.push(format!(
        "  |w| second half: rms {:.4} N m, max {:.4} N m (bound k_d |M_d| = {:.4} N m)",
        m.impedance_error_rms, m.impedance_error_max, m.impedance_error_bound
    ));
    out.push(format!(
        "  torque limit hit: {} ({} cycles), max |tau| = {:.1?} N m; regions {}",
        m.torque_limit_hit,
        m.saturated_cycles,
        m.max_abs_torque,
        m.region_sequence.join(" -> ")
    ));
    out
}

impl ScenarioDefinition for Sharifi2015Scenario {
    fn info(&self) -> &'static ScenarioInfo {
        match self.which {
            Which::Rest => &REST.info,
            Which::Exercise => &EXERCISE.info,
            Which::Noise => &NOISE.info,
        }
    }

    fn parameters(&self) -> ParamTable {
        table(self.which)
    }

    fn run(&self, request: &RunRequest) -> Result<ScenarioReport, ScenarioError> {
        let info = self.info();
        super::catalog::check_controller(info, request.controller)?;
        let mut s = setup(self.which, request.params, info.name)?;
        if let Some(d) = request.config.duration {
            s.duration = d;
        }
        s.substeps = request.config.substeps.max(1);
        let model = puma560();
        let run = run_sharifi2015(&model, &s).map_err(|e| ScenarioError::Invalid {
            name: info.name,
            message: e.to_string(),
        })?;
        Ok(report_of_run(info.name, s.duration, &run))
    }
}
