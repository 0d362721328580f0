//! The mapping between the loop's time and the system clock in a recording.
//!
//! The loop runs on its own time: CLOCK_MONOTONIC since its first cycle in realtime mode,
//! simulated time in fast mode. Viewers and ROS 2 tools expect Unix time, so every `log_time`,
//! `publish_time` and header stamp a recording writes is `epoch + loop time`, where the epoch
//! is the Unix time of loop time 0 (one anchor pair CLOCK_REALTIME/CLOCK_MONOTONIC read
//! together when the loop starts; metadata key `loop_epoch_unix_ns`). The loop time itself
//! stays in `/timing` (`loop_time_ns`), so replay re-runs the controllers on exactly the time
//! they saw. Files of older builds have no epoch: their stamps are the loop time.

/// Loop time <-> Unix time of one recording.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct LoopClock {
    /// Unix time of loop time 0, ns; None for recordings made before stamps were Unix time
    /// (their stamps are loop time).
    pub epoch_unix_ns: Option<u64>,
}

impl LoopClock {
    /// The clock of a recording whose loop time 0 was at `epoch_unix_ns`.
    pub fn with_epoch(epoch_unix_ns: u64) -> Self {
        Self {
            epoch_unix_ns: Some(epoch_unix_ns),
        }
    }

    /// The stamp written for loop time `loop_ns`.
    pub fn stamp(&self, loop_ns: u64) -> u64 {
        self.epoch_unix_ns
            .map_or(loop_ns, |e| e.saturating_add(loop_ns))
    }

    /// The loop time of a stamp read back (inverse of [`Self::stamp`]; a stamp before the
    /// epoch, which the recorder never writes, reads as 0).
    pub fn loop_time(&self, stamp_ns: u64) -> u64 {
        self.epoch_unix_ns
            .map_or(stamp_ns, |e| stamp_ns.saturating_sub(e))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stamps_are_epoch_plus_loop_time_and_read_back_exactly() {
        let c = LoopClock::with_epoch(1_766_000_000_123_456_789);
        for t in [0u64, 1, 999_999_999, 3_600_000_000_000] {
            assert_eq!(c.stamp(t), 1_766_000_000_123_456_789 + t);
            assert_eq!(c.loop_time(c.stamp(t)), t);
        }
    }

    #[test]
    fn files_without_an_epoch_keep_loop_time_stamps() {
        let c = LoopClock::default();
        assert_eq!(c.stamp(42), 42);
        assert_eq!(c.loop_time(42), 42);
    }
}
