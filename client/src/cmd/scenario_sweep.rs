//! `armctl scenario sweep NAME --set KEY=V1,V2,... [--set ...] [--zip] [--controller C]
//! [--out DIR] [--json]`: run a scenario offline once per combination of parameter values
//! (cartesian product in the order of the `--set`s, or element-wise with `--zip`; vector
//! values separated by `|`, see `armd_core::scenario::sweep`), collect every run's metrics and
//! draw one comparison plot of the scenario's primary series with one line per run.
//!
//! Output in DIR (default `out/sweep/NAME`): `sweep.jsonl` (one JSON object per run:
//! `run`, `label`, `parameters` (the swept keys' values), `completed`, `metrics`),
//! `run-NN/metrics.json`, and `<primary>.png`. With `--json` the JSON lines also go to stdout;
//! otherwise one summary line per run. Every run's values are checked before the first runs.
//!
//! Exit codes: 0 every run completed; 1 some run diverged or was aborted, or an error.

use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{anyhow, bail, Context};
use armd_core::scenario::sweep::{expand_sweep, SweepMode};
use armd_core::scenario::{find_scenario, RunConfig, RunRequest};
use clap::Args;

use crate::cmd::scenario::choose_controller;
use crate::plot::{plot_panels, Panel, Series};

#[derive(Args, Debug)]
pub struct ScenarioSweepArgs {
    /// Scenario name (see `armctl scenario list`).
    pub name: String,
    /// Controller for every run (default: the scenario's first).
    #[arg(long)]
    pub controller: Option<String>,
    /// KEY=V1,V2,... (repeatable): the values of one swept parameter; vector values are
    /// separated by `|`. A single value fixes the parameter for every run.
    #[arg(long = "set", value_name = "KEY=V1,V2,...", allow_hyphen_values = true)]
    pub set: Vec<String>,
    /// Pair the value lists element-wise instead of taking every combination.
    #[arg(long)]
    pub zip: bool,
    /// Output directory (default out/sweep/NAME).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// One JSON object per run on stdout.
    #[arg(long)]
    pub json: bool,
}

/// Largest and last finite value of a series.
fn max_and_final(v: &[f64]) -> (f64, f64) {
    let max = v
        .iter()
        .copied()
        .filter(|x| x.is_finite())
        .fold(f64::NAN, f64::max);
    let last = v
        .iter()
        .rev()
        .copied()
        .find(|x| x.is_finite())
        .unwrap_or(f64::NAN);
    (max, last)
}

pub fn run(args: &ScenarioSweepArgs) -> anyhow::Result<ExitCode> {
    let s = find_scenario(&args.name)?;
    let info = s.info();
    let controller = choose_controller(info, args.controller.as_deref())?;
    let table = s.parameters();
    let mode = if args.zip {
        SweepMode::Zip
    } else {
        SweepMode::Cartesian
    };
    let runs = expand_sweep(&table, &args.set, mode)
        .map_err(|e| anyhow!("scenario {}: {e}", info.name))?;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from(format!("out/sweep/{}", info.name)));
    std::fs::create_dir_all(&out).with_context(|| format!("creating {}", out.display()))?;
    let jsonl_path = out.join("sweep.jsonl");
    let mut jsonl = std::fs::File::create(&jsonl_path)
        .with_context(|| format!("creating {}", jsonl_path.display()))?;

    // What a sweep keeps of each run (not its figures: a sweep may have many runs).
    struct Kept {
        label: String,
        t: Vec<f64>,
        primary: Vec<f64>,
        completed: bool,
    }
    let mut kept: Vec<Kept> = Vec::with_capacity(runs.len());
    for (i, r) in runs.iter().enumerate() {
        let label = if r.label.is_empty() {
            "defaults".to_string()
        } else {
            r.label.clone()
        };
        if !args.json {
            eprintln!("run {}/{}: {label}", i + 1, runs.len());
        }
        let params = table
            .apply(&r.assignments)
            .map_err(|e| anyhow!("scenario {}: {e}", info.name))?;
        let report = s
            .run(&RunRequest {
                controller: &controller,
                params: &params,
                config: RunConfig::default(),
            })
            .with_context(|| format!("run {} ({label})", i + 1))?;
        let dir = out.join(format!("run-{:02}", i + 1));
        std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
        let metrics_path = dir.join("metrics.json");
        std::fs::write(&metrics_path, report.metrics.to_json_text(true)? + "\n")
            .with_context(|| format!("writing {}", metrics_path.display()))?;
        let swept: serde_json::Map<String, serde_json::Value> = r
            .assignments
            .iter()
            .filter_map(|a| a.split_once('='))
            .map(|(k, _)| {
                let v = params
                    .iter()
                    .find(|(key, _, _)| *key == k)
                    .map(|(_, v, _)| serde_json::to_value(v).unwrap_or_default())
                    .unwrap_or_default();
                (k.to_string(), v)
            })
            .collect();
        // Built as text so that the metrics keep their field order.
        let line = format!(
            "{{\"run\":{},\"label\":{},\"parameters\":{},\"completed\":{},\"metrics\":{}}}",
            i + 1,
            serde_json::to_string(&label)?,
            serde_json::Value::Object(swept),
            report.completed,
            report.metrics.to_json_text(false)?
        );
        writeln!(jsonl, "{line}").with_context(|| format!("writing {}", jsonl_path.display()))?;
        if args.json {
            println!("{line}");
        } else {
            let (max, last) = max_and_final(&report.primary);
            println!(
                "run {:>2} {:<40} {:<9} {} max {:.6} final {:.6} {}",
                i + 1,
                label,
                if report.completed {
                    "completed"
                } else {
                    "ABORTED"
                },
                info.primary.key,
                max,
                last,
                info.primary.unit
            );
        }
        kept.push(Kept {
            label,
            t: report.t,
            primary: report.primary,
            completed: report.completed,
        });
    }

    // The comparison plot over the longest run's time vector; shorter runs end early (NaN).
    let longest = kept
        .iter()
        .map(|r| &r.t)
        .max_by_key(|t| t.len())
        .cloned()
        .unwrap_or_default();
    for r in &kept {
        let consistent =
            r.t.iter()
                .zip(&longest)
                .all(|(a, b)| (a - b).abs() <= 1e-9 * (1.0 + b.abs()));
        if !consistent {
            bail!(
                "sweep: run {:?} is sampled at other times than the longest run; \
                 its primary series cannot share one time axis",
                r.label
            );
        }
    }
    let mut panel = Panel::new(format!("{} by run", info.primary.label), info.primary.unit);
    for r in &kept {
        let mut values = r.primary.clone();
        values.resize(longest.len(), f64::NAN);
        panel = panel.with(Series::solid(r.label.clone(), values));
    }
    let png = out.join(format!("{}.png", info.primary.key));
    plot_panels(
        &png,
        &format!("{} ({}): sweep", info.name, controller),
        &longest,
        std::slice::from_ref(&panel),
        1200,
        520,
    )?;
    if !args.json {
        println!(
            "wrote {}, run-NN/metrics.json and {}",
            jsonl_path.display(),
            png.display()
        );
    }
    let failed = kept.iter().filter(|r| !r.completed).count();
    if failed > 0 {
        return Err(crate::cli_error::CliError::not_succeeded(format!(
            "scenario {}: {failed} of {} runs did not complete",
            info.name,
            kept.len()
        ))
        .into());
    }
    Ok(ExitCode::SUCCESS)
}
