//! The desired impedance (6) per joint and its factorisation (10).
//!
//! `K_d = M_d⁻¹ C_d`, `K_p = M_d⁻¹ G_d`, `K_f = M_d⁻¹` (9). With constant diagonal Λ, Ξ,
//! (10) reads `Λ + Ξ = K_d`, `ΞΛ = K_p`: per joint λ and ξ are the roots of
//! `s² − k_d s + k_p`, real and positive only when `k_d² ≥ 4 k_p` (ζ ≥ 1). An under-damped
//! impedance is refused (the spec's alternative, a non-factorised z, would no longer imply
//! w → 0). For an over-damped impedance Λ takes the larger root (the faster pole on the
//! position error in z = ė + Λe + l), Ξ the smaller (the estimator's pole): chosen, (10) is
//! symmetric in the two.

use super::error::Sharifi2015Error;
use crate::model::JVec;

/// Relative tolerance on `k_d² − 4 k_p` (a critically damped impedance typed in decimals,
/// e.g. cd = 4, md = 0.2, gd = 20, must not be refused for a rounding error).
const CRITICAL_TOLERANCE: f64 = 1e-9;

/// M_d, C_d, G_d and the derived diagonal matrices (as vectors).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Impedance<const N: usize> {
    /// M_d, kg m².
    pub md: JVec<N>,
    /// C_d, N m s/rad.
    pub cd: JVec<N>,
    /// G_d, N m/rad.
    pub gd: JVec<N>,
    /// K_d = C_d / M_d, 1/s.
    pub kd: JVec<N>,
    /// K_p = G_d / M_d, 1/s².
    pub kp: JVec<N>,
    /// K_f = 1 / M_d, 1/(kg m²).
    pub kf: JVec<N>,
    /// Λ of (10), 1/s.
    pub lambda: JVec<N>,
    /// Ξ of (10), 1/s.
    pub xi: JVec<N>,
}

impl<const N: usize> Impedance<N> {
    /// Factorise; values must be finite and > 0, and the impedance not under-damped.
    pub fn new(md: &JVec<N>, cd: &JVec<N>, gd: &JVec<N>) -> Result<Self, Sharifi2015Error> {
        for (key, v) in [("md", md), ("cd", cd), ("gd", gd)] {
            for (i, x) in v.iter().enumerate() {
                if !(x.is_finite() && *x > 0.0) {
                    return Err(Sharifi2015Error::OutOfRange {
                        key,
                        joint: i + 1,
                        range: "finite values > 0",
                        value: *x,
                    });
                }
            }
        }
        let kd = cd.component_div(md);
        let kp = gd.component_div(md);
        let kf = md.map(|m| 1.0 / m);
        let mut lambda = JVec::<N>::zeros();
        let mut xi = JVec::<N>::zeros();
        for i in 0..N {
            let disc = kd[i] * kd[i] - 4.0 * kp[i];
            if !(disc.is_finite() && disc >= -CRITICAL_TOLERANCE * kd[i] * kd[i]) {
                return Err(Sharifi2015Error::UnderDamped {
                    joint: i + 1,
                    kd2: kd[i] * kd[i],
                    four_kp: 4.0 * kp[i],
                    cd_min: 2.0 * (md[i] * gd[i]).sqrt(),
                });
            }
            let root = disc.max(0.0).sqrt();
            lambda[i] = 0.5 * (kd[i] + root);
            // ξ = k_p / λ (not k_d − λ): the product of (10) exact, the sum to rounding.
            xi[i] = kp[i] / lambda[i];
        }
        Ok(Self {
            md: *md,
            cd: *cd,
            gd: *gd,
            kd,
            kp,
            kf,
            lambda,
            xi,
        })
    }

    /// Steady deflection the impedance predicts under the interaction torque `tau_d`
    /// (τ_d = −Jᵀw): `e_ss = −G_d⁻¹ τ_d`, rad.
    pub fn steady_deflection(&self, tau_d: &JVec<N>) -> JVec<N> {
        -tau_d.component_div(&self.gd)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::SVector;

    #[test]
    fn the_spec_impedance_factorises_into_equal_roots() {
        let md = SVector::<f64, 6>::from([2.0, 2.0, 1.0, 0.2, 0.2, 0.2]);
        let cd = SVector::<f64, 6>::from([40.0, 40.0, 20.0, 4.0, 4.0, 4.0]);
        let gd = SVector::<f64, 6>::from([200.0, 200.0, 100.0, 20.0, 20.0, 20.0]);
        let z = Impedance::new(&md, &cd, &gd).unwrap();
        for i in 0..6 {
            assert!((z.lambda[i] - 10.0).abs() < 1e-6, "{i}: {}", z.lambda[i]);
            assert!((z.xi[i] - 10.0).abs() < 1e-6, "{i}: {}", z.xi[i]);
        }
    }

    #[test]
    fn an_under_damped_impedance_is_refused_with_the_smallest_damping() {
        let v = |x: f64| SVector::<f64, 2>::repeat(x);
        let err = Impedance::new(&v(1.0), &v(10.0), &v(100.0)).unwrap_err();
        assert_eq!(
            err.to_string(),
            "cd[1]: under-damped desired impedance ((cd/md)² = 100 < 4 gd/md = 400): Λ + Ξ = \
             K_d, ΞΛ = K_p of (10) has no real positive solution; give cd ≥ 2 √(md gd) = 20"
        );
        let err = Impedance::new(&v(1.0), &v(f64::NAN), &v(100.0)).unwrap_err();
        assert_eq!(
            err.to_string(),
            "cd[1]: must be in finite values > 0, got NaN"
        );
    }
}
