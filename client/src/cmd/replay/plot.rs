//! `--plot OUT.png`: joint tracking, errors, torques and controller state over time.

use std::path::Path;

use anyhow::{bail, Context, Result};
use armd_core::record::CycleRecord;

use super::summary::Stats;
use crate::plot::{plot_panels, Panel, Series};

/// Plot series, decimated to at most [`PlotData::MAX_POINTS`] samples while streaming.
#[derive(Default)]
pub(super) struct PlotData {
    seen: u64,
    stride: u64,
    all: Vec<CycleRecord>,
}

impl PlotData {
    const MAX_POINTS: usize = 4000;

    pub(super) fn push(&mut self, r: &CycleRecord) {
        if self.stride == 0 {
            self.stride = 1;
        }
        if self.seen.is_multiple_of(self.stride) {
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

    pub(super) fn draw(&self, out: &Path, stats: &Stats) -> Result<()> {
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
