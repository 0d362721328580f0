//! `--verify`: the recorded controllers re-run on the recorded inputs
//! (`armd_core::record::resim`), reporting the first cycle that differs or cannot be re-run.

// `write!` into a `String` cannot fail: the `let _ =` below drop an `Ok`.
use std::collections::VecDeque;
use std::fmt::Write as _;
use std::ops::ControlFlow;
use std::path::PathBuf;

use anyhow::{Context, Result};
use armd_core::model::{robot_by_name, RobotModel, RobotVisitor};
use armd_core::record::resim::{RecordedSetup, Replayed, Resim};
use armd_core::record::{event_kind, obstacles_of_event, RecordingMetadata};
use armd_core::wire::ObstacleSet;
use serde_json::json;

use super::stream;
use super::summary::Stats;
use crate::recording::{read_recording, RecordingItem};

/// What `--verify` found.
pub(super) struct VerifyOutcome {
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
    /// Every cycle agreed (none differed, none could not be re-run).
    pub(super) fn ok(&self) -> bool {
        self.mismatch.is_none() && self.unsupported.is_none()
    }

    pub(super) fn describe(&self) -> String {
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

    pub(super) fn to_json(&self) -> serde_json::Value {
        json!({
            "ok": self.ok(),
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

pub(super) fn verify(files: &[PathBuf]) -> Result<VerifyOutcome> {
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
    // Run-time obstacles (issue 13): each `obstacles_set` event is applied before the cycle
    // it names, as the loop applied the request before that cycle's step. The recorder writes
    // an event before its cycle's messages, so it has been read by the time that cycle is.
    let mut events_seen = 0usize;
    let mut obstacles: VecDeque<(u64, ObstacleSet)> = VecDeque::new();
    stream(files, &mut stats, |r, stats| {
        for ev in &stats.events[events_seen..] {
            if ev.kind != event_kind::OBSTACLES_SET {
                continue;
            }
            match obstacles_of_event(&ev.detail) {
                Ok(set) => obstacles.push_back((ev.cycle, set)),
                Err(why) => {
                    out.unsupported = Some((ev.cycle, why));
                    return ControlFlow::Break(());
                }
            }
        }
        events_seen = stats.events.len();
        while obstacles.front().is_some_and(|(c, _)| *c <= r.cycle) {
            if let Some((_, set)) = obstacles.pop_front() {
                resim.set_obstacles(&set);
            }
        }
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
