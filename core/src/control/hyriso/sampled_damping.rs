//! The laws' damping −K_s s as the sampled loop applies it (docs/hyriso.md, "The sampled
//! loop's limit").
//!
//! Why: the laws are continuous-time, but the loop computes p once per period T and holds it
//! (zero-order hold). On the velocity error alone, M ṡ = −G s with the physical damping
//! G = A K_s (N m s/rad) held for T gives
//!
//! ```text
//! s⁺ = (I − T M⁻¹ G) s            (explicit: the published law, sampled)
//! ```
//!
//! which diverges once T λ_max(M⁻¹ G) > 2. On hyriso λ_min(M) falls to ~2e-5 kg m² where a
//! soft segment straightens (the half-chord no longer moves the distal masses; only the motor
//! housing and end-effector inertias remain), and the spec's K_s crosses the limit there
//! (HY2's θ4 runaway). The *implicit* (backward-Euler) form of the same damping,
//! M (s⁺ − s)/T = −G s⁺, is produced exactly by holding
//!
//! ```text
//! G_T = (G⁻¹ + T M̂⁻¹)⁻¹ = G − T G (M̂ + T G)⁻¹ G            (M̂: the controller's model)
//! ```
//!
//! - G_T is symmetric positive definite, G_T ≤ G and G_T ≤ M̂/T (Loewner order): the damping
//!   cannot exceed the inertia over one period;
//! - G_T → G as T → 0 (or where M̂ ≫ T G): the published law wherever it was already fine;
//! - on the model the one-step map is I − T M̂⁻¹ G_T = (I + T M̂⁻¹ G)⁻¹, eigenvalues in (0, 1]
//!   for any G; on a true M with M̂ < 2M the eigenvalues of T M⁻¹ G_T stay in (0, 2): stable
//!   under the mass uncertainty too;
//! - V̇ = −sᵀ(D + G_T)s ≤ 0 in the passivity argument (G_T only has to be positive definite;
//!   it may depend on q). With actuators off their nominal gains the term applied is
//!   A_true A_nom⁻¹ G_T, whose symmetric part is positive definite only for a ratio near a
//!   scalar (the published diagonal K_s has no such condition; the sampled published law
//!   diverges instead).

use nalgebra::{SMatrix, SVector};

use crate::model::solve_spd;

/// How the controller applies its damping over the control period.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SampledDamping {
    /// G s held for the period: the published law as sampled (unstable past
    /// T λ_max(M⁻¹G) = 2; kept to reproduce that).
    Explicit,
    /// G_T s, the backward-Euler form (the default).
    Implicit,
}

impl SampledDamping {
    pub fn name(self) -> &'static str {
        match self {
            Self::Explicit => "explicit",
            Self::Implicit => "implicit",
        }
    }

    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "explicit" => Some(Self::Explicit),
            "implicit" => Some(Self::Implicit),
            _ => None,
        }
    }
}

/// G_T s for a diagonal physical damping G = diag(`g`) (N m s/rad per variable, > 0), the
/// model's inertia `m` (SPD) and the period `period` (s): one Cholesky solve of M̂ + T G.
/// `period` ≤ 0 gives G s. A non-SPD `m` gives NaN (a fault downstream).
pub fn implicit_damping_force<const N: usize>(
    g: &SVector<f64, N>,
    m: &SMatrix<f64, N, N>,
    period: f64,
    s: &SVector<f64, N>,
) -> SVector<f64, N> {
    let w = g.component_mul(s);
    if period <= 0.0 {
        return w;
    }
    let mut a = *m;
    for i in 0..N {
        a[(i, i)] += period * g[i];
    }
    let x = solve_spd(a, w);
    w - g.component_mul(&x) * period
}

/// The largest eigenvalue of T M⁻¹ G for a diagonal G = diag(`g`) > 0: the sampled explicit
/// damping's loop gain (stable below 2). Computed as λ_max(T G^½ M⁻¹ G^½) (symmetric).
pub fn explicit_loop_gain<const N: usize>(
    g: &SVector<f64, N>,
    m: &SMatrix<f64, N, N>,
    period: f64,
) -> f64 {
    let sqrt_g = g.map(f64::sqrt);
    let mut s = SMatrix::<f64, N, N>::zeros();
    for j in 0..N {
        let mut e = SVector::<f64, N>::zeros();
        e[j] = sqrt_g[j];
        let col = solve_spd(*m, e).component_mul(&sqrt_g);
        s.set_column(j, &col);
    }
    period * crate::model::max_eigenvalue(&s)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{hyriso, max_eigenvalue, min_eigenvalue, JMat, JVec, RobotModel};

    fn spd(rnd: &mut impl FnMut() -> f64, scale: [f64; 6]) -> JMat<6> {
        let b = JMat::<6>::from_fn(|_, _| rnd());
        let d = JMat::<6>::from_diagonal(&JVec::<6>::from(scale));
        d * (b * b.transpose() + JMat::<6>::identity() * 0.1) * d
    }

    /// G_T against its definition (G⁻¹ + T M⁻¹)⁻¹ s computed by explicit inverses, and its
    /// limits: symmetric, G_T ≤ G, G_T ≤ M/T, G_T → G as T → 0.
    #[test]
    fn the_implicit_damping_is_the_harmonic_combination_of_g_and_m_over_t() {
        let mut rnd = crate::control::hyriso::test_rng(0x5eed_0d4a_3b1c_9e01);
        for _ in 0..50 {
            let m = spd(&mut rnd, [0.7, 0.1, 0.02, 0.01, 0.005, 0.003]);
            let g = JVec::<6>::from_fn(|_, _| 0.01 + 2.0 * rnd().abs());
            let t = 1e-3;
            let inv = |a: JMat<6>| a.try_inverse().unwrap();
            let gt = inv(inv(JMat::from_diagonal(&g)) + inv(m) * t);
            let mut built = JMat::<6>::zeros();
            for j in 0..6 {
                let mut e = JVec::<6>::zeros();
                e[j] = 1.0;
                built.set_column(j, &implicit_damping_force(&g, &m, t, &e));
            }
            assert!((built - gt).norm() <= 1e-10 * gt.norm(), "{built} vs {gt}");
            assert!((built - built.transpose()).norm() <= 1e-10 * gt.norm());
            let g_mat = JMat::from_diagonal(&g);
            assert!(min_eigenvalue(&(g_mat - built)) >= -1e-12 * gt.norm());
            assert!(min_eigenvalue(&(m / t - built)) >= -1e-9 * (m / t).norm());
            assert!(min_eigenvalue(&built) > 0.0);
            let e = JVec::<6>::from_fn(|_, _| rnd());
            let tiny = implicit_damping_force(&g, &m, 1e-16, &e);
            assert!((tiny - g.component_mul(&e)).norm() <= 1e-6 * g.component_mul(&e).norm());
            assert_eq!(implicit_damping_force(&g, &m, 0.0, &e), g.component_mul(&e));
        }
    }

    /// The sampled loop with the implicit damping is stable for any G (the one-step map's
    /// eigenvalues in [0, 1)), with the explicit one only below T λ_max(M⁻¹G) = 2: on hyriso
    /// at a straight segment 3 the spec's K_s gives an explicit gain above 2.
    #[test]
    fn the_implicit_damping_is_stable_where_the_explicit_one_is_not() {
        let robot = hyriso();
        // Segment 3 straight, the rest bent as in HY2 on its way up.
        let q = JVec::<6>::from([-0.30, 0.60, 0.55, 0.0, 0.50, 0.45]);
        let m = robot.mass_matrix(&q);
        let g = JVec::<6>::from([1.0, 0.5, 0.1, 2.5 * 0.02, 0.05, 1.0 * 0.02]);
        let t = 1e-3;
        let explicit = explicit_loop_gain(&g, &m, t);
        assert!(explicit > 2.0, "explicit loop gain {explicit}");
        // T M⁻¹ G_T through its symmetric form M^-½ … : eigenvalues of T G_T M⁻¹ via the
        // same construction as explicit_loop_gain on the matrix G_T.
        let mut gt = JMat::<6>::zeros();
        for j in 0..6 {
            let mut e = JVec::<6>::zeros();
            e[j] = 1.0;
            gt.set_column(j, &implicit_damping_force(&g, &m, t, &e));
        }
        let chol = m.cholesky().unwrap();
        let l_inv = chol.l().try_inverse().unwrap();
        let sym = l_inv * gt * l_inv.transpose() * t;
        let implicit = max_eigenvalue(&sym);
        // The explicit gain by the same construction: T λ_max(L⁻¹ G L⁻ᵀ).
        let by_cholesky =
            max_eigenvalue(&(l_inv * JMat::from_diagonal(&g) * l_inv.transpose() * t));
        assert!(
            (explicit - by_cholesky).abs() <= 1e-9 * explicit,
            "{explicit} vs {by_cholesky}"
        );
        println!(
            "straight segment 3: lambda_min(M) = {:.3e} kg m^2, explicit gain {explicit:.3}, implicit {implicit:.3}",
            min_eigenvalue(&m)
        );
        assert!(
            implicit > 0.0 && implicit < 1.0,
            "implicit loop gain {implicit}"
        );
        assert!(min_eigenvalue(&sym) > 0.0);
    }
}
