//! Deterministic sensor noise for fault injection (xorshift64*): Gaussian (Box-Muller) for the
//! joint sensors, uniform and bounded for the force sensor, so a noisy run can be reproduced
//! from its seed.

#[derive(Clone, Debug)]
pub struct Noise {
    state: u64,
    spare: Option<f64>,
}

impl Noise {
    pub fn new(seed: u64) -> Self {
        // Zero is a fixed point of xorshift; mix the seed so every seed works.
        Self {
            state: seed ^ 0x9E37_79B9_7F4A_7C15 | 1,
            spare: None,
        }
    }

    fn next_u64(&mut self) -> u64 {
        let mut x = self.state;
        x ^= x >> 12;
        x ^= x << 25;
        x ^= x >> 27;
        self.state = x;
        x.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }

    /// Uniform in (0, 1].
    fn uniform(&mut self) -> f64 {
        ((self.next_u64() >> 11) as f64 + 1.0) / (1u64 << 53) as f64
    }

    /// Uniform in `[-bound, bound]` (bounded: never beyond it, whatever the draw).
    pub fn uniform_bounded(&mut self, bound: f64) -> f64 {
        // uniform() is in (0, 1]: 2u - 1 is in (-1, 1].
        bound * (2.0 * self.uniform() - 1.0)
    }

    /// Standard normal sample.
    pub fn gaussian(&mut self) -> f64 {
        if let Some(s) = self.spare.take() {
            return s;
        }
        let (u1, u2) = (self.uniform(), self.uniform());
        let r = (-2.0 * u1.ln()).sqrt();
        let a = 2.0 * std::f64::consts::PI * u2;
        self.spare = Some(r * a.sin());
        r * a.cos()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bounded_uniform_noise_stays_within_its_bound_and_fills_it() {
        let mut n = Noise::new(3);
        let k = 200_000;
        let xs: Vec<f64> = (0..k).map(|_| n.uniform_bounded(0.5)).collect();
        assert!(xs.iter().all(|x| (-0.5..=0.5).contains(x)));
        let mean = xs.iter().sum::<f64>() / k as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / k as f64;
        // Uniform on [-a, a]: mean 0, variance a^2 / 3; the extremes are reached.
        assert!(mean.abs() < 0.005, "mean {mean}");
        assert!((var - 0.25 / 3.0).abs() < 0.002, "var {var}");
        let (lo, hi) = xs
            .iter()
            .fold((0.0f64, 0.0f64), |(lo, hi), x| (lo.min(*x), hi.max(*x)));
        assert!(lo < -0.499 && hi > 0.499, "{lo} {hi}");
        // The same seed gives the same draws.
        let mut a = Noise::new(11);
        let mut b = Noise::new(11);
        assert!((0..100).all(|_| a.uniform_bounded(2.0) == b.uniform_bounded(2.0)));
    }

    #[test]
    fn moments_are_standard_normal() {
        let mut n = Noise::new(7);
        let k = 200_000;
        let xs: Vec<f64> = (0..k).map(|_| n.gaussian()).collect();
        let mean = xs.iter().sum::<f64>() / k as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / k as f64;
        assert!(mean.abs() < 0.01, "mean {mean}");
        assert!((var - 1.0).abs() < 0.02, "var {var}");
    }
}
