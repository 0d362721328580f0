//! `armctl model <robot> --bounds [--json]`: the model-bound calculator of
//! `armd_core::model::bounds` (k_M, k_C, k_G overall and per row, inertia minima, friction)
//! sampled over the robot's joint limits and velocity limits.
//!
//! Exit codes as `armctl model`: 0 on success, 3 on bad input (one line naming the option).

use std::process::ExitCode;

use anyhow::{Context, Result};
use armd_core::control::soltanpour2009::Law;
use armd_core::model::{elbow2, model_bounds, BoundsConfig, ModelBounds, RobotModel, RobotVisitor};
use armd_core::scenario::soltanpour2009_run::{circle_uncertainty, CircleSetup};
use clap::Args;

use crate::cli_error::CliError;

use super::model::{load_robot, parse_values, InputError, ModelArgs};

/// Options of `armctl model --bounds` (flattened into `armctl model`).
#[derive(Args, Debug, Clone, Default)]
pub struct BoundsArgs {
    /// Print the dynamics bounds over the joint limits instead of the model at one state
    /// (then --q is not needed).
    #[arg(long)]
    pub bounds: bool,
    /// --bounds: joint configurations sampled.
    #[arg(long, default_value_t = 3000)]
    pub samples: usize,
    /// --bounds: joint-velocity samples per configuration (Coriolis bounds).
    #[arg(long, default_value_t = 4)]
    pub velocity_samples: usize,
    /// --bounds: seed of the deterministic sample streams.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// --bounds: factor applied to every sampled value ("bound" = sampled x factor), >= 1.
    #[arg(long, default_value_t = 1.0)]
    pub safety_factor: f64,
    /// --bounds: improve every estimate by a local search from its best sample.
    #[arg(long)]
    pub refine: bool,
    /// --bounds: joint-velocity box |qd_i| <= v_i, comma-separated (rad/s); default the
    /// robot's qd_max.
    #[arg(long, value_name = "V1,V2,...")]
    pub qd_bound: Option<String>,
}

struct Compute {
    config: BoundsConfig,
}

impl RobotVisitor for Compute {
    type Output = Result<ModelBounds, armd_core::model::BoundsError>;

    fn visit<const N: usize>(self, m: &dyn RobotModel<N>) -> Self::Output {
        model_bounds(m, &self.config)
    }
}

/// The bounds for validated input.
pub fn bounds_report(args: &ModelArgs) -> Result<ModelBounds, InputError> {
    let mut robot = load_robot(&args.robot)?;
    if args.rigid {
        robot = robot.to_rigid();
    }
    let b = &args.bounds;
    let qd_bound = match &b.qd_bound {
        Some(text) => {
            let v = parse_values("--qd-bound", text)?;
            if v.len() != robot.dof() {
                return Err(InputError::Count {
                    arg: "--qd-bound",
                    robot: robot.name().to_string(),
                    expected: robot.dof(),
                    found: v.len(),
                });
            }
            Some(v)
        }
        None => None,
    };
    let config = BoundsConfig {
        samples: b.samples,
        velocity_samples: b.velocity_samples,
        seed: b.seed,
        safety_factor: b.safety_factor,
        qd_bound,
        refine: b.refine,
        ..BoundsConfig::default()
    };
    robot
        .visit(Compute { config })
        .map_err(|e| InputError::Bounds(e.to_string()))
}

fn row(values: impl Iterator<Item = f64>) -> String {
    values
        .map(|v| format!("{v:>11.4}"))
        .collect::<Vec<_>>()
        .join(" ")
}

/// The human-readable form.
pub fn render_bounds(b: &ModelBounds) -> String {
    let mut out = String::new();
    let mut line = |s: String| {
        out.push_str(&s);
        out.push('\n');
    };
    line(format!(
        "robot {} ({} joints): bounds over the joint box, {} configurations x {} velocities, \
         seed {}, safety factor {}{}",
        b.robot,
        b.dof,
        b.samples,
        b.velocity_samples,
        b.seed,
        b.safety_factor,
        if b.refine { ", refined" } else { "" }
    ));
    line(
        "sampled values are lower estimates of a sup (upper of an inf); bound = sampled x factor"
            .into(),
    );
    line(format!("{:<28}{}", "q_min", row(b.q_min.iter().copied())));
    line(format!("{:<28}{}", "q_max", row(b.q_max.iter().copied())));
    line(format!(
        "{:<28}{}",
        "qd_bound [rad/s]",
        row(b.qd_bound.iter().copied())
    ));
    let sup = |name: &str, s: &armd_core::model::SupEstimate, unit: &str| {
        format!(
            "{:<28}{:>11.4} (bound {:.4}) {unit}",
            name, s.sampled, s.bound
        )
    };
    line(sup("k_M = sup |M|_2", &b.mass.norm, "kg m^2"));
    line(format!(
        "{:<28}{}",
        "  rows sup |row_i M|",
        row(b.mass.rows.iter().map(|s| s.bound))
    ));
    line(format!(
        "{:<28}{}",
        "  inf M_ii",
        row(b.mass.diagonal_min.iter().map(|s| s.bound))
    ));
    line(format!(
        "{:<28}{:>11.4} (bound {:.4}) kg m^2",
        "  inf lambda_min(M)", b.mass.min_eigenvalue.sampled, b.mass.min_eigenvalue.bound
    ));
    line(sup(
        "k_C = sup |C|_2/|qd|",
        &b.coriolis.norm,
        "kg m^2 (Christoffel C)",
    ));
    line(format!(
        "{:<28}{}",
        "  rows sup |row_i C|/|qd|",
        row(b.coriolis.rows.iter().map(|s| s.bound))
    ));
    line(sup(
        "  model-form C",
        &b.coriolis.model_form_norm,
        "kg m^2 (RobotModel::coriolis_matrix)",
    ));
    line(format!(
        "{:<28}{}  N m",
        "  sup |(C qd)_i| in the box",
        row(b.coriolis.torque.iter().map(|s| s.bound))
    ));
    line(sup("k_G = sup |g|", &b.gravity.norm, "N m"));
    line(format!(
        "{:<28}{}",
        "  rows sup |g_i|",
        row(b.gravity.rows.iter().map(|s| s.bound))
    ));
    line(format!(
        "{:<28}{}  N m",
        "Coulomb friction (joint)",
        row(b.friction.coulomb.iter().copied())
    ));
    line(format!(
        "{:<28}{}  N m s/rad",
        "viscous friction (joint)",
        row(b.friction.viscous.iter().copied())
    ));
    out
}

pub fn run(args: &ModelArgs) -> Result<ExitCode> {
    let report = bounds_report(args).map_err(|e| CliError::bad_input("model", e))?;
    // elbow2 (Soltanpour & Shafiei 2009): the lumped uncertainty η along the paper's circle
    // with the paper's 0.9 estimate, i.e. the suggested robust gain α.
    let eta = if args.robot == "elbow2" && !args.rigid {
        let setup = CircleSetup::paper(Law::Task);
        let truth = elbow2();
        let estimate = truth
            .perturbed(&setup.params.perturbation::<2>())
            .context("elbow2 estimate")?;
        Some(circle_uncertainty(&setup, &truth, &estimate).context("lumped uncertainty")?)
    } else {
        None
    };
    if args.json {
        let mut value = serde_json::to_value(&report)?;
        if let (Some(eta), Some(map)) = (&eta, value.as_object_mut()) {
            map.insert("lumped_uncertainty".into(), serde_json::to_value(eta)?);
        }
        println!("{value}");
    } else {
        print!("{}", render_bounds(&report));
        if let Some(eta) = &eta {
            println!(
                "lumped uncertainty eta (9) along the soltanpour2009 circle (estimate x0.9, \
                 |T_d| = {:.1} N m): sup |eta| {:.3} rad/s^2 (suggested alpha, joint law), \
                 sup |J eta| {:.3} m/s^2 (task laws)",
                eta.disturbance_norm, eta.joint.bound, eta.task.bound
            );
        }
    }
    Ok(ExitCode::SUCCESS)
}
