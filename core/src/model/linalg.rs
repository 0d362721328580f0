//! Small fixed-size linear solves that work for any const `N`.
//!
//! nalgebra's LU needs type-level dimension bounds that generic `const N` code cannot name,
//! so the controllers use these instead. Both are allocation-free.

use nalgebra::{SMatrix, SVector};

/// Solve `M x = b` for a symmetric positive-definite `M` by Cholesky. An indefinite `M`
/// (only a corrupt model produces one) yields NaN, which every consumer treats as a fault.
///
/// Up to [`SPD_INLINE_MAX`] joints this is a plain fixed-size factorisation and two
/// substitutions performing exactly nalgebra's floating-point operations in nalgebra's order
/// (`Cholesky::new` then `solve`), so every result is bit-identical to nalgebra's (tested
/// bit for bit; the recorded digests depend on it), at about a third of its cost: nalgebra
/// walks dynamically sized views, and this solve is every forward-dynamics evaluation of the
/// simulated plant (16 per period). Larger `N` use nalgebra.
pub fn solve_spd<const N: usize>(m: SMatrix<f64, N, N>, b: SVector<f64, N>) -> SVector<f64, N> {
    if N > SPD_INLINE_MAX {
        return match m.cholesky() {
            Some(ch) => ch.solve(&b),
            None => SVector::repeat(f64::NAN),
        };
    }
    // Columns as arrays (`c[j][r]` = row r of column j), so that every index is provably in
    // bounds and the loops compile without checks.
    let mut c = [[0.0f64; N]; N];
    for (j, col) in c.iter_mut().enumerate() {
        for (r, v) in col.iter_mut().enumerate() {
            *v = m[(r, j)];
        }
    }
    // Factorise in place, column by column (nalgebra's `new_internal`): column j, rows j..,
    // gets `y = (-l_jk) x + y` for k = 0..j (its `axpy` with beta = 1), then the square root
    // of the diagonal and a division of the rows below.
    for j in 0..N {
        let (done, rest) = c.split_at_mut(j);
        let col_j = &mut rest[0];
        for col_k in done.iter() {
            let factor = -col_k[j];
            for r in j..N {
                // nalgebra's `factor * x + y`: IEEE addition commutes exactly.
                col_j[r] += factor * col_k[r];
            }
        }
        let diag = col_j[j];
        // nalgebra refuses a zero diagonal and one `try_sqrt` refuses (negative or NaN).
        if diag.is_nan() || diag <= 0.0 {
            return SVector::repeat(f64::NAN);
        }
        let denom = diag.sqrt();
        col_j[j] = denom;
        for v in &mut col_j[j + 1..] {
            *v /= denom;
        }
    }
    // L y = b (nalgebra's forward substitution: divide, then `axpy` of the rows below).
    let mut x = [0.0f64; N];
    for (i, v) in x.iter_mut().enumerate() {
        *v = b[i];
    }
    for (i, col) in c.iter().enumerate() {
        let coeff = x[i] / col[i];
        x[i] = coeff;
        for r in i + 1..N {
            x[r] += -coeff * col[r];
        }
    }
    // L^T x = y (nalgebra's `ad_solve`: a dot product of at most 7 terms, which its `dotx`
    // sums left to right from zero; its 8-way unrolled path starts at 8 terms).
    for (i, col) in c.iter().enumerate().rev() {
        let mut dot = 0.0;
        for k in i + 1..N {
            dot += col[k] * x[k];
        }
        x[i] = (x[i] - dot) / col[i];
    }
    SVector::from(x)
}

/// Largest dimension [`solve_spd`] solves with its own loops (the sums of its back
/// substitution must stay below nalgebra's 8-term unrolling to keep nalgebra's order).
pub const SPD_INLINE_MAX: usize = 8;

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

    /// A small deterministic generator (no dev-dependency needed).
    struct Lcg(u64);
    impl Lcg {
        fn next(&mut self) -> f64 {
            self.0 = self
                .0
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((self.0 >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        }
    }

    fn nalgebra_solve<const N: usize>(
        m: SMatrix<f64, N, N>,
        b: SVector<f64, N>,
    ) -> SVector<f64, N> {
        match m.cholesky() {
            Some(ch) => ch.solve(&b),
            None => SVector::repeat(f64::NAN),
        }
    }

    fn bit_identical_for<const N: usize>(rng: &mut Lcg, cases: usize) {
        for case in 0..cases {
            // A^T A + d I: SPD, conditioning from well to badly conditioned (d down to 1e-9),
            // and the plant's scale range (entries up to 1e3).
            let scale = 10f64.powf(3.0 * rng.next());
            let a = SMatrix::<f64, N, N>::from_fn(|_, _| rng.next() * scale);
            let d = 10f64.powf(-9.0 * (rng.next() + 1.0) / 2.0);
            let m = a.transpose() * a + SMatrix::<f64, N, N>::identity() * d;
            let b = SVector::<f64, N>::from_fn(|_, _| rng.next() * scale);
            let ours = solve_spd(m, b);
            let theirs = nalgebra_solve(m, b);
            for i in 0..N {
                assert_eq!(
                    ours[i].to_bits(),
                    theirs[i].to_bits(),
                    "N = {N}, case {case}, x[{i}]: {} vs nalgebra {}",
                    ours[i],
                    theirs[i]
                );
            }
        }
    }

    #[test]
    fn spd_solve_is_bit_identical_to_nalgebra_cholesky() {
        let mut rng = Lcg(0x5eed);
        bit_identical_for::<1>(&mut rng, 2000);
        bit_identical_for::<2>(&mut rng, 2000);
        bit_identical_for::<3>(&mut rng, 2000);
        bit_identical_for::<6>(&mut rng, 20000);
        bit_identical_for::<7>(&mut rng, 5000);
        bit_identical_for::<8>(&mut rng, 5000);
    }

    #[test]
    fn spd_solve_of_the_puma_mass_matrix_is_bit_identical_to_nalgebra() {
        use crate::model::{puma560, JVec, RobotModel};
        let model = puma560();
        let mut rng = Lcg(42);
        for _ in 0..2000 {
            let q = JVec::<6>::from_fn(|_, _| 3.0 * rng.next());
            let m = model.mass_matrix(&q);
            let b = JVec::<6>::from_fn(|_, _| 100.0 * rng.next());
            let (ours, theirs) = (solve_spd(m, b), nalgebra_solve(m, b));
            assert_eq!(
                ours.map(f64::to_bits),
                theirs.map(f64::to_bits),
                "q = {q:?}"
            );
        }
    }

    #[test]
    fn spd_solve_refuses_what_nalgebra_refuses() {
        let zero_pivot = Matrix3::new(1.0, 1.0, 0.0, 1.0, 1.0, 0.0, 0.0, 0.0, 1.0);
        let indefinite = Matrix3::new(1.0, 2.0, 0.0, 2.0, 1.0, 0.0, 0.0, 0.0, 1.0);
        let nan = Matrix3::new(f64::NAN, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0);
        let b = Vector3::new(1.0, 2.0, 3.0);
        for m in [zero_pivot, indefinite, nan] {
            assert!(nalgebra_solve(m, b).iter().all(|v| v.is_nan()));
            assert!(solve_spd(m, b).iter().all(|v| v.is_nan()), "{m}");
        }
    }

    #[test]
    fn lu_solves_a_system_that_needs_pivoting() {
        let a = Matrix3::new(0.0, 2.0, 1.0, 1.0, 1.0, 0.0, 3.0, 0.0, 1.0);
        let x = Vector3::new(1.0, -2.0, 0.5);
        let got = solve_lu(a, a * x).unwrap();
        assert!((got - x).norm() < 1e-14);
        assert!(solve_lu(Matrix3::<f64>::zeros(), x).is_none());
    }
}
