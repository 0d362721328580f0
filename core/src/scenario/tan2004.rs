//! The Tan, Xi & Wang (2004) experiments as catalogue scenarios: parameter tables, the
//! scenario built from them, metrics, primary series, figures and summary.
//!
//! Defaults reproduce the historical scenarios bit for bit (`definition.rs` builds them
//! with [`build`] from the defaults, and the tests in `core/tests/tan2004_*.rs` pin their
//! numbers).

use super::catalog::{
    param, MetricSpec, RunRequest, ScenarioDefinition, ScenarioInfo, ScenarioReport, SeriesSpec,
};
use super::definition::{shoulder_height, tool_down, Scenario, ScenarioError, INTERIOR_Q2};
use super::figure::{Figure, FigurePanel, FigureSeries};
use super::params::{ParamSet, ParamSpec, ParamTable, Range};
use super::path::{ScenarioPath, Segment};
use super::runner::{run_scenario, ScenarioController, ScenarioRun, TraceSample};
use super::ScenarioMetrics;
use crate::control::tan2004::params::DampingSource;
use crate::control::tan2004::replanning::dls_inverse_kinematics;
use crate::control::tan2004::{pose_error, Tan2004Params};
use crate::control::{ControlMode, Region};
use crate::model::{puma560, JVec, RobotModel, SerialChain};
use nalgebra::{Isometry3, Translation3};

/// Controllers of the Tan scenarios (`hybrid` first: the default).
pub const CONTROLLERS: [&str; 4] = ScenarioController::NAMES;

/// The controller-parameter keys shared by both scenarios (the live path writes them into the
/// daemon's `[controllers.hybrid]` and `[controllers.joint]` when any is set).
pub const GAIN_KEYS: [&str; 10] = [
    "kp_x",
    "kv_x",
    "kp_q",
    "kv_q",
    "eps",
    "mu",
    "delta",
    "lambda_max",
    "damping",
    "replan_velocity_fraction",
];

/// Keys of [`ScenarioMetrics`], in its field order.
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
        key: "reached_singular",
        unit: "",
        doc: "some |gamma| went below its mu",
    },
    MetricSpec {
        key: "reached_singular_at_s",
        unit: "s",
        doc: "when that first happened, or null",
    },
    MetricSpec {
        key: "time_at_singular_s",
        unit: "s",
        doc: "time with some |gamma| below its mu",
    },
    MetricSpec {
        key: "min_abs_gamma",
        unit: "m, m, 1",
        doc: "smallest |gamma_b|, |gamma_i|, |gamma_w|",
    },
    MetricSpec {
        key: "final_abs_gamma",
        unit: "m, m, 1",
        doc: "final |gamma_b|, |gamma_i|, |gamma_w|",
    },
    MetricSpec {
        key: "torque_limit_hit",
        unit: "",
        doc: "some commanded torque exceeded its limit",
    },
    MetricSpec {
        key: "torque_limit_hit_at_s",
        unit: "s",
        doc: "when first, or null",
    },
    MetricSpec {
        key: "saturated_cycles",
        unit: "",
        doc: "cycles with at least one joint clamped",
    },
    MetricSpec {
        key: "max_abs_torque",
        unit: "N m",
        doc: "largest |commanded torque| per joint, before clamping",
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
        key: "max_position_error_m",
        unit: "m",
        doc: "largest task position error",
    },
    MetricSpec {
        key: "final_position_error_m",
        unit: "m",
        doc: "final task position error",
    },
    MetricSpec {
        key: "rms_position_error_m",
        unit: "m",
        doc: "RMS task position error",
    },
    MetricSpec {
        key: "max_orientation_error_rad",
        unit: "rad",
        doc: "largest orientation error (rotation vector)",
    },
    MetricSpec {
        key: "final_orientation_error_rad",
        unit: "rad",
        doc: "final orientation error",
    },
    MetricSpec {
        key: "final_goal_error_m",
        unit: "m",
        doc: "final distance from the path's end point",
    },
    MetricSpec {
        key: "switches",
        unit: "",
        doc: "changes of the active law (task, DLS, joint)",
    },
    MetricSpec {
        key: "joint_level_switches",
        unit: "",
        doc: "changes of ms2",
    },
    MetricSpec {
        key: "time_in_region_s",
        unit: "s",
        doc: "time in Omega0, Omega1, Omega2",
    },
    MetricSpec {
        key: "final_velocity_reversals",
        unit: "",
        doc: "velocity sign reversals along the path in the last second",
    },
];

const PRIMARY: SeriesSpec = SeriesSpec {
    key: "position_error",
    label: "task position error |p_d - p|",
    unit: "m",
};

/// Which of the two experiments.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Which {
    Boundary,
    InteriorWrist,
}

/// A Tan 2004 scenario in the catalogue.
#[derive(Debug)]
pub struct Tan2004Scenario {
    which: Which,
    info: ScenarioInfo,
}

/// `tan2004-boundary`: paper Fig. 4.
pub static BOUNDARY: Tan2004Scenario = Tan2004Scenario {
    which: Which::Boundary,
    info: ScenarioInfo {
        name: "tan2004-boundary",
        description: "line along x from 0.7 to 0.9 m into the stretched arm (boundary \
                      singularity), paper Fig. 4",
        robot: "puma560",
        controllers: &CONTROLLERS,
        primary: PRIMARY,
        metrics: METRICS,
    },
};

/// `tan2004-interior-wrist`: paper Fig. 5.
pub static INTERIOR_WRIST: Tan2004Scenario = Tan2004Scenario {
    which: Which::InteriorWrist,
    info: ScenarioInfo {
        name: "tan2004-interior-wrist",
        description: "into the double interior + wrist singularity at t = 8 s, out again from \
                      t = 11 s, paper Fig. 5",
        robot: "puma560",
        controllers: &CONTROLLERS,
        primary: PRIMARY,
        metrics: METRICS,
    },
};

/// Half-width of the interior-wrist joint path around the double singular configuration, rad.
const INTERIOR_HALF: [f64; 6] = [0.3, 0.35, 0.2, 0.3, 0.35, -0.2];

/// The controller parameters, defaults from [`Tan2004Params::default`] (the paper's values).
fn with_gains(table: ParamTable) -> ParamTable {
    let p = Tan2004Params::default();
    table
        .with(
            ParamSpec::vector(
                "kp_x",
                "1/s^2",
                &p.kp_x,
                "task stiffness KPx (x, y, z, rx, ry, rz)",
            )
            .range(Range::NonNegative),
        )
        .with(
            ParamSpec::vector(
                "kv_x",
                "1/s",
                &p.kv_x,
                "task damping KVx (x, y, z, rx, ry, rz)",
            )
            .range(Range::NonNegative),
        )
        .with(
            ParamSpec::per_joint(
                "kp_q",
                "1/s^2",
                &p.kp_q,
                "joint stiffness KPq (u_j and the joint controller)",
            )
            .range(Range::NonNegative),
        )
        .with(
            ParamSpec::per_joint(
                "kv_q",
                "1/s",
                &p.kv_q,
                "joint damping KVq (u_j and the joint controller)",
            )
            .range(Range::NonNegative),
        )
        .with(
            ParamSpec::vector(
                "eps",
                "m, m, 1",
                &p.eps,
                "outer thresholds epsilon (b, i, w): Omega1 when |gamma| <= eps",
            )
            .range(Range::Positive),
        )
        .with(
            ParamSpec::vector(
                "mu",
                "m, m, 1",
                &p.mu,
                "inner thresholds mu (b, i, w): Omega2 when |gamma| < mu",
            )
            .range(Range::Positive),
        )
        .with(
            ParamSpec::vector(
                "delta",
                "m, m, 1",
                &p.delta,
                "dwell widths delta (b, i, w): leave Omega2 at mu + delta",
            )
            .range(Range::Positive),
        )
        .with(
            ParamSpec::vector(
                "lambda_max",
                "m^2, 1, 1",
                &p.lambda_max,
                "maximum DLS damping per condition (b, i, w)",
            )
            .range(Range::NonNegative),
        )
        .with(ParamSpec::choice(
            "damping",
            &["singular_condition", "singular_value"],
            "singular_condition",
            "what drives the variable damping: the singular conditions (paper) or sigma_min(J)",
        ))
        .with(
            ParamSpec::number(
                "replan_velocity_fraction",
                "",
                p.replan_velocity_fraction,
                "fraction of the joint velocity limits a replanned joint path may use",
            )
            .range(Range::Between(1e-6, 1.0)),
        )
}

fn table(which: Which) -> ParamTable {
    let t = ParamTable::new(6);
    let t = match which {
        Which::Boundary => t
            .with(ParamSpec::number("duration", "s", 7.0, "simulated run length").range(Range::Positive))
            .with(ParamSpec::number("x_start", "m", 0.7, "start of the line along base x"))
            .with(ParamSpec::number(
                "x_end",
                "m",
                0.9,
                "end of the line along base x (full stretch is at 0.8115 m; live runs send it with reach = boundary)",
            ))
            .with(ParamSpec::number("line_y", "m", -0.15, "base y of the line (the paper's +0.15 in its frame)"))
            .with(ParamSpec::number("line_z", "m", -0.297, "height of the line relative to the shoulder (joint-2 axis)"))
            .with(ParamSpec::number("t_start", "s", 0.5, "the line starts (quintic, rest to rest)").range(Range::NonNegative))
            .with(ParamSpec::number("t_end", "s", 4.5, "the line ends: sets the speed").range(Range::Positive)),
        Which::InteriorWrist => t
            .with(ParamSpec::number("duration", "s", 15.0, "simulated run length").range(Range::Positive))
            .with(ParamSpec::per_joint(
                "half",
                "rad",
                &INTERIOR_HALF,
                "start pose q* - half and end pose q* + half around the double singular q*",
            ))
            .with(ParamSpec::number("t_arrive", "s", 8.0, "arrival at q* at rest (first joint line from t = 0)").range(Range::Positive))
            .with(ParamSpec::number("t_leave", "s", 11.0, "the second joint line starts").range(Range::Positive))
            .with(ParamSpec::number("t_out", "s", 13.6, "the second joint line ends").range(Range::Positive)),
    };
    with_gains(t)
}

/// The controller parameters of `params` (the table's gain keys over the paper's values).
pub fn tan2004_params(
    name: &'static str,
    params: &ParamSet,
) -> Result<Tan2004Params, ScenarioError> {
    let mut p = Tan2004Params {
        kp_x: param(name, params.array::<6>("kp_x"))?,
        kv_x: param(name, params.array::<6>("kv_x"))?,
        kp_q: param(name, params.array::<6>("kp_q"))?,
        kv_q: param(name, params.array::<6>("kv_q"))?,
        eps: param(name, params.array::<3>("eps"))?,
        mu: param(name, params.array::<3>("mu"))?,
        delta: param(name, params.array::<3>("delta"))?,
        lambda_max: param(name, params.array::<3>("lambda_max"))?,
        replan_velocity_fraction: param(name, params.number("replan_velocity_fraction"))?,
        ..Tan2004Params::default()
    };
    p.damping_source = match param(name, params.text("damping"))? {
        "singular_value" => DampingSource::SingularValue,
        _ => DampingSource::SingularCondition,
    };
    p.validate()
        .map_err(|error| ScenarioError::Tan2004 { name, error })?;
    Ok(p)
}

fn order(name: &'static str, first: (&str, f64), second: (&str, f64)) -> Result<(), ScenarioError> {
    if first.1 < second.1 {
        Ok(())
    } else {
        Err(ScenarioError::Invalid {
            name,
            message: format!(
                "{} ({}) must be before {} ({})",
                first.0, first.1, second.0, second.1
            ),
        })
    }
}

/// The scenario called `name` for `model` (the PUMA 560) with `params` (see
/// [`ScenarioDefinition::parameters`]).
pub fn build(
    which_name: &str,
    model: &SerialChain<6>,
    params: &ParamSet,
) -> Result<Scenario, ScenarioError> {
    match which_name {
        "tan2004-boundary" => boundary(model, params),
        "tan2004-interior-wrist" => interior_wrist(params),
        _ => Err(ScenarioError::Unknown {
            name: which_name.to_string(),
            known: super::SCENARIO_NAMES.join(", "),
        }),
    }
}

/// The paper's Fig. 4 experiment: along x from 0.7 to 0.9 m at y = 0.15, z = -0.297 in the
/// paper's shoulder frame. Mapping onto our base frame: our shoulder (the joint-2 axis) sits
/// `d1` above the base origin and our arm's shoulder offset `d3` points to -y at `q1 = 0`
/// while the paper's points to +y, so `(x, y, z)_paper -> (x, -y, z + d1)_base`; the line
/// then keeps the same relation to the arm's plane and to the shoulder. Full stretch puts the
/// wrist centre 0.864 m from the shoulder, i.e. at x = 0.8115 m on this line, so the second
/// half of the move asks for an unreachable point: the arm has to reach and stay at the
/// boundary singularity (γ_b = 0). Orientation: tool pointing down, constant (the paper does
/// not give one; this keeps the wrist far from its singularity, |s5| ≈ 0.9).
fn boundary(model: &SerialChain<6>, params: &ParamSet) -> Result<Scenario, ScenarioError> {
    const NAME: &str = "tan2004-boundary";
    let n = |key| param(NAME, params.number(key));
    let (t0, t1) = (n("t_start")?, n("t_end")?);
    order(NAME, ("t_start", t0), ("t_end", t1))?;
    let z = shoulder_height(model) + n("line_z")?;
    let y = n("line_y")?;
    let start = Isometry3::from_parts(Translation3::new(n("x_start")?, y, z), tool_down());
    let end = Isometry3::from_parts(Translation3::new(n("x_end")?, y, z), tool_down());
    // Elbow branch of Corke's nominal pose qn (γ_b < 0), wrist flipped to point down.
    let seed = JVec::<6>::from([0.0, -0.1, -2.05, 0.0, -1.0, -std::f64::consts::PI]);
    let q0 = dls_inverse_kinematics(model, &seed, &start, 1.0, 1e-3, 5000, 1e-14);
    let residual = pose_error(&start, &model.fk(&q0)).norm();
    // A NaN residual (IK diverged) is unreachable too.
    if residual.is_nan() || residual > 1e-8 {
        return Err(ScenarioError::StartUnreachable {
            name: NAME,
            residual,
        });
    }
    Ok(Scenario {
        name: NAME,
        description: BOUNDARY.info.description,
        duration: n("duration")?,
        q0,
        path: ScenarioPath::new(&[Segment::Line { start, end, t0, t1 }]),
        params: tan2004_params(NAME, params)?,
    })
}

/// The paper's Fig. 5 experiment: interior and wrist singularities both reached at t = 8 s,
/// left again around t = 12 s. Two trajectories, each the end-effector trace of a straight
/// joint-space line (quintic timing):
/// 1. from a regular pose to the double singular configuration
///    `q* = (0, q2*, -0.6, 0, 0, 0)` (γ_i = 0: wrist centre straight above the shoulder;
///    γ_w = s5 = 0), arriving at rest at t = 8 s; the reference then stays there;
/// 2. from 11 s to 13.6 s, from `q*` out to a regular pose on the other side of both
///    singularities (every |γ| > ε at both ends).
fn interior_wrist(params: &ParamSet) -> Result<Scenario, ScenarioError> {
    const NAME: &str = "tan2004-interior-wrist";
    let n = |key| param(NAME, params.number(key));
    let (t_arrive, t_leave, t_out) = (n("t_arrive")?, n("t_leave")?, n("t_out")?);
    if t_leave < t_arrive {
        return Err(ScenarioError::Invalid {
            name: NAME,
            message: format!("t_leave ({t_leave}) must not be before t_arrive ({t_arrive})"),
        });
    }
    order(NAME, ("t_leave", t_leave), ("t_out", t_out))?;
    // q2* solves a2 c2 + a3 c23 - d4 s23 = 0 for q3 = -0.6 (see definition.rs's test).
    let q_star = JVec::<6>::from([0.0, INTERIOR_Q2, -0.6, 0.0, 0.0, 0.0]);
    let half = JVec::<6>::from(param(NAME, params.array::<6>("half"))?);
    let qa = q_star - half;
    let qb = q_star + half;
    Ok(Scenario {
        name: NAME,
        description: INTERIOR_WRIST.info.description,
        duration: n("duration")?,
        q0: qa,
        path: ScenarioPath::new(&[
            Segment::JointLine {
                qa,
                qb: q_star,
                t0: 0.0,
                t1: t_arrive,
            },
            Segment::JointLine {
                qa: q_star,
                qb,
                t0: t_leave,
                t1: t_out,
            },
        ]),
        params: tan2004_params(NAME, params)?,
    })
}

impl ScenarioDefinition for Tan2004Scenario {
    fn info(&self) -> &'static ScenarioInfo {
        match self.which {
            Which::Boundary => &BOUNDARY.info,
            Which::InteriorWrist => &INTERIOR_WRIST.info,
        }
    }

    fn parameters(&self) -> ParamTable {
        table(self.which)
    }

    fn run(&self, request: &RunRequest) -> Result<ScenarioReport, ScenarioError> {
        let info = self.info();
        let kind = ScenarioController::from_name(request.controller).ok_or_else(|| {
            ScenarioError::Controller {
                controller: request.controller.to_string(),
                known: info.controllers.join(", "),
            }
        })?;
        let model = puma560();
        let sc = build(info.name, &model, request.params)?;
        let run = run_scenario(&sc, kind, &model, &model, &request.config);
        Ok(report(info.name, run))
    }
}

/// The catalogue report of a finished run (offline, or `--live` from a recording).
/// Distance from `goal` (base frame, m) to the closest point the PUMA's wrist centre can
/// reach when `goal` is beyond full stretch: `|goal − shoulder| − reach`, with the shoulder
/// the origin of link frame 1 (on the joint-2 axis) and the reach its distance from the wrist
/// centre of the stretched arm (γ_b = 0). The smallest residual any controller can end with
/// on the `tan2004-boundary` line (0.083 m at the paper's x = 0.9 m).
pub fn boundary_geometric_minimum(m: &SerialChain<6>, goal: &nalgebra::Vector3<f64>) -> f64 {
    let mut frames = [Isometry3::identity(); 8];
    m.frames_to(&JVec::<6>::zeros(), &mut frames[..m.frame_count()]);
    let shoulder = frames[0].translation.vector;
    // d4 c3 + a3 s3 = 0 at the stretch (the PUMA's d4 = 0.4318 m, a3 = 0.0203 m).
    let q3 = -(0.4318f64).atan2(0.0203);
    let stretched = JVec::<6>::from([0.0, 0.0, q3, 0.0, 0.0, 0.0]);
    let reach = (m.fk(&stretched).translation.vector - shoulder).norm();
    (goal - shoulder).norm() - reach
}

pub fn report(name: &'static str, run: ScenarioRun) -> ScenarioReport {
    let t = run.trace.iter().map(|s| s.t).collect();
    let primary = run.trace.iter().map(|s| s.position_error).collect();
    ScenarioReport {
        scenario: name,
        controller: run.metrics.controller.clone(),
        completed: run.metrics.completed,
        summary: summary_lines(&run.metrics),
        figures: figures(&run),
        t,
        primary,
        metrics: Box::new(run.metrics),
    }
}

/// The human-readable summary of a run.
pub fn summary_lines(m: &ScenarioMetrics) -> Vec<String> {
    let status = if m.completed { "completed" } else { "ABORTED" };
    let mut out = vec![format!(
        "{} with {}: {status} after {:.3} s of {:.3} s",
        m.scenario, m.controller, m.simulated_s, m.duration_s
    )];
    if let Some(reason) = &m.abort_reason {
        out.push(format!("  abort: {reason}"));
    }
    out.push(format!(
        "  singular reached: {} (first at {}), min |gamma| (b, i, w) = {:.4?}",
        m.reached_singular,
        m.reached_singular_at_s
            .map_or("-".to_string(), |t| format!("{t:.3} s")),
        m.min_abs_gamma
    ));
    out.push(format!(
        "  position error: max {:.4} m, final {:.4} m, rms {:.4} m; orientation max {:.4} rad",
        m.max_position_error_m,
        m.final_position_error_m,
        m.rms_position_error_m,
        m.max_orientation_error_rad
    ));
    out.push(format!(
        "  torque limit hit: {} ({} cycles), max |tau| = {:.1?} N m",
        m.torque_limit_hit, m.saturated_cycles, m.max_abs_torque
    ));
    out.push(format!(
        "  switches: {} (joint level {}), time in Omega0/1/2: {:.3}/{:.3}/{:.3} s",
        m.switches,
        m.joint_level_switches,
        m.time_in_region_s.omega0,
        m.time_in_region_s.omega1,
        m.time_in_region_s.omega2
    ));
    out
}

/// The plots of a run, in the spirit of the paper's Fig. 4 and 5: tracking, error, singular
/// conditions, regions and modes, torques.
pub fn figures(run: &ScenarioRun) -> Vec<Figure> {
    let tr = &run.trace;
    let title = format!("{} — {}", run.metrics.scenario, run.metrics.controller);
    let col = |f: &dyn Fn(&TraceSample) -> f64| tr.iter().map(f).collect::<Vec<f64>>();
    let h = 260;
    let mut out = Vec::new();

    let axes = ["x", "y", "z"];
    out.push(Figure {
        file: "tracking.png".into(),
        title: format!("{title}: desired vs actual"),
        panels: (0..3)
            .map(|i| {
                FigurePanel::new(format!("{} position", axes[i]), "m")
                    .with(FigureSeries::dashed("desired", col(&|s| s.x_des[i])))
                    .with(FigureSeries::solid("actual", col(&|s| s.x[i])))
            })
            .collect(),
        panel_height: h,
    });

    out.push(Figure {
        file: "error.png".into(),
        title: format!("{title}: tracking error"),
        panels: vec![
            FigurePanel::new("task position error |p_d - p|", "m")
                .with(FigureSeries::solid("position", col(&|s| s.position_error))),
            FigurePanel::new("orientation error |rotvec(R_d R^T)|", "rad").with(
                FigureSeries::solid("orientation", col(&|s| s.orientation_error)),
            ),
        ],
        panel_height: h,
    });

    let names = [
        "gamma_b (boundary)",
        "gamma_i (interior)",
        "gamma_w (wrist)",
    ];
    let units = ["m", "m", "1"];
    out.push(Figure {
        file: "singular.png".into(),
        title: format!("{title}: singular conditions"),
        panels: (0..3)
            .map(|k| {
                let mut p = FigurePanel::new(names[k], units[k])
                    .with(FigureSeries::solid(names[k], col(&|s| s.gamma[k])));
                for (label, v) in [
                    ("eps", run.eps[k]),
                    ("mu", run.mu[k]),
                    ("mu+delta", run.mu_delta[k]),
                ] {
                    p = p.threshold(format!("±{label} = {v}"), v).threshold("", -v);
                }
                p
            })
            .collect(),
        panel_height: h,
    });

    let region = |r: Region| match r {
        Region::None => f64::NAN,
        Region::Omega0 => 0.0,
        Region::Omega1 => 1.0,
        Region::Omega2 => 2.0,
    };
    let mode = |m: ControlMode| match m {
        ControlMode::Hold => 0.0,
        ControlMode::Task => 1.0,
        ControlMode::DampedLeastSquares => 2.0,
        ControlMode::Joint => 3.0,
    };
    out.push(Figure {
        file: "modes.png".into(),
        title: format!("{title}: regions and modes"),
        panels: vec![
            FigurePanel::new("region (0 = Omega0, 1 = Omega1, 2 = Omega2)", "region")
                .with(FigureSeries::solid(
                    "region",
                    col(&|s| region(s.diagnostics.region)),
                ))
                .range(-0.2, 2.2),
            FigurePanel::new("mode (0 hold, 1 task u_t, 2 DLS u_d, 3 joint u_j)", "mode")
                .with(FigureSeries::solid(
                    "mode",
                    col(&|s| mode(s.diagnostics.mode)),
                ))
                .range(-0.2, 3.2),
            FigurePanel::new("switching functions and damping", "")
                .with(FigureSeries::solid("ms1", col(&|s| s.diagnostics.ms1)))
                .with(FigureSeries::solid("ms2", col(&|s| s.diagnostics.ms2)))
                .with(FigureSeries::solid(
                    "lambda",
                    col(&|s| s.diagnostics.lambda),
                )),
        ],
        panel_height: h,
    });

    let limits = &run.metrics.torque_limits;
    out.push(Figure {
        file: "torques.png".into(),
        title: format!("{title}: joint torques"),
        panels: (0..6)
            .map(|i| {
                let l = limits[i];
                FigurePanel::new(
                    format!("joint {} torque (commanded; clipped to ±3 x limit)", i + 1),
                    "N m",
                )
                .with(FigureSeries::solid("tau", col(&|s| s.tau_cmd[i])))
                .threshold(format!("±limit {l}"), l)
                .threshold("", -l)
                .range(-3.0 * l, 3.0 * l)
            })
            .collect(),
        panel_height: 180,
    });
    out
}
