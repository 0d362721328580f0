//! State the loop shares with the non-real-time threads, lock-free.
//!
//! The loop is the only writer of everything here except `stop` and the torque-step window,
//! which the status thread resets by swapping in zero, and `last_command` (the servers'; the
//! loop never touches it).

use std::sync::atomic::{AtomicBool, AtomicU32, AtomicU64, Ordering};
use std::sync::Arc;

use armd_core::wire::{LastCommand, Status};

pub mod histogram;
pub mod seqlock;

use crate::control_loop::state_screen::BadStateNote;
use histogram::Histogram;
use seqlock::SeqLock;

pub struct Shared {
    /// The loop's latest status (timing percentiles are filled in by the status thread).
    pub status: SeqLock<Status>,
    /// The status as the status thread last published it (its only writer), for the
    /// operators' socket.
    pub published: SeqLock<Status>,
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
    /// Torque commands the loop could not publish (the plant then holds the previous torque
    /// for a period); the status thread logs increases.
    pub command_publish_failures: AtomicU64,
    /// `Fault` bits raised outside the loop (`recorder_error` by the recorder thread,
    /// `safety_override` at start); the status thread ORs them into every status.
    pub external_faults: Arc<AtomicU32>,
    /// Unix time of the loop's time 0, ns, set once by the loop at its first cycle (0 until
    /// then); the recorder stamps every message with it plus the loop time.
    pub loop_epoch_unix_ns: Arc<AtomicU64>,
    /// The latest joint state the loop refused (`bad_state`), for the log outside the loop.
    pub bad_state: SeqLock<BadStateNote>,
    /// Fault bits as of the loop's previous cycle (the loop's own bookkeeping).
    fault_bits: AtomicU32,
    /// Per fault bit: how often it was raised / cleared. The loop counts every transition,
    /// so the status thread can log each one even when a fault comes and goes between two of
    /// its samples.
    fault_raised: [AtomicU64; 32],
    fault_cleared: [AtomicU64; 32],
    /// The last commanding request answered, with its client (written by the servers through
    /// `server::client_log`, read by the status thread). A lock, so the loop never touches it.
    pub last_command: std::sync::Mutex<LastCommand>,
}

/// How often fault `bit` has been raised and cleared so far.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FaultCounts {
    pub raised: u64,
    pub cleared: u64,
}

impl Shared {
    pub fn new() -> Self {
        Self {
            status: SeqLock::new(Status::zeroed()),
            published: SeqLock::new(Status::zeroed()),
            wake_latency: Histogram::new(),
            compute: Histogram::new(),
            cycle: Histogram::new(),
            torque_step_max_bits: AtomicU64::new(0),
            heartbeat: AtomicU64::new(0),
            ready: AtomicBool::new(false),
            stop: AtomicBool::new(false),
            loop_done: AtomicBool::new(false),
            recorder_drops: Arc::new(AtomicU64::new(0)),
            command_publish_failures: AtomicU64::new(0),
            external_faults: Arc::new(AtomicU32::new(0)),
            loop_epoch_unix_ns: Arc::new(AtomicU64::new(0)),
            bad_state: SeqLock::new(BadStateNote::default()),
            fault_bits: AtomicU32::new(0),
            fault_raised: [const { AtomicU64::new(0) }; 32],
            fault_cleared: [const { AtomicU64::new(0) }; 32],
            last_command: std::sync::Mutex::new(LastCommand::default()),
        }
    }

    /// The loop reports its fault bits after every cycle; transitions are counted (no
    /// allocation, no lock: a swap, and one increment per changed bit).
    pub fn note_faults(&self, bits: u32) {
        let previous = self.fault_bits.swap(bits, Ordering::Relaxed);
        let mut changed = previous ^ bits;
        while changed != 0 {
            let i = changed.trailing_zeros() as usize;
            changed &= changed - 1;
            let counter = if bits & (1 << i) != 0 {
                &self.fault_raised[i]
            } else {
                &self.fault_cleared[i]
            };
            counter.fetch_add(1, Ordering::Release);
        }
    }

    /// Transitions of the fault with bit mask `bit` (a single bit) so far.
    pub fn fault_counts(&self, bit: u32) -> FaultCounts {
        let i = bit.trailing_zeros() as usize;
        if i >= 32 {
            return FaultCounts::default();
        }
        FaultCounts {
            raised: self.fault_raised[i].load(Ordering::Acquire),
            cleared: self.fault_cleared[i].load(Ordering::Acquire),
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_fault_transition_is_counted() {
        let s = Shared::new();
        s.note_faults(0b001);
        s.note_faults(0b001);
        s.note_faults(0b100);
        s.note_faults(0b101);
        s.note_faults(0);
        assert_eq!(
            s.fault_counts(0b001),
            FaultCounts {
                raised: 2,
                cleared: 2
            }
        );
        assert_eq!(
            s.fault_counts(0b100),
            FaultCounts {
                raised: 1,
                cleared: 1
            }
        );
        assert_eq!(s.fault_counts(0b010), FaultCounts::default());
    }
}
