//! Small fixed-size linear solves that work for any const `N`.
//!
//! nalgebra's LU needs type-level dimension bounds that generic `const N` code cannot name,
//! so the controllers use these instead. Both are allocation-free.

use nalgebra::{SMatrix, SVector};

/// Solve `M x = b` for a symmetric positive-definite `M` by Cholesky. An indefinite `M`
/// (only a corrupt model produces one) yields NaN, which every consumer treats as a fault.
pub fn solve_spd<const N: usize>(m: SMatrix<f64, N, N>, b: SVector<f64, N>) -> SVector<f64, N> {
    match m.cholesky() {
        Some(ch) => ch.solve(&b),
        None => SVector::repeat(f64::NAN),
    }
}

/// Solve `A x = b` by Gaussian elimination with partial pivoting. Returns `None` when `A` is
/// singular to working precision (a pivot below `1e-300` in magnitude or not finite).
pub fn solve_lu<const N: usize>(
    mut a: SMatrix<f64, N, N>,
    mut b: SVector<f64, N>,
) -> Option<SVector<f64, N>> {
    for k in 0..N {
        let mut p = k;
        for i in k + 1..N {
            if a[(i, k)].abs() > a[(p, k)].abs() {
                p = i;
            }
        }
        let pivot = a[(p, k)];
        if !pivot.is_finite() || pivot.abs() < 1e-300 {
            return None;
        }
        if p != k {
            a.swap_rows(p, k);
            b.swap_rows(p, k);
        }
        for i in k + 1..N {
            let f = a[(i, k)] / a[(k, k)];
            if f != 0.0 {
                for j in k..N {
                    a[(i, j)] -= f * a[(k, j)];
                }
                b[i] -= f * b[k];
            }
        }
    }
    for k in (0..N).rev() {
        let mut s = b[k];
        for j in k + 1..N {
            s -= a[(k, j)] * b[j];
        }
        b[k] = s / a[(k, k)];
    }
    Some(b)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Matrix3, Vector3};

    #[test]
    fn lu_solves_a_system_that_needs_pivoting() {
        let a = Matrix3::new(0.0, 2.0, 1.0, 1.0, 1.0, 0.0, 3.0, 0.0, 1.0);
        let x = Vector3::new(1.0, -2.0, 0.5);
        let got = solve_lu(a, a * x).unwrap();
        assert!((got - x).norm() < 1e-14);
        assert!(solve_lu(Matrix3::<f64>::zeros(), x).is_none());
    }
}
