//! `[rt]` of armd-plant: the plant's step thread as a real-time peer of the daemon's loop.
//!
//! A robot driver in the plant's place runs at real-time priority on a host configured for it;
//! the simulator does the same so that the daemon's loop and its plant are measured as they
//! would run: the step thread pinned to `cpu` (default 0, the daemon's housekeeping CPU, never
//! the loop's), SCHED_FIFO at `priority` (default 70, below the loop's 80), its memory locked,
//! and the CPU idle-latency request held. Driven faster than real time (a fast-mode daemon
//! answering within the spin window) it spins, and a spinning thread must not be SCHED_FIFO
//! (it would starve its CPU): it then runs at normal priority until the answers slow down
//! again (docs/runtime.md, "armd-plant").

use armd_ipc::config_file::{check_int, OutOfRange};
use armd_ipc::rt::{cpu_count, RtSettings};
use serde::Deserialize;

#[derive(Clone, Debug, PartialEq, Eq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PlantRtConfig {
    /// CPU the step thread is pinned to (`-1` = no pinning).
    pub cpu: i32,
    /// SCHED_FIFO priority of the step thread (1..99), below the daemon loop's.
    pub priority: i32,
    /// Lock the process's memory (mapped now, not later allocations) before stepping.
    pub mlockall: bool,
    /// Refuse to start without the full real-time set-up (also `--strict-rt`).
    pub strict: bool,
    /// CPU idle-latency request held on `/dev/cpu_dma_latency`, us (`-1` = none).
    pub cpu_dma_latency_us: i32,
}

impl Default for PlantRtConfig {
    fn default() -> Self {
        Self {
            cpu: 0,
            priority: 70,
            mlockall: true,
            strict: false,
            cpu_dma_latency_us: 0,
        }
    }
}

impl PlantRtConfig {
    /// The ranges: `rt.cpu` an existing CPU or -1, `rt.priority` 1..=99,
    /// `rt.cpu_dma_latency_us` -1..=2000000000.
    pub fn validate(&self) -> Result<(), OutOfRange> {
        check_int(
            "rt.cpu",
            self.cpu,
            -1,
            cpu_count() as i32 - 1,
            " (-1: no pinning)",
        )?;
        check_int("rt.priority", self.priority, 1, 99, "")?;
        check_int(
            "rt.cpu_dma_latency_us",
            self.cpu_dma_latency_us,
            -1,
            armd_ipc::cpu_latency::MAX_US,
            " us (-1: none)",
        )
    }

    /// The step thread's settings.
    pub fn settings(&self) -> RtSettings {
        RtSettings {
            cpu: self.cpu,
            priority: self.priority,
            mlockall: self.mlockall,
            cpu_dma_latency_us: (self.cpu_dma_latency_us >= 0).then_some(self.cpu_dma_latency_us),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_core_0_priority_70_below_the_loop() {
        let d = PlantRtConfig::default();
        assert_eq!(
            (d.cpu, d.priority, d.mlockall, d.strict),
            (0, 70, true, false)
        );
        assert_eq!(d.settings().cpu_dma_latency_us, Some(0));
        d.validate().unwrap();
    }

    #[test]
    fn out_of_range_values_are_named() {
        let bad = PlantRtConfig {
            priority: 0,
            ..Default::default()
        };
        assert_eq!(
            bad.validate().unwrap_err().to_string(),
            "rt.priority: must be in 1..=99, got 0"
        );
        let bad = PlantRtConfig {
            cpu: 4096,
            ..Default::default()
        };
        assert_eq!(
            bad.validate().unwrap_err().to_string(),
            format!(
                "rt.cpu: must be in -1..={} (-1: no pinning), got 4096",
                cpu_count() - 1
            )
        );
        let bad = PlantRtConfig {
            cpu_dma_latency_us: -7,
            ..Default::default()
        };
        assert_eq!(
            bad.validate().unwrap_err().to_string(),
            "rt.cpu_dma_latency_us: must be in -1..=2000000000 us (-1: none), got -7"
        );
    }
}
