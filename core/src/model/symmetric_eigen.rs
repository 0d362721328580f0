//! Eigenvalues of small symmetric matrices and spectral norms, for any const size.
//!
//! nalgebra's `SymmetricEigen` and `SVD` need type-level dimension bounds that code generic
//! over `const N: usize` cannot name (see `linalg.rs`), so bound calculators and monitors that
//! work for every robot use these. Cyclic Jacobi rotations (Golub & Van Loan, Alg. 8.4.3):
//! each rotation zeroes one off-diagonal pair; sweeps stop when the off-diagonal part is below
//! `1e-15` of the matrix norm (quadratic convergence: a handful of sweeps for N <= 8).
//! Fixed-size, allocation-free (usable in the loop, e.g. for σmin(J Kp⁻¹ Jᵀ) every cycle).

use nalgebra::{SMatrix, SVector};

/// Most sweeps before giving up (never reached in practice for finite input).
const MAX_SWEEPS: usize = 64;

/// Eigenvalues of the symmetric part of `m` (only the upper triangle is read), ascending.
/// Any non-finite entry gives all NaN.
pub fn symmetric_eigenvalues<const N: usize>(m: &SMatrix<f64, N, N>) -> SVector<f64, N> {
    let mut a = *m;
    for i in 0..N {
        for j in 0..i {
            a[(i, j)] = a[(j, i)];
        }
    }
    if a.iter().any(|v| !v.is_finite()) {
        return SVector::repeat(f64::NAN);
    }
    let scale = a.norm();
    if scale == 0.0 {
        return SVector::zeros();
    }
    for _ in 0..MAX_SWEEPS {
        let mut off = 0.0;
        for p in 0..N {
            for q in p + 1..N {
                off += a[(p, q)] * a[(p, q)];
            }
        }
        if off.sqrt() <= 1e-15 * scale {
            break;
        }
        for p in 0..N {
            for q in p + 1..N {
                let apq = a[(p, q)];
                if apq == 0.0 {
                    continue;
                }
                let tau = (a[(q, q)] - a[(p, p)]) / (2.0 * apq);
                // The smaller root of t² + 2τt − 1 = 0 (rotation angle ≤ π/4); for huge τ,
                // t ≈ 1/(2τ) without squaring τ.
                let t = if tau.abs() > 1e150 {
                    0.5 / tau
                } else {
                    let sign = if tau >= 0.0 { 1.0 } else { -1.0 };
                    sign / (tau.abs() + (1.0 + tau * tau).sqrt())
                };
                let c = 1.0 / (1.0 + t * t).sqrt();
                let s = t * c;
                for k in 0..N {
                    let akp = a[(k, p)];
                    let akq = a[(k, q)];
                    a[(k, p)] = c * akp - s * akq;
                    a[(k, q)] = s * akp + c * akq;
                }
                for k in 0..N {
                    let apk = a[(p, k)];
                    let aqk = a[(q, k)];
                    a[(p, k)] = c * apk - s * aqk;
                    a[(q, k)] = s * apk + c * aqk;
                }
            }
        }
    }
    let mut out = SVector::<f64, N>::from_fn(|i, _| a[(i, i)]);
    // Insertion sort: N is small.
    for i in 1..N {
        let mut j = i;
        while j > 0 && out[j - 1] > out[j] {
            out.swap_rows(j - 1, j);
            j -= 1;
        }
    }
    out
}

/// Largest eigenvalue of a symmetric matrix (NaN for non-finite input).
pub fn max_eigenvalue<const N: usize>(m: &SMatrix<f64, N, N>) -> f64 {
    if N == 0 {
        return 0.0;
    }
    symmetric_eigenvalues(m)[N - 1]
}

/// Smallest eigenvalue of a symmetric matrix (NaN for non-finite input).
pub fn min_eigenvalue<const N: usize>(m: &SMatrix<f64, N, N>) -> f64 {
    if N == 0 {
        return 0.0;
    }
    symmetric_eigenvalues(m)[0]
}

/// Spectral norm `σmax(A) = sqrt(λmax(AᵀA))` of any `R x C` matrix.
pub fn spectral_norm<const R: usize, const C: usize>(a: &SMatrix<f64, R, C>) -> f64 {
    max_eigenvalue(&(a.transpose() * a)).max(0.0).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Matrix2, Matrix6};

    fn random_symmetric(seed: u64) -> Matrix6<f64> {
        let mut x = seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) | 1;
        let mut next = || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            (x >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        let a = Matrix6::from_fn(|_, _| next());
        a + a.transpose()
    }

    #[test]
    fn agrees_with_nalgebras_symmetric_eigen() {
        for seed in 1..50 {
            let m = random_symmetric(seed);
            let ours = symmetric_eigenvalues(&m);
            let mut theirs: Vec<f64> = m.symmetric_eigen().eigenvalues.iter().copied().collect();
            theirs.sort_by(f64::total_cmp);
            for i in 0..6 {
                assert!(
                    (ours[i] - theirs[i]).abs() < 1e-12,
                    "{seed}: {ours} vs {theirs:?}"
                );
            }
            let svd = m.singular_values().max();
            assert!((spectral_norm(&m) - svd).abs() < 1e-12);
        }
        let r = nalgebra::SMatrix::<f64, 3, 5>::from_fn(|i, j| {
            (i as f64 + 1.0) * (j as f64 - 2.0).sin()
        });
        assert!((spectral_norm(&r) - r.singular_values().max()).abs() < 1e-12);
    }

    #[test]
    fn small_and_degenerate_cases() {
        let m = Matrix2::new(2.0, 1.0, 1.0, 2.0);
        let e = symmetric_eigenvalues(&m);
        assert!((e[0] - 1.0).abs() < 1e-15 && (e[1] - 3.0).abs() < 1e-15);
        assert_eq!(
            symmetric_eigenvalues(&Matrix2::zeros()),
            nalgebra::Vector2::zeros()
        );
        assert!(
            symmetric_eigenvalues(&Matrix2::new(1.0, f64::NAN, 0.0, 1.0))
                .iter()
                .all(|v| v.is_nan())
        );
        // Widely different scales (a stiff and a soft axis).
        let m = Matrix2::new(1e8, 1e-3, 1e-3, 1e-6);
        let e = symmetric_eigenvalues(&m);
        assert!(
            (e[1] - 1e8).abs() < 1e-6 && (e[0] - (1e-6 - 1e-14)).abs() < 1e-18,
            "{e}"
        );
    }
}
