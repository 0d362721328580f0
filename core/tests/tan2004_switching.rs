//! The discrete layer of Tan, Xi & Wang (2004): the max-plus switching functions against a
//! full truth table, and the dwell region's claim that it stops chattering.

use armd_core::control::tan2004::{Switching, Tan2004Params};
use armd_core::control::Region;

/// Expected (ms1, ms2) from the paper's definitions, written out with plain comparisons:
/// ms1 = 1 iff some |γ| < ε; ms2 = 1 iff some |γ| < μ, or ms2(t-) = 1 and some |γ| < μ + δ.
fn reference(p: &Tan2004Params, g: [f64; 3], prev: bool) -> (f64, f64) {
    let ms1 = (0..3).any(|k| g[k].abs() < p.eps[k]);
    let enter = (0..3).any(|k| g[k].abs() < p.mu[k]);
    let stay = prev && (0..3).any(|k| g[k].abs() < p.mu[k] + p.delta[k]);
    (ms1 as u8 as f64, (enter || stay) as u8 as f64)
}

#[test]
fn max_plus_switching_matches_the_truth_table_over_all_conditions() {
    let p = Tan2004Params::default();
    // Per condition: a value in each band (Ω2, dwell, Ω1, Ω0) plus the exact thresholds.
    let bands = |k: usize| {
        let (mu, md, eps) = (p.mu[k], p.mu[k] + p.delta[k], p.eps[k]);
        [
            0.0,
            0.5 * mu,
            mu,
            0.5 * (mu + md),
            md,
            0.5 * (md + eps),
            eps,
            1.5 * eps,
            -0.5 * mu,
            -(mu + md) / 2.0,
        ]
    };
    let mut rows = 0;
    for &b in &bands(0) {
        for &i in &bands(1) {
            for &w in &bands(2) {
                for prev in [false, true] {
                    let g = [b, i, w];
                    let mut s = Switching::new(&p);
                    // Prime the memory: a state deep in Ω2 then (if prev = 0) one far away.
                    s.update(&[0.0; 3]);
                    if !prev {
                        s.update(&[1.0; 3]);
                    }
                    let d = s.evaluate(&g);
                    let (ms1, ms2) = reference(&p, g, prev);
                    assert_eq!((d.ms1, d.ms2), (ms1, ms2), "gamma {g:?}, ms2(t-) = {prev}");
                    let region = if ms2 > 0.5 {
                        Region::Omega2
                    } else if ms1 > 0.5 {
                        Region::Omega1
                    } else {
                        Region::Omega0
                    };
                    assert_eq!(d.region, region);
                    rows += 1;
                }
            }
        }
    }
    assert_eq!(rows, 2000);
}

/// A singular condition that crosses μ slowly while jittering (sensor noise, vibration):
/// deterministic pseudo-noise of ±`noise` on a ramp 0.2 -> 0 -> 0.2.
fn noisy_crossing(noise: f64) -> impl Iterator<Item = f64> {
    let n = 4000;
    (0..n).map(move |k| {
        let s = k as f64 / n as f64;
        let ramp = 0.2 * (2.0 * s - 1.0).abs();
        let jitter = noise * ((k as f64 * 1.7).sin() * (k as f64 * 0.31).cos());
        ramp + jitter
    })
}

fn switches(p: &Tan2004Params, noise: f64) -> usize {
    let mut s = Switching::new(p);
    let mut prev = 0.0;
    let mut count = 0;
    for g in noisy_crossing(noise) {
        let d = s.update(&[g, 0.5, 0.9]);
        if d.ms2 != prev {
            count += 1;
        }
        prev = d.ms2;
    }
    count
}

#[test]
fn dwell_region_keeps_switches_to_two_per_crossing() {
    let p = Tan2004Params::default();
    // Jitter of ±0.015 around mu_b = 0.08 with the paper's dwell delta = 0.04: in once, out once.
    assert_eq!(switches(&p, 0.015), 2);
    // Without the dwell band the same signal chatters.
    let no_dwell = Tan2004Params {
        delta: [1e-9; 3],
        ..p
    };
    assert!(
        switches(&no_dwell, 0.015) > 10,
        "{}",
        switches(&no_dwell, 0.015)
    );
}
