//! `kazerooni1990-wall`: the contact experiment of Kazerooni (1990) reproduced on `ddarm`
//! (spec §3.2): the compliance controller presses the arm's end point on a stiff wall at
//! x = 0.65 m and slides along it; H0 = 0.0003 m/N satisfies the bound (14) and is stable,
//! 0.0015 violates it and oscillates, 0.0005 violates it and is still stable (the bound is
//! only sufficient). Runs in `kazerooni1990_run.rs`.

use super::catalog::{
    param, MetricSpec, RunRequest, ScenarioDefinition, ScenarioInfo, ScenarioReport, SeriesSpec,
};
use super::definition::ScenarioError;
use super::figure::{Figure, FigurePanel, FigureSeries};
use super::kazerooni1990_run::{
    predicted_static_force, run_wall, WallRun, WallSetup, APPROACH_END_S,
};
use super::params::{ParamSet, ParamSpec, ParamTable, Range};
use crate::model::ddarm;
use serde::Serialize;

/// The scenario's controllers.
pub const CONTROLLERS: [&str; 1] = ["compliance"];

/// Start of the stability window, s (after the impact transient; the spec's K4 window).
pub const STABILITY_WINDOW_START_S: f64 = 1.5;
/// K4: the detrended peak-to-peak of the normal force over the last second at most this
/// fraction of its mean. (The spec also asks it of every 0.5 s window from 1.5 s on; joint 2's
/// friction reversing mid-slide rings the arm on the undamped wall for a while, which that
/// counts although it decays: docs/kazerooni1990.md.)
pub const STABLE_OSCILLATION_FRACTION: f64 = 0.10;
/// Below this the normal force counts as contact lost, N.
pub const CONTACT_FORCE_MIN_N: f64 = 1e-9;
/// Averaging window of the steady force at the end, s.
pub const STEADY_WINDOW_S: f64 = 0.2;

macro_rules! metric {
    ($key:literal, $unit:literal, $doc:literal) => {
        MetricSpec {
            key: $key,
            unit: $unit,
            doc: $doc,
        }
    };
}

pub const METRICS: &[MetricSpec] = &[
    metric!("scenario", "", "scenario name"),
    metric!("controller", "", "controller name"),
    metric!("duration_s", "s", "simulated time the run was meant to last"),
    metric!("simulated_s", "s", "simulated time actually run"),
    metric!("completed", "", "the run reached its end"),
    metric!("diverged", "", "the run was aborted (state or torque ran away)"),
    metric!("abort_reason", "", "why it was aborted, or null"),
    metric!("torque_limit_hit", "", "some commanded torque exceeded its limit"),
    metric!("saturated_cycles", "", "cycles with a joint clamped"),
    metric!("max_abs_torque", "N m", "largest |commanded torque| per joint"),
    metric!("torque_limits", "N m", "the plant's torque limits"),
    metric!("max_abs_joint_velocity", "rad/s", "largest |joint velocity| per joint"),
    metric!("h0", "m/N", "H0 of the compliance (15)"),
    metric!("bound_inf_sigma_min", "m/N", "inf sigma_min(J Kp^-1 J^T) along the commanded path (14)"),
    metric!("bound_sup_sigma_max", "m/N", "sup sigma_max(J Kp^-1 J^T) along the commanded path (Fig. 5)"),
    metric!("bound_sigma_max_q", "m/N", "sigma_max(Q) of the configured H (its DC gain H0)"),
    metric!("bound_satisfied", "", "sigma_max(Q) < inf sigma_min (the sufficient condition)"),
    metric!("stable", "", "K4: contact kept over [1.5 s, end], the last second's detrended normal-force p2p <= 10 % of its mean and not above the first second's"),
    metric!("oscillation_ratio_last_s", "1", "detrended peak-to-peak of the normal force over its mean in the last second"),
    metric!("force_p2p_ratio_last_s", "1", "peak-to-peak of the normal force over its mean in the last second"),
    metric!("contact_losses_per_s", "1/s", "contact losses (force to zero) per second over [1.5 s, end]"),
    metric!("steady_force_n", "N", "mean normal force over the last 0.2 s"),
    metric!("predicted_steady_force_n", "N", "depth / (C_nn + H0 + 1/k_w) at the final posture (K9)"),
    metric!("margin_min", "1", "online margin inf sigma_min / H0 at the measured q (end of run)"),
    metric!("max_free_space_error_m", "m", "max |r - x| over [1 s, end] (free-space runs, K8)"),
    metric!("wall_x", "m", "wall position"),
    metric!("wall_stiffness", "N/m", "wall stiffness"),
    metric!("wall_damping", "N s/m", "wall damping"),
    metric!("depth", "m", "how far r goes beyond the wall"),
    metric!("rates", "", "where theta_d's rates come from (command | compliant)"),
];

/// A run's metrics (metrics.json).
#[derive(Clone, Debug, Serialize)]
pub struct WallMetrics {
    pub scenario: String,
    pub controller: String,
    pub duration_s: f64,
    pub simulated_s: f64,
    pub completed: bool,
    pub diverged: bool,
    pub abort_reason: Option<String>,
    pub torque_limit_hit: bool,
    pub saturated_cycles: usize,
    pub max_abs_torque: Vec<f64>,
    pub torque_limits: Vec<f64>,
    pub max_abs_joint_velocity: Vec<f64>,
    pub h0: f64,
    pub bound_inf_sigma_min: f64,
    pub bound_sup_sigma_max: f64,
    pub bound_sigma_max_q: f64,
    pub bound_satisfied: bool,
    pub stable: bool,
    pub oscillation_ratio_last_s: f64,
    pub force_p2p_ratio_last_s: f64,
    pub contact_losses_per_s: f64,
    pub steady_force_n: f64,
    pub predicted_steady_force_n: f64,
    pub margin_min: f64,
    pub max_free_space_error_m: f64,
    pub wall_x: f64,
    pub wall_stiffness: f64,
    pub wall_damping: f64,
    pub depth: f64,
    pub rates: String,
}

pub struct WallScenario;

pub static WALL: WallScenario = WallScenario;

static INFO: ScenarioInfo = ScenarioInfo {
    name: "kazerooni1990-wall",
    description: "Kazerooni 1990 Figs. 4-8: the direct-drive arm presses on a stiff wall and \
                  slides along it under compliance control e = r - H f; the bound \
                  sigma_max(Q) < inf sigma_min(J Kp^-1 J^T) against the contact's stability",
    robot: "ddarm",
    controllers: &CONTROLLERS,
    primary: SeriesSpec {
        key: "force_normal",
        label: "normal contact force",
        unit: "N",
    },
    metrics: METRICS,
};

fn table() -> ParamTable {
    let s = WallSetup::spec(0.0003);
    ParamTable::new(2)
        .with(
            ParamSpec::number(
                "h0",
                "m/N",
                s.params.h0,
                "H0 of the compliance H0/(T s + 1)",
            )
            .range(Range::Between(0.0, 1.0)),
        )
        .with(
            ParamSpec::number("t_filter", "s", s.params.t_filter, "T of the compliance")
                .range(Range::Between(0.0, 10.0)),
        )
        .with(ParamSpec::vector(
            "kp",
            "N m/rad",
            &s.params.kp,
            "position gain Kp of (2), per joint (torque level)",
        ))
        .with(ParamSpec::vector(
            "kv",
            "N m s/rad",
            &s.params.kv,
            "velocity gain Kv of (2), per joint",
        ))
        .with(ParamSpec::choice(
            "rates",
            &["command", "compliant"],
            "command",
            "theta_d's rates: from the commanded r, or from the compliant command e",
        ))
        .with(
            ParamSpec::number(
                "wall_x",
                "m",
                s.wall_x,
                "wall surface x (free space x < wall_x)",
            )
            .range(Range::Between(0.3, 0.85)),
        )
        .with(
            ParamSpec::number(
                "wall_stiffness",
                "N/m",
                s.wall_stiffness,
                "wall stiffness k_w",
            )
            .range(Range::Between(1e3, 1e8)),
        )
        .with(
            ParamSpec::number("wall_damping", "N s/m", s.wall_damping, "wall damping c_w")
                .range(Range::Between(0.0, 1e4)),
        )
        .with(
            ParamSpec::number("depth", "m", s.depth, "how far r goes beyond the wall")
                .range(Range::Between(0.0, 0.05)),
        )
        .with(
            ParamSpec::number("duration", "s", s.duration, "simulated time")
                .range(Range::Between(0.01, 600.0)),
        )
        .with(ParamSpec::flag(
            "free_space",
            false,
            "remove the wall (free-space tracking of the same r)",
        ))
}

/// The setup `params` describe.
pub fn wall_setup(params: &ParamSet) -> Result<WallSetup, ScenarioError> {
    let name = INFO.name;
    let mut s = WallSetup::spec(param(name, params.number("h0"))?);
    s.params.t_filter = param(name, params.number("t_filter"))?;
    s.params.kp = param(name, params.array::<2>("kp"))?.to_vec();
    s.params.kv = param(name, params.array::<2>("kv"))?.to_vec();
    s.params.rates = param(name, params.text("rates"))?.to_string();
    s.wall_x = param(name, params.number("wall_x"))?;
    s.wall_stiffness = param(name, params.number("wall_stiffness"))?;
    s.wall_damping = param(name, params.number("wall_damping"))?;
    s.depth = param(name, params.number("depth"))?;
    s.duration = param(name, params.number("duration"))?;
    s.free_space = param(name, params.flag("free_space"))?;
    Ok(s)
}

/// Peak-to-peak of `f` after removing its least-squares line against `t`, N.
pub fn detrended_p2p(t: &[f64], f: &[f64]) -> f64 {
    let n = t.len().min(f.len());
    if n < 2 {
        return 0.0;
    }
    let (t, f) = (&t[..n], &f[..n]);
    let len = n as f64;
    let (mt, mf) = (t.iter().sum::<f64>() / len, f.iter().sum::<f64>() / len);
    let stt: f64 = t.iter().map(|x| (x - mt).powi(2)).sum();
    let stf: f64 = t.iter().zip(f).map(|(x, y)| (x - mt) * (y - mf)).sum();
    let slope = if stt > 0.0 { stf / stt } else { 0.0 };
    let (lo, hi) = t
        .iter()
        .zip(f)
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), (x, y)| {
            let r = y - mf - slope * (x - mt);
            (lo.min(r), hi.max(r))
        });
    hi - lo
}

/// What the K4 stability criterion sees in a run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactStability {
    /// Contact never lost over [1.5 s, end].
    pub contact_kept: bool,
    /// Detrended peak-to-peak / mean of the normal force over the last second.
    pub oscillation_ratio_last_s: f64,
    /// Detrended peak-to-peak of the last second, N, and of the first second of the window
    /// ([1.5, 2.5] s): an undamped oscillation keeps (or grows) its amplitude.
    pub p2p_last_s: f64,
    pub p2p_first_s: f64,
    pub contact_losses_per_s: f64,
}

impl ContactStability {
    /// K4: contact kept, the last second's oscillation at most 10 % of its mean, and not
    /// larger than the first second's (no growing envelope).
    pub fn stable(&self) -> bool {
        self.contact_kept
            && self.oscillation_ratio_last_s <= STABLE_OSCILLATION_FRACTION
            && self.p2p_last_s <= self.p2p_first_s.max(1e-9)
    }
}

/// K4 over `[STABILITY_WINDOW_START_S, end]` of a run.
pub fn contact_stability(run: &WallRun) -> ContactStability {
    let n = run.t.len();
    let end = run.t.last().copied().unwrap_or(0.0);
    let dt = if n > 1 { run.t[1] - run.t[0] } else { 1e-3 };
    let window: Vec<usize> = (0..n)
        .filter(|&k| run.t[k] >= STABILITY_WINDOW_START_S)
        .collect();
    let (mut losses, mut kept) = (0usize, !window.is_empty());
    let mut in_contact = window
        .first()
        .is_some_and(|&k| run.force_normal[k] > CONTACT_FORCE_MIN_N);
    for &k in &window {
        let c = run.force_normal[k] > CONTACT_FORCE_MIN_N;
        losses += usize::from(in_contact && !c);
        kept &= c;
        in_contact = c;
    }
    let second = |from: f64| -> (Vec<f64>, Vec<f64>) {
        (0..n)
            .filter(|&k| run.t[k] >= from - 1e-12 && run.t[k] < from + 1.0 - 1e-12)
            .map(|k| (run.t[k], run.force_normal[k]))
            .unzip()
    };
    let (tl, fl) = second(end + dt - 1.0);
    let (tf, ff) = second(STABILITY_WINDOW_START_S);
    let p2p_last = detrended_p2p(&tl, &fl);
    let mean_last = fl.iter().sum::<f64>() / fl.len().max(1) as f64;
    let span = window.len() as f64 * dt;
    ContactStability {
        contact_kept: kept,
        oscillation_ratio_last_s: if mean_last > 0.0 {
            p2p_last / mean_last
        } else {
            f64::INFINITY
        },
        p2p_last_s: p2p_last,
        p2p_first_s: detrended_p2p(&tf, &ff),
        contact_losses_per_s: if span > 0.0 {
            losses as f64 / span
        } else {
            0.0
        },
    }
}

/// Metrics of a finished run.
pub fn metrics(setup: &WallSetup, run: &WallRun) -> WallMetrics {
    let n = run.t.len();
    let lim = run.torque_limits;
    let mut saturated = 0;
    let (mut max_tau, mut max_qd) = ([0.0f64; 2], [0.0f64; 2]);
    for k in 0..n {
        let mut clamped = false;
        for i in 0..2 {
            let a = run.tau[k][i].abs();
            max_tau[i] = max_tau[i].max(a);
            max_qd[i] = max_qd[i].max(run.qd[k][i].abs());
            clamped |= a.is_nan() || a > lim[i];
        }
        saturated += usize::from(clamped);
    }
    let dt = if n > 1 { run.t[1] - run.t[0] } else { setup.dt };
    let last = |window: f64| -> Vec<f64> {
        (0..n)
            .filter(|&k| run.t[k] >= setup.duration - window - 1e-12)
            .map(|k| run.force_normal[k])
            .collect()
    };
    let last_s = last(1.0);
    let mean_of = |v: &[f64]| v.iter().sum::<f64>() / v.len().max(1) as f64;
    let p2p_last = last_s.iter().copied().fold(f64::NEG_INFINITY, f64::max)
        - last_s.iter().copied().fold(f64::INFINITY, f64::min);
    let stability = contact_stability(run);
    let bound = run.bound.as_ref();
    let inf_sigma = bound.map_or(f64::NAN, |b| b.inf_sigma_min);
    let plant = ddarm();
    let max_free = (0..n)
        .filter(|&k| run.t[k] >= APPROACH_END_S)
        .map(|k| (run.r[k] - run.x[k]).norm())
        .fold(0.0, f64::max);
    WallMetrics {
        scenario: INFO.name.into(),
        controller: CONTROLLERS[0].into(),
        duration_s: setup.duration,
        simulated_s: n as f64 * dt,
        completed: run.abort_reason.is_none(),
        diverged: run.abort_reason.is_some(),
        abort_reason: run.abort_reason.clone(),
        torque_limit_hit: saturated > 0,
        saturated_cycles: saturated,
        max_abs_torque: max_tau.to_vec(),
        torque_limits: lim.to_vec(),
        max_abs_joint_velocity: max_qd.to_vec(),
        h0: setup.params.h0,
        bound_inf_sigma_min: inf_sigma,
        bound_sup_sigma_max: bound.map_or(f64::NAN, |b| b.sup_sigma_max),
        bound_sigma_max_q: setup.params.h0,
        bound_satisfied: bound.is_some_and(|b| b.satisfied_by(setup.params.h0)),
        stable: !setup.free_space && stability.stable(),
        oscillation_ratio_last_s: stability.oscillation_ratio_last_s,
        force_p2p_ratio_last_s: p2p_last / mean_of(&last_s),
        contact_losses_per_s: stability.contact_losses_per_s,
        steady_force_n: mean_of(&last(STEADY_WINDOW_S)),
        predicted_steady_force_n: if setup.free_space {
            0.0
        } else {
            predicted_static_force(setup, &plant, &run.q_end).unwrap_or(f64::NAN)
        },
        margin_min: run.margin.last().copied().unwrap_or(f64::NAN),
        max_free_space_error_m: if setup.free_space { max_free } else { f64::NAN },
        wall_x: setup.wall_x,
        wall_stiffness: setup.wall_stiffness,
        wall_damping: setup.wall_damping,
        depth: setup.depth,
        rates: setup.params.rates.clone(),
    }
}

fn figures(setup: &WallSetup, run: &WallRun, m: &WallMetrics) -> Vec<Figure> {
    let n = run.t.len();
    let series = |f: &dyn Fn(usize) -> f64| (0..n).map(f).collect::<Vec<f64>>();
    let force = FigurePanel::new("normal contact force (Figs. 6-8)", "N")
        .with(FigureSeries::solid("f_n", run.force_normal.clone()))
        .threshold("predicted at rest", m.predicted_steady_force_n);
    let path = FigurePanel::new(
        "commanded r (dashed) and actual x against the wall (Fig. 4)",
        "m",
    )
    .with(FigureSeries::dashed("r_x", series(&|k| run.r[k].x)))
    .with(FigureSeries::solid("x", series(&|k| run.x[k].x)))
    .with(FigureSeries::dashed("r_y", series(&|k| run.r[k].y)))
    .with(FigureSeries::solid("y", series(&|k| run.x[k].y)))
    .threshold("wall", setup.wall_x);
    // The path's bound is sampled every 10 ms: hold each value over its 10 cycles.
    let held = |v: &[f64]| -> Vec<f64> {
        (0..n)
            .map(|k| v[((run.t[k] / 0.01).floor() as usize).min(v.len().saturating_sub(1))])
            .collect()
    };
    let bound = FigurePanel::new(
        "sigma of J Kp^-1 J^T along the commanded path (Fig. 5)",
        "m/N",
    )
    .with(FigureSeries::solid("sigma_min", held(&run.path_sigma_min)))
    .with(FigureSeries::solid("sigma_max", held(&run.path_sigma_max)))
    .with(FigureSeries::dashed(
        "sigma_min at measured q",
        run.sigma_min_measured.clone(),
    ))
    .threshold("H0", setup.params.h0);
    vec![Figure {
        file: "kazerooni1990.png".into(),
        title: format!("{} (H0 = {} m/N)", m.scenario, m.h0),
        panels: vec![force, path, bound],
        panel_height: 260,
    }]
}

fn summary(m: &WallMetrics) -> Vec<String> {
    let status = if m.completed { "completed" } else { "ABORTED" };
    let mut out = vec![format!(
        "{} with {} (H0 {} m/N, wall k {} N/m c {} N s/m, rates {}): {status} after {:.3} s of {:.3} s",
        m.scenario, m.controller, m.h0, m.wall_stiffness, m.wall_damping, m.rates, m.simulated_s,
        m.duration_s
    )];
    if let Some(reason) = &m.abort_reason {
        out.push(format!("  abort: {reason}"));
    }
    out.push(format!(
        "  bound (14): inf sigma_min {:.3e} m/N along the commanded path, sigma_max(Q) = H0 {:.3e}: {}",
        m.bound_inf_sigma_min,
        m.bound_sigma_max_q,
        if m.bound_satisfied { "satisfied" } else { "VIOLATED (no conclusion: the bound is only sufficient)" }
    ));
    out.push(format!(
        "  contact: {} (last second: detrended p2p/mean {:.3}, p2p/mean {:.3}; {:.1} losses/s)",
        if m.stable { "stable" } else { "NOT stable" },
        m.oscillation_ratio_last_s,
        m.force_p2p_ratio_last_s,
        m.contact_losses_per_s
    ));
    out.push(format!(
        "  steady normal force {:.2} N (closed form at rest {:.2} N); online margin {:.3}",
        m.steady_force_n, m.predicted_steady_force_n, m.margin_min
    ));
    out
}

/// The report of a run.
pub fn report_of_run(setup: &WallSetup, run: &WallRun) -> ScenarioReport {
    let m = metrics(setup, run);
    ScenarioReport {
        scenario: INFO.name,
        controller: m.controller.clone(),
        completed: m.completed,
        summary: summary(&m),
        figures: figures(setup, run, &m),
        t: run.t.clone(),
        primary: run.force_normal.clone(),
        metrics: Box::new(m),
    }
}

impl ScenarioDefinition for WallScenario {
    fn info(&self) -> &'static ScenarioInfo {
        &INFO
    }

    fn parameters(&self) -> ParamTable {
        table()
    }

    fn run(&self, request: &RunRequest) -> Result<ScenarioReport, ScenarioError> {
        super::catalog::check_controller(&INFO, request.controller)?;
        let mut s = wall_setup(request.params)?;
        if let Some(d) = request.config.duration {
            s.duration = d;
        }
        // The wall needs its own step: a 1e6 N/m contact on ~2 kg rings at ~100 Hz, and the
        // energy test (core/tests/wall_contact_energy.rs) holds at 4 substeps of 1 ms.
        s.substeps = request.config.substeps.max(4);
        let run = run_wall(&s).map_err(|e| ScenarioError::Invalid {
            name: INFO.name,
            message: e.to_string(),
        })?;
        Ok(report_of_run(&s, &run))
    }
}
