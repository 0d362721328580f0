//! `armctl replay FILE...`: summarise, plot, export and re-verify recordings offline.
//!
//! Several files are read in the order given as one recording (the files of a rotated
//! recording, oldest first). Exit codes (crate::exit_code): 0 success; 1 error (unreadable
//! file, bad arguments); 8 `--verify` found a cycle whose recomputed command differs from the
//! recorded one (`"error": "verify_mismatch"` after the verify result).
//!
//! [`summary`] (statistics, text and JSON), [`csv`] (`--export csv`), [`plot`] (`--plot`) and
//! [`verify`] (`--verify`, on `armd_core::record::resim`) each take the cycles streamed here.

mod csv;
mod plot;
mod repair;
mod summary;
mod verify;

use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{bail, Result};
use armd_core::record::CycleRecord;
use clap::Args;

use crate::cli_error::CliError;
use crate::exit_code;
use crate::progress::Progress;
use crate::recording::{read_recording, RecordingItem};
use csv::CsvExport;
use plot::PlotData;
use summary::{human_summary, Stats};

#[derive(Args, Debug)]
pub struct ReplayArgs {
    /// Recording files (MCAP), in order (the files of a rotated recording, oldest first).
    #[arg(required = true, value_name = "FILE")]
    pub files: Vec<PathBuf>,
    /// Print a summary: duration, cycles, drops, deadline misses, tracking errors, switches,
    /// faults (the default when nothing else is asked for).
    #[arg(long)]
    pub summary: bool,
    /// Summary as JSON.
    #[arg(long)]
    pub json: bool,
    /// Plot joint tracking, errors, torques and controller state to this PNG.
    #[arg(long, value_name = "OUT.png")]
    pub plot: Option<PathBuf>,
    /// Export as FORMAT into DIR: `--export csv DIR` writes cycles.csv and events.csv.
    #[arg(long, num_args = 2, value_names = ["FORMAT", "DIR"])]
    pub export: Option<Vec<String>>,
    /// Re-run the recorded controller configuration on the recorded inputs and report the
    /// first cycle whose controller torque differs (bit-exact for fast-mode recordings).
    #[arg(long)]
    pub verify: bool,
    /// Rewrite FILE, a recording that was never finished (recorder killed, disk full), as a
    /// finished file OUT (created new): every complete chunk kept, with index and summary, so
    /// that strict readers accept it.
    #[arg(long, value_name = "OUT", conflicts_with_all = ["summary", "plot", "export", "verify"])]
    pub repair: Option<PathBuf>,
}

/// Progress of reading a large file (over 8 MB) on stderr: a bar on a terminal, else a plain
/// line per second (crate::progress).
fn progress_printer(path: &Path) -> impl FnMut(u64, u64) {
    let name = path.display().to_string();
    let mut progress = Progress::on_stderr();
    move |read, total| {
        if total > 8 << 20 {
            progress.bytes(&name, read, total);
            if read >= total {
                progress.finish();
            }
        }
    }
}

/// Streams every file through `on_cycle` (and the metadata and events through `stats`).
fn stream(
    files: &[PathBuf],
    stats: &mut Stats,
    mut on_cycle: impl FnMut(&CycleRecord, &Stats) -> ControlFlow<()>,
) -> Result<()> {
    for path in files {
        let mut stop = false;
        let report = read_recording(
            path,
            |item| match item {
                RecordingItem::Metadata(m) => {
                    if stats.metadata.is_none() {
                        stats.metadata = Some(m.clone());
                    }
                    ControlFlow::Continue(())
                }
                RecordingItem::Cycle(c) => {
                    stats.add(c);
                    let flow = on_cycle(c, stats);
                    stop = flow.is_break();
                    flow
                }
                RecordingItem::Event(e) => {
                    stats.events.push(e.clone());
                    ControlFlow::Continue(())
                }
                RecordingItem::Status(s) => {
                    stats.recorder_drops = stats.recorder_drops.max(s.recorder_drops);
                    ControlFlow::Continue(())
                }
            },
            progress_printer(path),
        )?;
        if let Some(w) = &report.truncated {
            eprintln!("armctl: warning: {}: {w}", path.display());
        }
        stats.reports.push(report);
        if stop {
            break;
        }
    }
    Ok(())
}

pub fn run(args: &ReplayArgs) -> Result<ExitCode> {
    if let Some(out) = &args.repair {
        repair::run(&args.files, out, args.json)?;
        return Ok(ExitCode::SUCCESS);
    }
    let export_dir = match &args.export {
        Some(v) if v[0] == "csv" => Some(PathBuf::from(&v[1])),
        Some(v) => bail!("--export: unknown format {:?} (supported: csv)", v[0]),
        None => None,
    };
    let mut mismatch = None;
    if args.verify {
        let outcome = verify::verify(&args.files)?;
        if args.json {
            println!("{}", outcome.to_json());
        } else {
            println!("{}", outcome.describe());
        }
        if !outcome.ok() {
            mismatch = Some(outcome.describe());
        }
    }
    let summary = args.summary || (!args.verify && args.plot.is_none() && export_dir.is_none());
    if summary || args.plot.is_some() || export_dir.is_some() {
        let mut stats = Stats::default();
        let mut csv = match &export_dir {
            Some(dir) => Some(CsvExport::create(dir)?),
            None => None,
        };
        let mut plot = args.plot.as_ref().map(|_| PlotData::default());
        let mut csv_err = None;
        stream(&args.files, &mut stats, |c, stats| {
            if let Some(x) = csv.as_mut() {
                if let Err(e) = x.cycle(c, stats.metadata.as_ref()) {
                    csv_err = Some(e);
                    return ControlFlow::Break(());
                }
            }
            if let Some(p) = plot.as_mut() {
                p.push(c);
            }
            ControlFlow::Continue(())
        })?;
        if let Some(e) = csv_err {
            return Err(e);
        }
        if let Some(x) = csv {
            x.finish(&stats)?;
        }
        if let (Some(p), Some(out)) = (plot, &args.plot) {
            p.draw(out, &stats)?;
        }
        if summary {
            if args.json {
                println!("{}", stats.to_json());
            } else {
                print!("{}", human_summary(&stats));
            }
        }
    }
    match mismatch {
        // After everything else asked for was written.
        Some(what) => {
            Err(CliError::new(exit_code::VERIFY_MISMATCH, "verify_mismatch", what).into())
        }
        None => Ok(ExitCode::SUCCESS),
    }
}
