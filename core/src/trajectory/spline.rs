//! Piecewise quintic Hermite splines with continuous position, velocity and acceleration.
//!
//! A spline stores, at every knot, the position, velocity and acceleration it passes through;
//! each segment is the unique quintic that matches those six values at its two ends, so the
//! curve is C2 by construction. Knot velocities and accelerations that the caller does not
//! supply come from a C2 cubic spline through the positions (clamped: zero velocity at both
//! ends), with zero acceleration at the two end knots so that a trajectory starts and stops
//! without an acceleration step.
//!
//! Sampling (`sample`) is a binary search over the knot times plus a few dozen flops; it never
//! allocates.

use nalgebra::SVector;

/// Position, velocity and acceleration of a `D`-dimensional curve at one instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SplinePoint<const D: usize> {
    pub p: SVector<f64, D>,
    pub v: SVector<f64, D>,
    pub a: SVector<f64, D>,
}

/// A C2 piecewise-quintic curve in `D` dimensions over knot times `t[0] < t[1] < ...`.
#[derive(Clone, Debug, PartialEq)]
pub struct Spline<const D: usize> {
    t: Vec<f64>,
    p: Vec<SVector<f64, D>>,
    v: Vec<SVector<f64, D>>,
    a: Vec<SVector<f64, D>>,
}

/// Coefficients `c[0] + c[1] s + ... + c[5] s^5` of one scalar quintic on `s in [0, h]`.
pub(crate) type Quintic = [f64; 6];

/// The quintic on `[0, h]` with the given end positions, velocities and accelerations.
pub(crate) fn quintic_hermite(
    h: f64,
    p0: f64,
    v0: f64,
    a0: f64,
    p1: f64,
    v1: f64,
    a1: f64,
) -> Quintic {
    let h2 = h * h;
    let h3 = h2 * h;
    let dp = p1 - p0;
    [
        p0,
        v0,
        0.5 * a0,
        (20.0 * dp - (8.0 * v1 + 12.0 * v0) * h - (3.0 * a0 - a1) * h2) / (2.0 * h3),
        (-30.0 * dp + (14.0 * v1 + 16.0 * v0) * h + (3.0 * a0 - 2.0 * a1) * h2) / (2.0 * h3 * h),
        (12.0 * dp - 6.0 * (v1 + v0) * h + (a1 - a0) * h2) / (2.0 * h3 * h2),
    ]
}

/// Value, first and second derivative of a quintic at `s`.
#[inline]
pub(crate) fn eval_quintic(c: &Quintic, s: f64) -> (f64, f64, f64) {
    let p = c[0] + s * (c[1] + s * (c[2] + s * (c[3] + s * (c[4] + s * c[5]))));
    let v = c[1] + s * (2.0 * c[2] + s * (3.0 * c[3] + s * (4.0 * c[4] + s * 5.0 * c[5])));
    let a = 2.0 * c[2] + s * (6.0 * c[3] + s * (12.0 * c[4] + s * 20.0 * c[5]));
    (p, v, a)
}

impl<const D: usize> Spline<D> {
    /// Builds a spline through `(t[i], p[i])`. `v` and `a`, when given, must have the same
    /// length as `t`; missing knot derivatives are filled in as described in the module docs.
    ///
    /// Preconditions (checked by the validator before this is called, asserted here in debug
    /// builds): at least one knot, times finite and strictly increasing, all values finite.
    pub fn new(
        t: Vec<f64>,
        p: Vec<SVector<f64, D>>,
        v: Option<Vec<SVector<f64, D>>>,
        a: Option<Vec<SVector<f64, D>>>,
    ) -> Self {
        let n = t.len();
        debug_assert!(n >= 1 && p.len() == n);
        debug_assert!(t.windows(2).all(|w| w[1] > w[0]));
        let (v, a) = match (v, a) {
            (Some(v), Some(a)) => (v, a),
            (Some(v), None) => {
                let a = accelerations_from_velocities(&t, &v);
                (v, a)
            }
            (None, given_a) => {
                let (cv, ca) = clamped_cubic_derivatives(&t, &p);
                (cv, given_a.unwrap_or(ca))
            }
        };
        debug_assert!(v.len() == n && a.len() == n);
        Self { t, p, v, a }
    }

    /// A spline standing still at `p` from time 0 on.
    pub fn constant(p: SVector<f64, D>) -> Self {
        Self {
            t: vec![0.0],
            p: vec![p],
            v: vec![SVector::zeros()],
            a: vec![SVector::zeros()],
        }
    }

    /// The same curve with a knot at rest at `(t, p)` in front of the first one (`t` before
    /// the first knot time): the daemon's approach segment. The first knot keeps its velocity
    /// and acceleration, so the joined curve stays C2.
    pub fn with_rest_knot_before(mut self, t: f64, p: SVector<f64, D>) -> Self {
        debug_assert!(t < self.t[0]);
        self.t.insert(0, t);
        self.p.insert(0, p);
        self.v.insert(0, SVector::zeros());
        self.a.insert(0, SVector::zeros());
        self
    }

    /// Number of knots.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// Always false: a spline has at least one knot.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    /// Knot times.
    pub fn times(&self) -> &[f64] {
        &self.t
    }

    /// Knot `i` (position, velocity, acceleration).
    pub fn knot(&self, i: usize) -> SplinePoint<D> {
        SplinePoint {
            p: self.p[i],
            v: self.v[i],
            a: self.a[i],
        }
    }

    /// Time of the first knot.
    pub fn start_time(&self) -> f64 {
        self.t[0]
    }

    /// Time of the last knot.
    pub fn end_time(&self) -> f64 {
        self.t[self.t.len() - 1]
    }

    /// Index of the segment containing `t` (`t[i] <= t < t[i+1]`), clamped to valid segments
    /// (a NaN `t` gives segment 0 rather than an out-of-range index).
    #[inline]
    fn segment(&self, t: f64) -> usize {
        let n = self.t.len();
        if n < 2 || t.is_nan() || t <= self.t[0] {
            return 0;
        }
        if t >= self.t[n - 1] {
            return n - 2;
        }
        // partition_point: first knot with time > t; the segment starts one before it.
        self.t.partition_point(|&k| k <= t) - 1
    }

    /// Quintic coefficients of dimension `d` on segment `i` (local time `s = t - t[i]`).
    pub(crate) fn coefficients(&self, i: usize, d: usize) -> (f64, Quintic) {
        let h = self.t[i + 1] - self.t[i];
        let c = quintic_hermite(
            h,
            self.p[i][d],
            self.v[i][d],
            self.a[i][d],
            self.p[i + 1][d],
            self.v[i + 1][d],
            self.a[i + 1][d],
        );
        (h, c)
    }

    /// The first segment `(i, dimension, quantity, value)` whose polynomial is not finite
    /// somewhere on it (see [`segment_not_finite`]), if any.
    pub(crate) fn first_not_finite(&self) -> Option<(usize, usize, &'static str, f64)> {
        for i in 0..self.t.len().saturating_sub(1) {
            for d in 0..D {
                let (h, c) = self.coefficients(i, d);
                if let Some((quantity, value)) = segment_not_finite(&c, h) {
                    return Some((i, d, quantity, value));
                }
            }
        }
        None
    }

    /// Position, velocity and acceleration at time `t`. Before the first knot the curve
    /// stands at the first knot; after the last it stands at the last (zero velocity and
    /// acceleration); a NaN `t` counts as before the first knot. Allocation-free.
    pub fn sample(&self, t: f64) -> SplinePoint<D> {
        let n = self.t.len();
        if n == 1 || t.is_nan() || t <= self.t[0] {
            return SplinePoint {
                p: self.p[0],
                v: SVector::zeros(),
                a: SVector::zeros(),
            };
        }
        if t >= self.t[n - 1] {
            return SplinePoint {
                p: self.p[n - 1],
                v: SVector::zeros(),
                a: SVector::zeros(),
            };
        }
        let i = self.segment(t);
        let s = t - self.t[i];
        let mut out = SplinePoint {
            p: SVector::zeros(),
            v: SVector::zeros(),
            a: SVector::zeros(),
        };
        for d in 0..D {
            let (_, c) = self.coefficients(i, d);
            let (p, v, a) = eval_quintic(&c, s);
            out.p[d] = p;
            out.v[d] = v;
            out.a[d] = a;
        }
        out
    }
}

/// Knot accelerations from given knot velocities: central differences inside, one-sided at
/// the ends.
fn accelerations_from_velocities<const D: usize>(
    t: &[f64],
    v: &[SVector<f64, D>],
) -> Vec<SVector<f64, D>> {
    let n = t.len();
    (0..n)
        .map(|i| {
            if n < 2 {
                SVector::zeros()
            } else if i == 0 {
                (v[1] - v[0]) / (t[1] - t[0])
            } else if i == n - 1 {
                (v[n - 1] - v[n - 2]) / (t[n - 1] - t[n - 2])
            } else {
                (v[i + 1] - v[i - 1]) / (t[i + 1] - t[i - 1])
            }
        })
        .collect()
}

/// Knot velocities and accelerations of the C2 cubic spline through `(t, p)` with zero end
/// velocities; the end accelerations are then set to zero (the quintic segments absorb it).
fn clamped_cubic_derivatives<const D: usize>(
    t: &[f64],
    p: &[SVector<f64, D>],
) -> (Vec<SVector<f64, D>>, Vec<SVector<f64, D>>) {
    let n = t.len();
    let mut v = vec![SVector::<f64, D>::zeros(); n];
    let mut acc = vec![SVector::<f64, D>::zeros(); n];
    if n < 3 {
        // Two knots: the clamped cubic has zero end velocities; the quintic between them is
        // then the rest-to-rest minimum-jerk profile.
        return (v, acc);
    }
    let h: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
    // Tridiagonal system for the second derivatives m_i (Thomas algorithm), per dimension.
    let mut diag = vec![0.0; n];
    let mut upper = vec![0.0; n];
    let mut rhs = vec![0.0; n];
    let mut m = vec![0.0; n];
    for d in 0..D {
        let slope = |i: usize| (p[i + 1][d] - p[i][d]) / h[i];
        // Row 0: 2 h0 m0 + h0 m1 = 6 (slope0 - v0), v0 = 0.
        diag[0] = 2.0 * h[0];
        upper[0] = h[0];
        rhs[0] = 6.0 * slope(0);
        for i in 1..n {
            let (lower, di, ui, ri) = if i < n - 1 {
                (
                    h[i - 1],
                    2.0 * (h[i - 1] + h[i]),
                    h[i],
                    6.0 * (slope(i) - slope(i - 1)),
                )
            } else {
                // Last row: h_{n-1} m_{n-2} + 2 h_{n-1} m_{n-1} = 6 (v_end - slope), v_end = 0.
                (h[i - 1], 2.0 * h[i - 1], 0.0, -6.0 * slope(i - 1))
            };
            let w = lower / diag[i - 1];
            diag[i] = di - w * upper[i - 1];
            upper[i] = ui;
            rhs[i] = ri - w * rhs[i - 1];
        }
        m[n - 1] = rhs[n - 1] / diag[n - 1];
        for i in (0..n - 1).rev() {
            m[i] = (rhs[i] - upper[i] * m[i + 1]) / diag[i];
        }
        for i in 0..n - 1 {
            v[i][d] = slope(i) - h[i] * (2.0 * m[i] + m[i + 1]) / 6.0;
            acc[i][d] = m[i];
        }
        v[n - 1][d] = 0.0;
        v[0][d] = 0.0;
    }
    acc[0] = SVector::zeros();
    acc[n - 1] = SVector::zeros();
    (v, acc)
}

/// Why a segment's quintic `c` on `[0, h]` is unusable, if it is: the first non-finite
/// coefficient, or a non-finite bound `B = sum |c_k| H^k` (`H = max(h, 1)`) of the position,
/// velocity, acceleration or jerk polynomial. Every Horner partial sum of a polynomial on
/// `[0, h]`, and every product in it, is at most its `B` in magnitude (`s^(j-k) <= H^j`), so
/// when the bounds are finite neither the validator's extrema (which bisect on the next
/// derivative, hence the jerk) nor the loop's `sample` can overflow anywhere on the segment.
pub(crate) fn segment_not_finite(c: &Quintic, h: f64) -> Option<(&'static str, f64)> {
    if !h.is_finite() {
        return Some(("segment duration", h));
    }
    let big_h = h.max(1.0);
    let dc = poly_derivative(c);
    let ddc = poly_derivative(&dc);
    let dddc = poly_derivative(&ddc);
    for (quantity, poly) in [
        ("position", c),
        ("velocity", &dc),
        ("acceleration", &ddc),
        ("jerk", &dddc),
    ] {
        if let Some(&k) = poly.iter().find(|k| !k.is_finite()) {
            return Some((quantity, k));
        }
        let bound = poly
            .iter()
            .rev()
            .fold(0.0, |acc: f64, k| acc * big_h + k.abs());
        if !bound.is_finite() {
            return Some((quantity, bound));
        }
    }
    None
}

/// Smallest and largest value of the polynomial `c` (ascending coefficients, up to degree 5)
/// on `[0, h]`, as `(min, s_min, max, s_max)`. Candidates are the interval ends and the roots
/// of the derivative, bracketed on a uniform grid and refined by bisection.
pub(crate) fn poly_extrema(c: &[f64; 6], h: f64) -> (f64, f64, f64, f64) {
    let eval = |x: f64| c.iter().rev().fold(0.0, |acc, &k| acc * x + k);
    let deriv = |x: f64| {
        let mut acc = 0.0;
        for k in (1..6).rev() {
            acc = acc * x + k as f64 * c[k];
        }
        acc
    };
    let mut best = (eval(0.0), 0.0, eval(0.0), 0.0);
    let mut consider = |s: f64| {
        let v = eval(s);
        // A NaN anywhere poisons both extrema (and NaN never compares, so it stays): the
        // caller sees a non-finite extremum instead of the NaN being skipped.
        if v.is_nan() {
            best.0 = v;
            best.2 = v;
        }
        if v < best.0 {
            best.0 = v;
            best.1 = s;
        }
        if v > best.2 {
            best.2 = v;
            best.3 = s;
        }
    };
    consider(h);
    const GRID: usize = 16;
    let mut s0 = 0.0;
    let mut d0 = deriv(0.0);
    for k in 1..=GRID {
        let s1 = h * k as f64 / GRID as f64;
        let d1 = deriv(s1);
        if d0 == 0.0 {
            consider(s0);
        } else if d0.signum() != d1.signum() {
            let (mut lo, mut hi, dlo) = (s0, s1, d0);
            for _ in 0..60 {
                let mid = 0.5 * (lo + hi);
                let dm = deriv(mid);
                if dm.signum() == dlo.signum() {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            consider(0.5 * (lo + hi));
        }
        // Sampled values too: catches extrema where the derivative touches zero without
        // changing sign inside a grid cell.
        consider(s1);
        s0 = s1;
        d0 = d1;
    }
    best
}

/// Derivative coefficients of `c` (padded with zeros to six).
pub(crate) fn poly_derivative(c: &[f64; 6]) -> [f64; 6] {
    [c[1], 2.0 * c[2], 3.0 * c[3], 4.0 * c[4], 5.0 * c[5], 0.0]
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector1;

    #[test]
    fn quintic_matches_end_conditions() {
        let h = 0.7;
        let c = quintic_hermite(h, 1.0, -0.5, 2.0, 3.0, 0.25, -1.0);
        let (p0, v0, a0) = eval_quintic(&c, 0.0);
        let (p1, v1, a1) = eval_quintic(&c, h);
        for (got, want) in [
            (p0, 1.0),
            (v0, -0.5),
            (a0, 2.0),
            (p1, 3.0),
            (v1, 0.25),
            (a1, -1.0),
        ] {
            assert!((got - want).abs() < 1e-12, "{got} != {want}");
        }
    }

    #[test]
    fn spline_is_c2_at_knots_and_interpolates() {
        let t = vec![0.0, 0.5, 1.25, 2.0, 3.0];
        let p: Vec<Vector1<f64>> = [0.0, 1.0, -0.5, 0.3, 2.0]
            .iter()
            .map(|&x| Vector1::new(x))
            .collect();
        let s = Spline::new(t.clone(), p.clone(), None, None);
        for (i, &ti) in t.iter().enumerate() {
            assert!((s.sample(ti).p[0] - p[i][0]).abs() < 1e-12);
        }
        let eps = 1e-7;
        for &ti in &t[1..4] {
            let l = s.sample(ti - eps);
            let r = s.sample(ti + eps);
            assert!((l.v[0] - r.v[0]).abs() < 1e-5);
            assert!((l.a[0] - r.a[0]).abs() < 1e-4);
        }
        let start = s.sample(0.0);
        let end = s.sample(3.0);
        assert_eq!(
            (start.v[0], start.a[0], end.v[0], end.a[0]),
            (0.0, 0.0, 0.0, 0.0)
        );
    }
}
