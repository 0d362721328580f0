//! `armctl replay FILE...`: summarise, plot, export and re-verify recordings offline.
//!
//! Several files are read in the order given as one recording (the files of a rotated
//! recording, oldest first). Exit codes: 0 success; 1 error (unreadable file, bad arguments);
//! 2 `--verify` found a cycle whose recomputed command differs from the recorded one.

use std::fmt::Write as _;
use std::fs::File;
use std::io::{BufWriter, IsTerminal, Write};
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{bail, Context, Result};
use armd_core::model::{robot_by_name, RobotModel, RobotVisitor};
use armd_core::record::resim::{RecordedSetup, Replayed, Resim};
use armd_core::record::{event_kind, CycleRecord, RecordEvent, RecordingMetadata};
use clap::Args;
use serde_json::json;

use crate::plot::{plot_panels, Panel, Series};
use crate::recording::{read_recording, ReadReport, RecordingItem};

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
}

/// Everything the summary reports, accumulated while streaming.
#[derive(Default)]
struct Stats {
    metadata: Option<RecordingMetadata>,
    cycles: u64,
    first: Option<CycleRecord>,
    last: Option<CycleRecord>,
    gaps: u64,
    gap_list: Vec<(u64, u64)>,
    deadline_misses: u64,
    stale: u64,
    clamped: u64,
    rate_limited: u64,
    fault_hold: u64,
    joint_err_sq: f64,
    joint_err_n: u64,
    joint_err_max: f64,
    task_err_sq: f64,
    task_err_n: u64,
    task_err_max: f64,
    switches: Vec<(u64, u8, u8)>,
    events: Vec<RecordEvent>,
    recorder_drops: u64,
    wake_ns: Vec<u32>,
    compute_ns: Vec<u32>,
    reports: Vec<ReadReport>,
}

impl Stats {
    fn add(&mut self, r: &CycleRecord) {
        if let Some(prev) = &self.last {
            if r.cycle > prev.cycle + 1 {
                self.gaps += r.cycle - prev.cycle - 1;
                if self.gap_list.len() < 20 {
                    self.gap_list.push((prev.cycle + 1, r.cycle - 1));
                }
            }
            if r.controller != prev.controller {
                self.switches.push((r.cycle, prev.controller, r.controller));
            }
        }
        self.first.get_or_insert(*r);
        self.last = Some(*r);
        self.cycles += 1;
        let f = r.flags;
        // Deadlines missed (periods without a cycle), the same count as the status's
        // `deadline_misses` (docs/runtime.md); recordings without the per-cycle count give
        // one per flagged cycle.
        self.deadline_misses += u64::from(r.deadline_misses);
        self.stale += u64::from(f & CycleRecord::FLAG_STALE_STATE != 0);
        self.clamped += u64::from(f & CycleRecord::FLAG_TORQUE_CLAMPED != 0);
        self.rate_limited += u64::from(f & CycleRecord::FLAG_TORQUE_RATE_LIMITED != 0);
        self.fault_hold += u64::from(f & CycleRecord::FLAG_FAULT_HOLD != 0);
        let n = r.dof as usize;
        if r.q_des[..n].iter().all(|v| v.is_finite()) {
            let e2: f64 = (0..n).map(|i| (r.q_des[i] - r.q[i]).powi(2)).sum();
            self.joint_err_sq += e2;
            self.joint_err_n += 1;
            self.joint_err_max = self.joint_err_max.max(e2.sqrt());
        }
        let te = r.diagnostics.task_error;
        if te.is_finite() {
            self.task_err_sq += te * te;
            self.task_err_n += 1;
            self.task_err_max = self.task_err_max.max(te);
        }
        self.wake_ns.push(r.wake_latency_ns);
        self.compute_ns.push(r.compute_ns);
    }

    fn controller_name(&self, i: u8) -> String {
        self.metadata
            .as_ref()
            .and_then(|m| m.controllers.get(i as usize).cloned())
            .unwrap_or_else(|| format!("#{i}"))
    }

    fn duration_s(&self) -> f64 {
        match (&self.first, &self.last) {
            (Some(a), Some(b)) => {
                let period = self.metadata.as_ref().map_or(0, |m| m.period_ns);
                (b.t_ns - a.t_ns + period) as f64 * 1e-9
            }
            _ => 0.0,
        }
    }

    fn to_json(&self) -> serde_json::Value {
        fn pct(v: &mut [u32], p: f64) -> f64 {
            if v.is_empty() {
                return f64::NAN;
            }
            v.sort_unstable();
            let i = ((v.len() - 1) as f64 * p).round() as usize;
            v[i] as f64 * 1e-3
        }
        let mut wake = self.wake_ns.clone();
        let mut compute = self.compute_ns.clone();
        let rms = |sq: f64, n: u64| {
            if n == 0 {
                None
            } else {
                Some((sq / n as f64).sqrt())
            }
        };
        let count = |kind: &str| self.events.iter().filter(|e| e.kind == kind).count();
        let md = self.metadata.as_ref();
        json!({
            "files": self.reports.iter().map(|r| json!({
                "path": r.path.display().to_string(),
                "bytes": r.file_bytes,
                "cycles": r.cycles,
                "finished": r.finished,
                "warning": r.truncated,
                "incomplete_cycles": r.incomplete_cycles,
                "decode_errors": r.decode_errors,
            })).collect::<Vec<_>>(),
            "robot": md.map(|m| m.robot.clone()),
            "timing_mode": md.map(|m| m.timing_mode.clone()),
            "armd_version": md.map(|m| m.armd_version.clone()),
            "git_revision": md.map(|m| m.git_revision.clone()),
            "duration_s": self.duration_s(),
            "cycles": self.cycles,
            "first_cycle": self.first.map(|r| r.cycle),
            "last_cycle": self.last.map(|r| r.cycle),
            "drops": {
                "missing_cycles": self.gaps,
                "gaps": self.gap_list.iter().map(|(a, b)| json!([a, b])).collect::<Vec<_>>(),
                "recorder_drops_reported": self.recorder_drops,
            },
            "deadline_misses": self.deadline_misses,
            "stale_state_cycles": self.stale,
            "torque_clamped_cycles": self.clamped,
            "torque_rate_limited_cycles": self.rate_limited,
            "fault_hold_cycles": self.fault_hold,
            "tracking": {
                "joint_error_rms_rad": rms(self.joint_err_sq, self.joint_err_n),
                "joint_error_max_rad": if self.joint_err_n > 0 { Some(self.joint_err_max) } else { None },
                "task_error_rms_m": rms(self.task_err_sq, self.task_err_n),
                "task_error_max_m": if self.task_err_n > 0 { Some(self.task_err_max) } else { None },
            },
            "wake_latency_us": { "p50": pct(&mut wake, 0.5), "p99": pct(&mut wake, 0.99), "max": pct(&mut wake, 1.0) },
            "compute_us": { "p50": pct(&mut compute, 0.5), "p99": pct(&mut compute, 0.99), "max": pct(&mut compute, 1.0) },
            "switches": self.switches.iter().map(|(c, a, b)| json!({
                "cycle": c, "from": self.controller_name(*a), "to": self.controller_name(*b),
            })).collect::<Vec<_>>(),
            "faults": self.events.iter().filter(|e| e.kind == event_kind::FAULT).map(|e| json!({
                "cycle": e.cycle, "fault": e.detail,
            })).collect::<Vec<_>>(),
            "trajectories": {
                "accepted": count(event_kind::TRAJECTORY_ACCEPTED),
                "finished": count(event_kind::TRAJECTORY_FINISHED),
                "aborted": count(event_kind::TRAJECTORY_ABORTED),
            },
            "events": self.events.len(),
        })
    }
}

fn human_summary(s: &Stats) -> String {
    let j = s.to_json();
    let mut o = String::new();
    let md = s.metadata.as_ref();
    let _ = writeln!(
        o,
        "recording: {} file(s), robot {}, mode {}, armd {} ({})",
        s.reports.len(),
        md.map_or("?", |m| m.robot.as_str()),
        md.map_or("?", |m| m.timing_mode.as_str()),
        md.map_or("?", |m| m.armd_version.as_str()),
        md.map_or("?", |m| m.git_revision.as_str()),
    );
    let _ = writeln!(
        o,
        "duration:  {:.3} s, {} cycles ({} .. {})",
        s.duration_s(),
        s.cycles,
        s.first.map_or(0, |r| r.cycle),
        s.last.map_or(0, |r| r.cycle)
    );
    let _ = writeln!(
        o,
        "drops:     {} missing cycles in the recording, {} reported by the recorder",
        s.gaps, s.recorder_drops
    );
    let num = |v: &serde_json::Value, digits: usize| match v.as_f64() {
        Some(x) => format!("{x:.digits$}"),
        None => "-".to_owned(),
    };
    let w = &j["wake_latency_us"];
    let _ = writeln!(
        o,
        "timing:    {} deadline misses, wake latency p50 {} us p99 {} us max {} us",
        s.deadline_misses,
        num(&w["p50"], 1),
        num(&w["p99"], 1),
        num(&w["max"], 1)
    );
    let _ = writeln!(
        o,
        "guard:     {} clamped, {} rate-limited, {} fault-hold, {} stale-state cycles",
        s.clamped, s.rate_limited, s.fault_hold, s.stale
    );
    let t = &j["tracking"];
    let _ = writeln!(
        o,
        "tracking:  joint error rms {} rad max {} rad; task error rms {} m max {} m",
        num(&t["joint_error_rms_rad"], 6),
        num(&t["joint_error_max_rad"], 6),
        num(&t["task_error_rms_m"], 6),
        num(&t["task_error_max_m"], 6)
    );
    let _ = write!(o, "switches:  {}", s.switches.len());
    for (c, a, b) in s.switches.iter().take(10) {
        let _ = write!(
            o,
            "; cycle {c}: {} -> {}",
            s.controller_name(*a),
            s.controller_name(*b)
        );
    }
    let _ = writeln!(o);
    let faults: Vec<_> = s
        .events
        .iter()
        .filter(|e| e.kind == event_kind::FAULT)
        .collect();
    let _ = write!(o, "faults:    {}", faults.len());
    for e in faults.iter().take(10) {
        let _ = write!(o, "; cycle {}: {}", e.cycle, e.detail);
    }
    let _ = writeln!(o);
    for r in &s.reports {
        if let Some(w) = &r.truncated {
            let _ = writeln!(o, "warning:   {}: {w}", r.path.display());
        }
    }
    o
}

/// Progress on stderr, only when it is a terminal and the file is large.
fn progress_printer(path: &Path) -> impl FnMut(u64, u64) + '_ {
    let tty = std::io::stderr().is_terminal();
    move |read, total| {
        if tty && total > 8 << 20 {
            let pct = (read * 100).checked_div(total).unwrap_or(100);
            eprint!(
                "\r{}: {pct:3}% ({:.1}/{:.1} MB)",
                path.display(),
                read as f64 / 1e6,
                total as f64 / 1e6
            );
            if read >= total {
                eprintln!();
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
    let export_dir = match &args.export {
        Some(v) if v[0] == "csv" => Some(PathBuf::from(&v[1])),
        Some(v) => bail!("--export: unknown format {:?} (supported: csv)", v[0]),
        None => None,
    };
    let mut code = ExitCode::SUCCESS;
    if args.verify {
        let outcome = verify(&args.files)?;
        if args.json {
            println!("{}", outcome.to_json());
        } else {
            println!("{}", outcome.describe());
        }
        if outcome.mismatch.is_some() || outcome.unsupported.is_some() {
            code = ExitCode::from(2);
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
        stream(&args.files, &mut stats, |c, _| {
            if let Some(x) = csv.as_mut() {
                if let Err(e) = x.cycle(c) {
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
    Ok(code)
}

struct CsvExport {
    dir: PathBuf,
    cycles: BufWriter<File>,
    header_written: bool,
}

impl CsvExport {
    fn create(dir: &Path) -> Result<Self> {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        let path = dir.join("cycles.csv");
        let f = File::create(&path).with_context(|| format!("creating {}", path.display()))?;
        Ok(Self {
            dir: dir.to_owned(),
            cycles: BufWriter::new(f),
            header_written: false,
        })
    }

    fn cycle(&mut self, r: &CycleRecord) -> Result<()> {
        let n = r.dof as usize;
        let w = &mut self.cycles;
        if !self.header_written {
            self.header_written = true;
            let mut h = String::from("cycle,t_s,state_seq,controller,mode,region,flags");
            for name in [
                "q",
                "qd",
                "tau_measured",
                "q_des",
                "qd_des",
                "qdd_des",
                "tau_controller",
                "tau_command",
            ] {
                for i in 1..=n {
                    let _ = write!(h, ",{name}{i}");
                }
            }
            h.push_str(",ee_x,ee_y,ee_z,ee_qw,ee_qx,ee_qy,ee_qz,ee_des_x,ee_des_y,ee_des_z");
            h.push_str(",ee_des_qw,ee_des_qx,ee_des_qy,ee_des_qz,fx,fy,fz,nx,ny,nz");
            h.push_str(",ms1,ms2,gamma1,gamma2,gamma3,lambda,task_error,joint_error");
            h.push_str(",trajectory_id,trajectory_progress,wake_latency_us,compute_us");
            for name in ["task_twist_des", "task_accel_des"] {
                for i in 1..=6 {
                    let _ = write!(h, ",{name}{i}");
                }
            }
            h.push_str(",goal_kind");
            for name in ["goal_q", "goal_qd", "goal_qdd"] {
                for i in 1..=n {
                    let _ = write!(h, ",{name}{i}");
                }
            }
            h.push_str(",goal_x,goal_y,goal_z,goal_qw,goal_qx,goal_qy,goal_qz");
            for name in ["goal_twist", "goal_accel"] {
                for i in 1..=6 {
                    let _ = write!(h, ",{name}{i}");
                }
            }
            h.push_str(",trajectory_state,abort_reason");
            writeln!(w, "{h}")?;
        }
        let mut line = format!(
            "{},{},{},{},{},{},{}",
            r.cycle,
            r.t_ns as f64 * 1e-9,
            r.state_seq,
            r.controller,
            r.diagnostics.mode as u8,
            r.diagnostics.region as u8,
            r.flags
        );
        for arr in [
            &r.q,
            &r.qd,
            &r.tau_measured,
            &r.q_des,
            &r.qd_des,
            &r.qdd_des,
            &r.tau_controller,
            &r.tau_command,
        ] {
            for v in &arr[..n] {
                let _ = write!(line, ",{v}");
            }
        }
        let d = &r.diagnostics;
        for v in r
            .ee_position
            .iter()
            .chain(&r.ee_orientation)
            .chain(&r.ee_position_des)
            .chain(&r.ee_orientation_des)
            .chain(&r.wrench)
            .chain(&[d.ms1, d.ms2])
            .chain(&d.gamma)
            .chain(&[d.lambda, d.task_error, d.joint_error])
        {
            let _ = write!(line, ",{v}");
        }
        let _ = write!(
            line,
            ",{},{},{},{}",
            r.trajectory_id,
            r.trajectory_progress,
            r.wake_latency_ns as f64 * 1e-3,
            r.compute_ns as f64 * 1e-3
        );
        for v in r.task_twist_des.iter().chain(&r.task_accel_des) {
            let _ = write!(line, ",{v}");
        }
        let _ = write!(line, ",{}", r.goal_kind);
        for arr in [&r.goal_q, &r.goal_qd, &r.goal_qdd] {
            for v in &arr[..n] {
                let _ = write!(line, ",{v}");
            }
        }
        for v in r
            .goal_position
            .iter()
            .chain(&r.goal_orientation)
            .chain(&r.goal_twist)
            .chain(&r.goal_accel)
        {
            let _ = write!(line, ",{v}");
        }
        // Empty for recordings made before the state was recorded.
        let state = r.trajectory_state.map_or("", |s| s.name());
        let _ = write!(line, ",{state},{}", r.abort_reason.name());
        writeln!(w, "{line}")?;
        Ok(())
    }

    fn finish(mut self, stats: &Stats) -> Result<()> {
        self.cycles.flush()?;
        let path = self.dir.join("events.csv");
        let mut w = BufWriter::new(
            File::create(&path).with_context(|| format!("creating {}", path.display()))?,
        );
        writeln!(w, "cycle,t_s,kind,detail")?;
        for e in &stats.events {
            let detail = e.detail.replace('"', "\"\"");
            writeln!(
                w,
                "{},{},{},\"{detail}\"",
                e.cycle,
                e.t_ns as f64 * 1e-9,
                e.kind
            )?;
        }
        w.flush()?;
        Ok(())
    }
}

/// Plot series, decimated to at most [`PlotData::MAX_POINTS`] samples while streaming.
#[derive(Default)]
struct PlotData {
    seen: u64,
    stride: u64,
    all: Vec<CycleRecord>,
}

impl PlotData {
    const MAX_POINTS: usize = 4000;

    fn push(&mut self, r: &CycleRecord) {
        if self.stride == 0 {
            self.stride = 1;
        }
        if self.seen % self.stride == 0 {
            self.all.push(*r);
            if self.all.len() >= 2 * Self::MAX_POINTS {
                // Halve the resolution: keep every other sample, double the stride.
                let kept: Vec<CycleRecord> = self.all.iter().step_by(2).copied().collect();
                self.all = kept;
                self.stride *= 2;
            }
        }
        self.seen += 1;
    }

    fn draw(&self, out: &Path, stats: &Stats) -> Result<()> {
        if self.all.is_empty() {
            bail!("--plot: the recording has no cycles");
        }
        let n = self.all[0].dof as usize;
        let t0 = self.all[0].t_ns;
        let t: Vec<f64> = self
            .all
            .iter()
            .map(|r| (r.t_ns - t0) as f64 * 1e-9)
            .collect();
        let col = |f: &dyn Fn(&CycleRecord) -> f64| self.all.iter().map(f).collect::<Vec<f64>>();
        let mut q = Panel::new("joint positions (solid measured, dashed desired)", "rad");
        let mut err = Panel::new("tracking error", "rad / m");
        let mut tau = Panel::new("commanded torque", "N m");
        for i in 0..n {
            q = q.with(Series::solid(format!("q{}", i + 1), col(&|r| r.q[i])));
            q = q.with(Series::dashed(
                format!("q{}_des", i + 1),
                col(&|r| r.q_des[i]),
            ));
            err = err.with(Series::solid(
                format!("e{}", i + 1),
                col(&|r| r.q_des[i] - r.q[i]),
            ));
            tau = tau.with(Series::solid(
                format!("tau{}", i + 1),
                col(&|r| r.tau_command[i]),
            ));
        }
        err = err.with(Series::dashed(
            "task |e|",
            col(&|r| r.diagnostics.task_error),
        ));
        let ctl = Panel::new("controller", "")
            .with(Series::solid(
                "controller index",
                col(&|r| r.controller as f64),
            ))
            .with(Series::solid(
                "mode",
                col(&|r| r.diagnostics.mode as u8 as f64),
            ))
            .with(Series::dashed("ms1", col(&|r| r.diagnostics.ms1)))
            .with(Series::dashed("ms2", col(&|r| r.diagnostics.ms2)));
        let title = format!(
            "{} ({} cycles, {} deadline misses, {} missing)",
            stats
                .reports
                .first()
                .map_or(String::new(), |r| r.path.display().to_string()),
            stats.cycles,
            stats.deadline_misses,
            stats.gaps
        );
        plot_panels(out, &title, &t, &[q, err, tau, ctl], 1400, 320)
            .with_context(|| format!("--plot {}", out.display()))?;
        Ok(())
    }
}

/// What `--verify` found.
struct VerifyOutcome {
    checked: u64,
    skipped_stale: u64,
    first_cycle: Option<u64>,
    timing_mode: String,
    /// (cycle, joint, recorded, recomputed)
    mismatch: Option<(u64, usize, f64, f64)>,
    /// (cycle, why) when a cycle cannot be re-run from what is recorded.
    unsupported: Option<(u64, String)>,
    warnings: Vec<String>,
}

impl VerifyOutcome {
    fn describe(&self) -> String {
        let mut o = String::new();
        for w in &self.warnings {
            let _ = writeln!(o, "warning: {w}");
        }
        match (&self.mismatch, &self.unsupported) {
            (Some((c, j, rec, re)), _) => {
                let _ = write!(
                    o,
                    "verify: FAILED at cycle {c}: joint {} torque recorded {rec:e} N m, recomputed {re:e} N m \
                     (difference {:e}); {} cycles agreed before it",
                    j + 1,
                    re - rec,
                    self.checked
                );
            }
            (None, Some((c, why))) => {
                let _ = write!(
                    o,
                    "verify: cannot verify cycle {c}: {why}; {} cycles agreed before it",
                    self.checked
                );
            }
            (None, None) => {
                let exact = if self.timing_mode == "fast" {
                    "bit-exact"
                } else {
                    "bit-exact (realtime recording)"
                };
                let _ = write!(
                    o,
                    "verify: OK, {} cycles re-run {exact} ({} stale-state cycles not stepped)",
                    self.checked, self.skipped_stale
                );
            }
        }
        o
    }

    fn to_json(&self) -> serde_json::Value {
        json!({
            "ok": self.mismatch.is_none() && self.unsupported.is_none(),
            "checked_cycles": self.checked,
            "stale_cycles_skipped": self.skipped_stale,
            "first_cycle": self.first_cycle,
            "timing_mode": self.timing_mode,
            "mismatch": self.mismatch.map(|(c, j, rec, re)| json!({
                "cycle": c, "joint": j + 1, "recorded": rec, "recomputed": re,
            })),
            "unsupported": self.unsupported.as_ref().map(|(c, why)| json!({ "cycle": c, "why": why })),
            "warnings": self.warnings,
        })
    }
}

fn verify(files: &[PathBuf]) -> Result<VerifyOutcome> {
    // The metadata of the first file says how to rebuild the controllers.
    let mut metadata = None;
    read_recording(
        &files[0],
        |item| match item {
            RecordingItem::Metadata(m) => {
                metadata = Some(m.clone());
                ControlFlow::Break(())
            }
            _ => ControlFlow::Continue(()),
        },
        |_, _| {},
    )?;
    let md =
        metadata.with_context(|| format!("{}: no armd metadata record", files[0].display()))?;
    let setup = RecordedSetup::from_toml(&md.config_toml)
        .with_context(|| files[0].display().to_string())?;
    let robot = robot_by_name(&md.robot)
        .map_err(|e| anyhow::anyhow!("robot: {e}"))
        .with_context(|| format!("recorded robot {:?}", md.robot))?;
    robot.visit(Verify {
        files,
        setup: &setup,
        md,
    })
}

/// [`verify_n`] for the recorded robot's joint count.
struct Verify<'a> {
    files: &'a [PathBuf],
    setup: &'a RecordedSetup,
    md: RecordingMetadata,
}

impl RobotVisitor for Verify<'_> {
    type Output = Result<VerifyOutcome>;

    fn visit<const N: usize>(self, model: &dyn RobotModel<N>) -> Self::Output {
        verify_n::<N>(self.files, model, self.setup, self.md)
    }
}

/// Re-runs the recorded controllers on the recorded inputs ([`Resim`]), reporting the first
/// cycle that differs or cannot be re-run.
fn verify_n<const N: usize>(
    files: &[PathBuf],
    model: &dyn RobotModel<N>,
    setup: &RecordedSetup,
    md: RecordingMetadata,
) -> Result<VerifyOutcome> {
    let mut resim = Resim::<N>::new(setup, &md.controllers)?;
    let mut out = VerifyOutcome {
        checked: 0,
        skipped_stale: 0,
        first_cycle: None,
        timing_mode: md.timing_mode.clone(),
        mismatch: None,
        unsupported: None,
        warnings: Vec::new(),
    };
    if md.timing_mode != "fast" {
        out.warnings.push(format!(
            "{} recording: the controller is re-run on the inputs it actually received, so \
             agreement is expected here too (bit-exactness is only promised for fast mode)",
            md.timing_mode
        ));
    }
    let mut warned_no_goal = false;
    let mut stats = Stats::default();
    stream(files, &mut stats, |r, _| {
        if out.first_cycle.is_none() {
            out.first_cycle = Some(r.cycle);
            if r.cycle != 0 {
                out.warnings.push(format!(
                    "the recording starts at cycle {}: controller state before it is unknown, \
                     verify assumes the controller was reset there",
                    r.cycle
                ));
            }
        }
        let replayed = match resim.cycle(model, r) {
            Ok(Replayed::Stale) => {
                out.skipped_stale += 1;
                return ControlFlow::Continue(());
            }
            Ok(replayed) => replayed,
            Err(why) => {
                out.unsupported = Some((r.cycle, why.to_string()));
                return ControlFlow::Break(());
            }
        };
        if !r.goal_recorded() && !warned_no_goal {
            warned_no_goal = true;
            out.warnings.push(format!(
                "cycle {}: no goal and no reset flags recorded (an older recording): the \
                 reference is passed as the goal, and controllers are reset only at the \
                 first cycle and at switches",
                r.cycle
            ));
        }
        match replayed {
            Replayed::Differs {
                joint,
                recorded,
                recomputed,
            } => {
                out.mismatch = Some((r.cycle, joint, recorded, recomputed));
                ControlFlow::Break(())
            }
            _ => {
                out.checked += 1;
                ControlFlow::Continue(())
            }
        }
    })?;
    Ok(out)
}

#[cfg(test)]
mod deadline_miss_tests {
    use super::*;

    #[test]
    fn deadline_misses_sum_the_per_cycle_count_not_the_flagged_cycles() {
        let mut stats = Stats::default();
        for (cycle, misses) in [(0u64, 0u32), (1, 3), (2, 0), (3, 1)] {
            stats.add(&CycleRecord {
                cycle,
                dof: 6,
                deadline_misses: misses,
                flags: if misses > 0 {
                    CycleRecord::FLAG_DEADLINE_MISS
                } else {
                    0
                },
                ..Default::default()
            });
        }
        assert_eq!(stats.deadline_misses, 4);
    }
}
