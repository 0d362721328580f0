//! State the loop shares with the non-real-time threads, lock-free.
//!
//! The loop is the only writer of everything here except `stop` and the torque-step window,
//! which the status thread resets by swapping in zero.

use std::sync::atomic::{AtomicBool, AtomicU32, AtomicU64, Ordering};
use std::sync::Arc;

use armd_core::wire::Status;

use crate::histogram::Histogram;
use crate::seqlock::SeqLock;

pub struct Shared {
    /// The loop's latest status (timing percentiles are filled in by the status thread).
    pub status: SeqLock<Status>,
    pub wake_latency: Histogram,
    pub compute: Histogram,
    pub cycle: Histogram,
    /// Largest per-cycle torque change since the status thread last took it, as `f64` bits
    /// (non-negative floats order like their bit patterns, so `fetch_max` works).
    torque_step_max_bits: AtomicU64,
    /// Incremented by the loop every cycle, including cycles spent waiting for a plant: the
    /// watchdog pets systemd only while this moves.
    pub heartbeat: AtomicU64,
    /// Set once the first joint state arrived and the loop controls the robot.
    pub ready: AtomicBool,
    /// Ask the loop to hold and stop (SIGTERM/SIGINT).
    pub stop: AtomicBool,
    /// Set by the loop when it has exited.
    pub loop_done: AtomicBool,
    /// Cycle records the loop dropped because the recorder ring was full.
    pub recorder_drops: Arc<AtomicU64>,
    /// `Fault` bits raised outside the loop (`recorder_error` by the recorder thread,
    /// `safety_override` at start); the status thread ORs them into every status.
    pub external_faults: Arc<AtomicU32>,
}

impl Shared {
    pub fn new() -> Self {
        Self {
            status: SeqLock::new(Status::zeroed()),
            wake_latency: Histogram::new(),
            compute: Histogram::new(),
            cycle: Histogram::new(),
            torque_step_max_bits: AtomicU64::new(0),
            heartbeat: AtomicU64::new(0),
            ready: AtomicBool::new(false),
            stop: AtomicBool::new(false),
            loop_done: AtomicBool::new(false),
            recorder_drops: Arc::new(AtomicU64::new(0)),
            external_faults: Arc::new(AtomicU32::new(0)),
        }
    }

    pub fn note_torque_step(&self, step: f64) {
        if step.is_finite() && step > 0.0 {
            self.torque_step_max_bits
                .fetch_max(step.to_bits(), Ordering::Relaxed);
        }
    }

    /// The largest torque step since the previous call; resets the window.
    pub fn take_torque_step_max(&self) -> f64 {
        f64::from_bits(self.torque_step_max_bits.swap(0, Ordering::Relaxed))
    }

    pub fn stop_requested(&self) -> bool {
        self.stop.load(Ordering::Relaxed)
    }
}

impl Default for Shared {
    fn default() -> Self {
        Self::new()
    }
}
