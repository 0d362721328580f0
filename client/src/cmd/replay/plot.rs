//! `--plot OUT.png`: joint tracking, errors, torques and controller state over time; for the
//! planar `hyriso` also `OUT-planar.png`, the x-y figure of [`crate::planar_plot`].

use std::path::Path;

use anyhow::{bail, Context, Result};
use armd_core::control::registry::{HyrisoConfig, HYRISO_ROBOT};
use armd_core::model::JVec;
use armd_core::record::resim::RecordedSetup;
use armd_core::record::{event_kind, obstacles_of_event, CycleRecord};
use armd_core::wire::Obstacle;

use super::summary::Stats;
use crate::planar_plot::{hyriso_view, planar_path, plot_planar};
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
        let robot = stats.metadata.as_ref().map_or("", |m| m.robot.as_str());
        if robot == HYRISO_ROBOT && n == 6 {
            self.draw_planar(&planar_path(out), &title, stats)?;
        }
        Ok(())
    }

    /// The planar robot's x-y figure (issue 13): tip path (the model's FK of the measured q)
    /// against the reference (the recorded desired tip), the shape at a few instants and
    /// every obstacle the recording had (configured, then each `obstacles_set` event's).
    fn draw_planar(&self, path: &Path, title: &str, stats: &Stats) -> Result<()> {
        let t0 = self.all[0].t_ns;
        let samples: Vec<(f64, JVec<6>, [f64; 2])> = self
            .all
            .iter()
            .map(|r| {
                (
                    (r.t_ns - t0) as f64 * 1e-9,
                    JVec::<6>::from_column_slice(&r.q[..6]),
                    [r.ee_position_des[0], r.ee_position_des[1]],
                )
            })
            .collect();
        let view = hyriso_view(format!("{title}: x-y"), &samples, recorded_obstacles(stats));
        plot_planar(path, &view, 900).with_context(|| format!("--plot {}", path.display()))?;
        Ok(())
    }
}

/// The obstacles a recording had: `[controllers.hyriso.subtasks] obstacles` of its
/// configuration, then those of its `obstacles_set` events, each once.
fn recorded_obstacles(stats: &Stats) -> Vec<Obstacle> {
    let mut out: Vec<Obstacle> = Vec::new();
    let configured = stats
        .metadata
        .as_ref()
        .and_then(|m| RecordedSetup::from_toml(&m.config_toml).ok())
        .and_then(|s| s.controllers.extra.get("hyriso").cloned())
        .and_then(|v| v.try_into::<HyrisoConfig>().ok())
        .map(|c| c.subtasks.obstacles)
        .unwrap_or_default();
    let evented = stats
        .events
        .iter()
        .filter(|e| e.kind == event_kind::OBSTACLES_SET)
        .filter_map(|e| obstacles_of_event(&e.detail).ok());
    let all = configured
        .iter()
        .map(|o| Obstacle::new(o[0], o[1], o[2], o[3]))
        .chain(evented.flat_map(|set| set.as_slice().to_vec()));
    for o in all {
        if !out.contains(&o) {
            out.push(o);
        }
    }
    out
}
