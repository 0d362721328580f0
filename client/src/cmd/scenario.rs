//! `armctl scenario`: the offline experiments of the papers (the catalogue of
//! `armd_core::scenario`).
//!
//! - `armctl scenario list [--json]`: the scenarios.
//! - `armctl scenario show NAME [--json]`: robot, controllers, parameters (key, unit, kind,
//!   default, doc), the primary series and the metrics keys.
//! - `armctl scenario run NAME [--controller C] [--set KEY=VALUE]... [--duration S] [--live]
//!   [--out DIR] [--json]` runs offline by default: plant model and controller in this
//!   process, deterministic and as fast as the CPU allows. With `--out` the run writes
//!   `metrics.json` and the scenario's PNG plots into DIR; with `--json` the metrics go to
//!   stdout. `--duration S` is `--set duration=S`.
//! - `armctl scenario sweep NAME --set KEY=V1,V2... [--zip]`: see `scenario_sweep.rs`.
//!
//! Exit codes (crate::exit_code): 0 the run completed; 5 it diverged or was aborted (after the
//! metrics); 1 the command failed.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{bail, Context};
use armd_core::scenario::{
    describe, find_scenario, scenario_params, Figure, RunConfig, RunRequest, ScenarioController,
    ScenarioDefinition, ScenarioInfo, ScenarioReport, SCENARIOS, SCENARIO_NAMES,
};
use clap::{Args, Subcommand};

use crate::plot::plot_panels;

#[derive(Subcommand, Debug)]
pub enum ScenarioCommand {
    /// Run a scenario and report its metrics.
    Run(ScenarioRunArgs),
    /// List the scenarios.
    List(ScenarioListArgs),
    /// A scenario's robot, controllers, parameters (keys, units, defaults), series and metrics.
    Show(ScenarioShowArgs),
    /// Run a scenario for each combination of parameter values and compare the runs.
    Sweep(crate::cmd::scenario_sweep::ScenarioSweepArgs),
}

#[derive(Args, Debug)]
pub struct ScenarioListArgs {
    /// Print one JSON object per scenario, one per line.
    #[arg(long)]
    pub json: bool,
}

#[derive(Args, Debug)]
pub struct ScenarioShowArgs {
    /// Scenario name (see `armctl scenario list`).
    pub name: String,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
}

#[derive(Args, Debug)]
pub struct ScenarioRunArgs {
    /// Scenario name (see `armctl scenario list`).
    pub name: String,
    /// Controller (see `armctl scenario show NAME`; default: the scenario's first). Tan 2004:
    /// hybrid, task (pure u_t), dls (u_d alone) or joint (u_j on an IK path).
    #[arg(long)]
    pub controller: Option<String>,
    /// A parameter, KEY=VALUE (repeatable; vectors comma-separated, tuples `;`-separated; see
    /// `armctl scenario show NAME`).
    #[arg(long = "set", value_name = "KEY=VALUE", allow_hyphen_values = true)]
    pub set: Vec<String>,
    /// Run through armd and armd-plant instead of offline.
    #[arg(long)]
    pub live: bool,
    /// With --live: run the daemon in fast mode (simulated time, the plant stepped by the
    /// daemon) instead of realtime. soltanpour2009-circle only.
    #[arg(long, requires = "live")]
    pub fast: bool,
    /// Directory for metrics.json and the PNG plots (created if missing).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Print the metrics as JSON on stdout.
    #[arg(long)]
    pub json: bool,
    /// Simulated duration, s (the same as `--set duration=...`).
    #[arg(long)]
    pub duration: Option<f64>,
}

pub fn run(command: &ScenarioCommand, instance: &str) -> anyhow::Result<ExitCode> {
    match command {
        ScenarioCommand::List(args) => list(args),
        ScenarioCommand::Show(args) => show(args),
        ScenarioCommand::Run(args) => run_one(args, instance),
        ScenarioCommand::Sweep(args) => crate::cmd::scenario_sweep::run(args),
    }
}

/// The default `duration` of a scenario, if it declares one.
fn default_duration(s: &dyn ScenarioDefinition) -> Option<f64> {
    s.parameters()
        .spec("duration")
        .and_then(|spec| match spec.default {
            armd_core::scenario::ParamValue::Number(d) => Some(d),
            _ => None,
        })
}

fn list(args: &ScenarioListArgs) -> anyhow::Result<ExitCode> {
    if args.json {
        let rows: Vec<serde_json::Value> = SCENARIOS
            .iter()
            .map(|s| {
                let info = s.info();
                serde_json::json!({
                    "name": info.name,
                    "description": info.description,
                    "robot": info.robot,
                    "controllers": info.controllers,
                    "default_controller": info.controllers.first(),
                    "duration_s": default_duration(*s),
                })
            })
            .collect();
        // One object per line (one per scenario), as every --json output.
        for row in rows {
            println!("{row}");
        }
        return Ok(ExitCode::SUCCESS);
    }
    for s in SCENARIOS {
        let info = s.info();
        let duration = default_duration(*s).map_or("    -".to_string(), |d| format!("{d:>5.1}"));
        println!("{:<24} {duration} s  {}", info.name, info.description);
    }
    Ok(ExitCode::SUCCESS)
}

fn show(args: &ScenarioShowArgs) -> anyhow::Result<ExitCode> {
    let s = find_scenario(&args.name)?;
    if args.json {
        println!("{}", serde_json::to_string(&describe(s))?);
        return Ok(ExitCode::SUCCESS);
    }
    let info = s.info();
    let table = s.parameters();
    println!("{}: {}", info.name, info.description);
    println!("  robot: {}", info.robot);
    println!(
        "  controllers: {} (default {})",
        info.controllers.join(", "),
        info.controllers.first().copied().unwrap_or("-")
    );
    println!("  parameters (--set KEY=VALUE):");
    for spec in table.specs() {
        println!("    {} = {} {}", spec.key, spec.default, spec.unit);
        println!("        {}; {}", spec.doc, spec.expected(table.dof()));
    }
    println!(
        "  primary series: {} ({}, {})",
        info.primary.key, info.primary.label, info.primary.unit
    );
    println!(
        "  metrics: {}",
        info.metrics
            .iter()
            .map(|m| m.key)
            .collect::<Vec<_>>()
            .join(", ")
    );
    Ok(ExitCode::SUCCESS)
}

/// The controller to run: `--controller` or the scenario's default, checked.
pub fn choose_controller(info: &ScenarioInfo, given: Option<&str>) -> anyhow::Result<String> {
    let name = given.or(info.controllers.first().copied()).unwrap_or("");
    if !info.controllers.contains(&name) {
        bail!(
            "unknown controller {name:?} for --controller (known: {})",
            info.controllers.join(", ")
        );
    }
    Ok(name.to_string())
}

/// `--set` assignments plus `--duration`.
fn assignments(args: &ScenarioRunArgs) -> anyhow::Result<Vec<String>> {
    let mut sets = args.set.clone();
    if let Some(d) = args.duration {
        if !(d.is_finite() && d > 0.0) {
            bail!("--duration must be a positive number of seconds, got {d}");
        }
        sets.push(format!("duration={d}"));
    }
    Ok(sets)
}

fn run_one(args: &ScenarioRunArgs, instance: &str) -> anyhow::Result<ExitCode> {
    let s = find_scenario(&args.name)?;
    let controller = choose_controller(s.info(), args.controller.as_deref())?;
    let params = scenario_params(s, &assignments(args)?)?;
    if args.live && s.info().name == crate::cmd::scenario_live_soltanpour2009::NAME {
        return crate::cmd::scenario_live_soltanpour2009::run(args, &controller, &params, instance);
    }
    if args.live && s.info().name == crate::cmd::scenario_live_kazerooni1990::NAME {
        return crate::cmd::scenario_live_kazerooni1990::run(args, &params, instance);
    }
    if args.fast {
        bail!(
            "--fast: scenario {} runs live in realtime only (soltanpour2009-circle and kazerooni1990-wall have a fast live run)",
            s.info().name
        );
    }
    if args.live && crate::cmd::scenario_live_sharifi2015::has_live_plan(s.info().name) {
        return crate::cmd::scenario_live_sharifi2015::run(args, s.info().name, &params, instance);
    }
    if args.live {
        let (Some(kind), true) = (
            ScenarioController::from_name(&controller),
            SCENARIO_NAMES.contains(&s.info().name),
        ) else {
            bail!("scenario {} has no live run", s.info().name);
        };
        return crate::cmd::scenario_live::run(args, kind, &params, instance);
    }
    let report = s.run(&RunRequest {
        controller: &controller,
        params: &params,
        config: RunConfig::default(),
    })?;
    if let Some(dir) = &args.out {
        write_report(dir, &report)?;
        // The planar robot's x-y figure (issue 13: the review's Fig. 4 and 5).
        let obstacles = params.tuples("obstacles").unwrap_or(&[]);
        if let Some(view) = crate::planar_plot::hyriso_scenario_view(&report, obstacles) {
            let path = dir.join("hyriso-planar.png");
            crate::planar_plot::plot_planar(&path, &view, 900)?;
        }
    }
    if args.json {
        println!("{}", report.metrics.to_json_text(false)?);
    } else {
        print_summary(&report.summary, args.out.as_deref());
    }
    completed(&report)
}

/// Success for a run that completed; else the `not_succeeded` error (exit 5), after the
/// metrics were printed.
pub fn completed(report: &ScenarioReport) -> anyhow::Result<ExitCode> {
    if report.completed {
        Ok(ExitCode::SUCCESS)
    } else {
        Err(crate::cli_error::CliError::not_succeeded(
            "the run did not complete (it diverged or was aborted; see the metrics)",
        )
        .into())
    }
}

/// `metrics.json` and every figure of `report` into `dir` (created if missing).
pub fn write_report(dir: &Path, report: &ScenarioReport) -> anyhow::Result<()> {
    std::fs::create_dir_all(dir)
        .with_context(|| format!("creating output directory {}", dir.display()))?;
    let path = dir.join("metrics.json");
    std::fs::write(&path, report.metrics.to_json_text(true)? + "\n")
        .with_context(|| format!("writing {}", path.display()))?;
    write_figures(dir, &report.t, &report.figures)
}

pub fn print_summary(lines: &[String], out: Option<&Path>) {
    for line in lines {
        println!("{line}");
    }
    if let Some(dir) = out {
        println!("  wrote {}/metrics.json and plots", dir.display());
    }
}

/// Image width of every figure, px.
const FIGURE_WIDTH: u32 = 1200;

/// Draw a scenario's figures (data from core) over the time vector `t` into `dir`.
pub fn write_figures(dir: &Path, t: &[f64], figures: &[Figure]) -> anyhow::Result<()> {
    for f in figures {
        plot_panels(
            &dir.join(&f.file),
            &f.title,
            t,
            &f.panels,
            FIGURE_WIDTH,
            f.panel_height,
        )?;
    }
    Ok(())
}
