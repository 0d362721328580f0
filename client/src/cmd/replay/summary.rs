//! The summary of a recording (`--summary`, the default): statistics accumulated while the
//! cycles stream, printed as text or JSON.

// `write!` into a `String` cannot fail: the `let _ =` below drop an `Ok`.
use std::fmt::Write as _;

use armd_core::record::{controller_name, event_kind, CycleRecord, RecordEvent, RecordingMetadata};
use serde_json::json;

use crate::recording::ReadReport;

/// Everything the summary reports, accumulated while streaming.
#[derive(Default)]
pub(super) struct Stats {
    pub(super) metadata: Option<RecordingMetadata>,
    pub(super) cycles: u64,
    pub(super) first: Option<CycleRecord>,
    pub(super) last: Option<CycleRecord>,
    pub(super) gaps: u64,
    pub(super) gap_list: Vec<(u64, u64)>,
    pub(super) deadline_misses: u64,
    pub(super) stale: u64,
    pub(super) clamped: u64,
    pub(super) rate_limited: u64,
    pub(super) fault_hold: u64,
    pub(super) joint_err_sq: f64,
    pub(super) joint_err_n: u64,
    pub(super) joint_err_max: f64,
    pub(super) task_err_sq: f64,
    pub(super) task_err_n: u64,
    pub(super) task_err_max: f64,
    pub(super) switches: Vec<(u64, u8, u8)>,
    pub(super) events: Vec<RecordEvent>,
    pub(super) recorder_drops: u64,
    pub(super) wake_ns: Vec<u32>,
    pub(super) compute_ns: Vec<u32>,
    pub(super) reports: Vec<ReadReport>,
}

impl Stats {
    pub(super) fn add(&mut self, r: &CycleRecord) {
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
        controller_name(self.metadata.as_ref().map_or(&[], |m| &m.controllers), i)
    }

    pub(super) fn duration_s(&self) -> f64 {
        match (&self.first, &self.last) {
            (Some(a), Some(b)) => {
                let period = self.metadata.as_ref().map_or(0, |m| m.period_ns);
                (b.t_ns - a.t_ns + period) as f64 * 1e-9
            }
            _ => 0.0,
        }
    }

    pub(super) fn to_json(&self) -> serde_json::Value {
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
            "client_requests": self.events.iter().filter(|e| e.kind == event_kind::CLIENT_REQUEST).map(|e| json!({
                "cycle": e.cycle, "request": e.detail,
            })).collect::<Vec<_>>(),
            // Run-time obstacles (issue 13): each SetObstacles the loop applied.
            "obstacle_changes": self.events.iter().filter(|e| e.kind == event_kind::OBSTACLES_SET).map(|e| json!({
                "cycle": e.cycle, "obstacles": e.detail,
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

pub(super) fn human_summary(s: &Stats) -> String {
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
    // Run-time obstacles (issue 13), when the recording has any change.
    let obstacles: Vec<_> = s
        .events
        .iter()
        .filter(|e| e.kind == event_kind::OBSTACLES_SET)
        .collect();
    if !obstacles.is_empty() {
        let _ = write!(o, "obstacles: {} changes", obstacles.len());
        for e in obstacles.iter().take(10) {
            let _ = write!(o, "; cycle {}: {}", e.cycle, e.detail);
        }
        let _ = writeln!(o);
    }
    // Who commanded the arm (issue 17 §1.3): one line per request, the first 20.
    let requests: Vec<_> = s
        .events
        .iter()
        .filter(|e| e.kind == event_kind::CLIENT_REQUEST)
        .collect();
    let _ = writeln!(o, "clients:   {} commanding requests", requests.len());
    for e in requests.iter().take(20) {
        let _ = writeln!(o, "  cycle {}: {}", e.cycle, e.detail);
    }
    if requests.len() > 20 {
        let _ = writeln!(
            o,
            "  ... {} more (--json lists them all)",
            requests.len() - 20
        );
    }
    for r in &s.reports {
        if let Some(w) = &r.truncated {
            let _ = writeln!(o, "warning:   {}: {w}", r.path.display());
        }
    }
    o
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
