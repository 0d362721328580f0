//! `armctl scenario`: run the Tan, Xi & Wang (2004) experiments.
//!
//! `armctl scenario run NAME [--controller hybrid|task|dls|joint] [--live] [--out DIR] [--json]`
//! runs offline by default: the PUMA 560 plant model (armature and friction) and the
//! controller in this process, deterministic and as fast as the CPU allows. With `--out` the
//! run writes `metrics.json` and PNG plots (tracking, error, singular conditions, regions and
//! modes, torques) into DIR; with `--json` the metrics go to stdout.
//!
//! Exit codes: 0 the run completed; 1 it diverged or was aborted, or the command failed.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{bail, Context};
use armd_core::control::{ControlMode, Region};
use armd_core::model::puma560;
use armd_core::scenario::{
    run_scenario, scenario, RunConfig, ScenarioController, ScenarioMetrics, ScenarioRun,
    SCENARIO_NAMES,
};
use clap::{Args, Subcommand};

use crate::plot::{plot_panels, Panel, Series};

#[derive(Subcommand, Debug)]
pub enum ScenarioCommand {
    /// Run a scenario and report its metrics.
    Run(ScenarioRunArgs),
    /// List the scenarios.
    List,
}

#[derive(Args, Debug)]
pub struct ScenarioRunArgs {
    /// Scenario name (see `armctl scenario list`).
    pub name: String,
    /// Controller: hybrid, task (pure u_t), dls (u_d alone) or joint (u_j on an IK path).
    #[arg(long, default_value = "hybrid")]
    pub controller: String,
    /// Run through armd and armd-plant instead of offline.
    #[arg(long)]
    pub live: bool,
    /// Directory for metrics.json and the PNG plots (created if missing).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Print the metrics as JSON on stdout.
    #[arg(long)]
    pub json: bool,
    /// Simulated duration override, s.
    #[arg(long)]
    pub duration: Option<f64>,
}

pub fn run(command: &ScenarioCommand, instance: &str) -> anyhow::Result<ExitCode> {
    match command {
        ScenarioCommand::List => {
            let m = puma560();
            for name in SCENARIO_NAMES {
                let sc = scenario(name, &m)?;
                println!("{name:<24} {:>5.1} s  {}", sc.duration, sc.description);
            }
            Ok(ExitCode::SUCCESS)
        }
        ScenarioCommand::Run(args) => run_one(args, instance),
    }
}

fn run_one(args: &ScenarioRunArgs, instance: &str) -> anyhow::Result<ExitCode> {
    let Some(kind) = ScenarioController::from_name(&args.controller) else {
        bail!(
            "unknown controller {:?} for --controller (known: {})",
            args.controller,
            ScenarioController::NAMES.join(", ")
        );
    };
    if let Some(d) = args.duration {
        if !(d.is_finite() && d > 0.0) {
            bail!("--duration must be a positive number of seconds, got {d}");
        }
    }
    if args.live {
        return crate::cmd::scenario_live::run(args, kind, instance);
    }
    let model = puma560();
    let sc = scenario(&args.name, &model)?;
    let config = RunConfig {
        duration: args.duration,
        ..RunConfig::default()
    };
    let run = run_scenario(&sc, kind, &model, &model, &config);
    if let Some(dir) = &args.out {
        std::fs::create_dir_all(dir)
            .with_context(|| format!("creating output directory {}", dir.display()))?;
        let path = dir.join("metrics.json");
        let json = serde_json::to_string_pretty(&run.metrics)?;
        std::fs::write(&path, json + "\n")
            .with_context(|| format!("writing {}", path.display()))?;
        write_plots(dir, &run)?;
    }
    if args.json {
        println!("{}", serde_json::to_string_pretty(&run.metrics)?);
    } else {
        print_summary(&run.metrics, args.out.as_deref());
    }
    Ok(if run.metrics.completed {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}

pub fn print_summary(m: &ScenarioMetrics, out: Option<&Path>) {
    let status = if m.completed { "completed" } else { "ABORTED" };
    println!(
        "{} with {}: {status} after {:.3} s of {:.3} s",
        m.scenario, m.controller, m.simulated_s, m.duration_s
    );
    if let Some(reason) = &m.abort_reason {
        println!("  abort: {reason}");
    }
    println!(
        "  singular reached: {} (first at {}), min |gamma| (b, i, w) = {:.4?}",
        m.reached_singular,
        m.reached_singular_at_s
            .map_or("-".to_string(), |t| format!("{t:.3} s")),
        m.min_abs_gamma
    );
    println!(
        "  position error: max {:.4} m, final {:.4} m, rms {:.4} m; orientation max {:.4} rad",
        m.max_position_error_m,
        m.final_position_error_m,
        m.rms_position_error_m,
        m.max_orientation_error_rad
    );
    println!(
        "  torque limit hit: {} ({} cycles), max |tau| = {:.1?} N m",
        m.torque_limit_hit, m.saturated_cycles, m.max_abs_torque
    );
    println!(
        "  switches: {} (joint level {}), time in Omega0/1/2: {:.3}/{:.3}/{:.3} s",
        m.switches,
        m.joint_level_switches,
        m.time_in_region_s.omega0,
        m.time_in_region_s.omega1,
        m.time_in_region_s.omega2
    );
    if let Some(dir) = out {
        println!("  wrote {}/metrics.json and plots", dir.display());
    }
}

/// PNG plots in the spirit of the paper's Fig. 4 and 5.
pub fn write_plots(dir: &Path, run: &ScenarioRun) -> anyhow::Result<()> {
    let tr = &run.trace;
    let t: Vec<f64> = tr.iter().map(|s| s.t).collect();
    let title = format!("{} — {}", run.metrics.scenario, run.metrics.controller);
    let col = |f: &dyn Fn(&armd_core::scenario::TraceSample) -> f64| {
        tr.iter().map(f).collect::<Vec<f64>>()
    };
    let (w, h) = (1200, 260);

    let axes = ["x", "y", "z"];
    let tracking: Vec<Panel> = (0..3)
        .map(|i| {
            Panel::new(format!("{} position", axes[i]), "m")
                .with(Series::dashed("desired", col(&|s| s.x_des[i])))
                .with(Series::solid("actual", col(&|s| s.x[i])))
        })
        .collect();
    plot_panels(
        &dir.join("tracking.png"),
        &format!("{title}: desired vs actual"),
        &t,
        &tracking,
        w,
        h,
    )?;

    let error = [
        Panel::new("task position error |p_d - p|", "m")
            .with(Series::solid("position", col(&|s| s.position_error))),
        Panel::new("orientation error |rotvec(R_d R^T)|", "rad")
            .with(Series::solid("orientation", col(&|s| s.orientation_error))),
    ];
    plot_panels(
        &dir.join("error.png"),
        &format!("{title}: tracking error"),
        &t,
        &error,
        w,
        h,
    )?;

    let names = [
        "gamma_b (boundary)",
        "gamma_i (interior)",
        "gamma_w (wrist)",
    ];
    let units = ["m", "m", "1"];
    let singular: Vec<Panel> = (0..3)
        .map(|k| {
            let mut p =
                Panel::new(names[k], units[k]).with(Series::solid(names[k], col(&|s| s.gamma[k])));
            for (label, v) in [
                ("eps", run.eps[k]),
                ("mu", run.mu[k]),
                ("mu+delta", run.mu_delta[k]),
            ] {
                p = p.threshold(format!("±{label} = {v}"), v).threshold("", -v);
            }
            p
        })
        .collect();
    plot_panels(
        &dir.join("singular.png"),
        &format!("{title}: singular conditions"),
        &t,
        &singular,
        w,
        h,
    )?;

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
    let modes = [
        Panel::new("region (0 = Omega0, 1 = Omega1, 2 = Omega2)", "region")
            .with(Series::solid(
                "region",
                col(&|s| region(s.diagnostics.region)),
            ))
            .range(-0.2, 2.2),
        Panel::new("mode (0 hold, 1 task u_t, 2 DLS u_d, 3 joint u_j)", "mode")
            .with(Series::solid("mode", col(&|s| mode(s.diagnostics.mode))))
            .range(-0.2, 3.2),
        Panel::new("switching functions and damping", "")
            .with(Series::solid("ms1", col(&|s| s.diagnostics.ms1)))
            .with(Series::solid("ms2", col(&|s| s.diagnostics.ms2)))
            .with(Series::solid("lambda", col(&|s| s.diagnostics.lambda))),
    ];
    plot_panels(
        &dir.join("modes.png"),
        &format!("{title}: regions and modes"),
        &t,
        &modes,
        w,
        h,
    )?;

    let limits = &run.metrics.torque_limits;
    let torques: Vec<Panel> = (0..6)
        .map(|i| {
            let l = limits[i];
            Panel::new(
                format!("joint {} torque (commanded; clipped to ±3 x limit)", i + 1),
                "N m",
            )
            .with(Series::solid("tau", col(&|s| s.tau_cmd[i])))
            .threshold(format!("±limit {l}"), l)
            .threshold("", -l)
            .range(-3.0 * l, 3.0 * l)
        })
        .collect();
    plot_panels(
        &dir.join("torques.png"),
        &format!("{title}: joint torques"),
        &t,
        &torques,
        w,
        180,
    )?;
    Ok(())
}
