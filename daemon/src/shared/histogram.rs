//! Allocation-free, lock-free latency histogram shared between the loop (writer) and the
//! status thread (reader).
//!
//! 1 us bins up to 10 ms plus an overflow bin, and the exact maximum. The loop increments one
//! relaxed atomic per sample; percentiles are computed by the reader.

use std::sync::atomic::{AtomicU32, AtomicU64, Ordering};

use armd_core::wire::Percentiles;

/// Bins of 1 us; samples at or beyond the last bin land in the overflow bin.
pub const BINS: usize = 10_000;

pub struct Histogram {
    bins: Box<[AtomicU32]>,
    overflow: AtomicU64,
    count: AtomicU64,
    max_ns: AtomicU64,
}

impl Default for Histogram {
    fn default() -> Self {
        Self::new()
    }
}

impl Histogram {
    /// Allocates the bins (do this before the loop starts).
    pub fn new() -> Self {
        Self {
            bins: (0..BINS).map(|_| AtomicU32::new(0)).collect(),
            overflow: AtomicU64::new(0),
            count: AtomicU64::new(0),
            max_ns: AtomicU64::new(0),
        }
    }

    /// Record one sample, ns. Wait-free, no allocation.
    pub fn record(&self, ns: u64) {
        let bin = (ns / 1000) as usize;
        if bin < BINS {
            self.bins[bin].fetch_add(1, Ordering::Relaxed);
        } else {
            self.overflow.fetch_add(1, Ordering::Relaxed);
        }
        self.count.fetch_add(1, Ordering::Relaxed);
        self.max_ns.fetch_max(ns, Ordering::Relaxed);
    }

    pub fn count(&self) -> u64 {
        self.count.load(Ordering::Relaxed)
    }

    /// The smallest bin upper edge (ns) below which at least fraction `p` of the samples lie.
    /// Percentiles are therefore quantised up to 1 us (conservative).
    fn percentile(&self, counts: &[u32], total: u64, p: f64) -> u64 {
        if total == 0 {
            return 0;
        }
        let target = ((total as f64) * p).ceil().max(1.0) as u64;
        let mut acc = 0u64;
        for (i, c) in counts.iter().enumerate() {
            acc += *c as u64;
            if acc >= target {
                return (i as u64 + 1) * 1000;
            }
        }
        self.max_ns.load(Ordering::Relaxed)
    }

    /// p50 / p99 / p99.9 / max, ns (percentiles capped at the exact maximum). Called from the
    /// status thread; `scratch` must have [`BINS`] entries (reused, so no allocation per call).
    pub fn percentiles(&self, scratch: &mut [u32]) -> Percentiles {
        let mut total = self.overflow.load(Ordering::Relaxed);
        for (s, b) in scratch.iter_mut().zip(self.bins.iter()) {
            *s = b.load(Ordering::Relaxed);
            total += *s as u64;
        }
        let max = self.max_ns.load(Ordering::Relaxed);
        let sat = |v: u64| v.min(max).min(u32::MAX as u64) as u32;
        Percentiles {
            p50: sat(self.percentile(scratch, total, 0.5)),
            p99: sat(self.percentile(scratch, total, 0.99)),
            p999: sat(self.percentile(scratch, total, 0.999)),
            max: max.min(u32::MAX as u64) as u32,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentiles_of_a_known_distribution() {
        let h = Histogram::new();
        // 1000 samples: 1..=1000 us.
        for us in 1..=1000u64 {
            h.record(us * 1000 - 500);
        }
        let mut scratch = vec![0; BINS];
        let p = h.percentiles(&mut scratch);
        assert_eq!(p.p50, 500_000);
        assert_eq!(p.p99, 990_000);
        assert_eq!(p.p999, 999_000);
        assert_eq!(p.max, 999_500);
    }

    #[test]
    fn overflow_and_empty() {
        let h = Histogram::new();
        let mut scratch = vec![0; BINS];
        assert_eq!(h.percentiles(&mut scratch), Percentiles::default());
        h.record(50_000_000);
        let p = h.percentiles(&mut scratch);
        assert_eq!(p.max, 50_000_000);
        assert_eq!(p.p50, 50_000_000);
    }
}
