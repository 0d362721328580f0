//! Orientation interpolation: slerp between consecutive waypoint orientations, timed by a C2
//! spline of the cumulative rotation angle.
//!
//! Knot `i` has orientation `R_i`; segment `i` rotates about the fixed base-frame axis `u_i`
//! of `R_{i+1} R_i^T` by `phi_i`. The cumulative angle `theta(t)` (knots
//! `theta_i = sum_{k<i} phi_k`) is a quintic spline like the position spline, so the angular
//! speed `|omega| = theta'(t)` and its rate are continuous everywhere; within a segment
//! `R(t) = slerp(R_i, R_{i+1}, (theta(t) - theta_i) / phi_i)`, `omega = u_i theta'`,
//! `alpha = u_i theta''`. The direction of `omega` changes at a knot when consecutive
//! segments turn about different axes (as with any slerp chain); squad would smooth that
//! too, at the cost of leaving the great arcs between waypoints. Quaternion signs are
//! aligned so that every segment takes the short way round.

use super::spline::Spline;
use nalgebra::{UnitQuaternion, Vector1, Vector3};

#[derive(Clone, Debug, PartialEq)]
pub struct OrientationPath {
    q: Vec<UnitQuaternion<f64>>,
    /// Base-frame rotation axis of each segment (zero for segments without rotation).
    axis: Vec<Vector3<f64>>,
    /// Cumulative angle at each knot.
    theta_knot: Vec<f64>,
    theta: Spline<1>,
}

/// Orientation, angular velocity and angular acceleration (base frame) at one instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OrientationSample {
    pub q: UnitQuaternion<f64>,
    pub omega: Vector3<f64>,
    pub alpha: Vector3<f64>,
}

impl OrientationPath {
    /// `t` strictly increasing, same length as `q` (at least one).
    pub fn new(t: Vec<f64>, q: &[UnitQuaternion<f64>]) -> Self {
        let n = q.len();
        let mut aligned = Vec::with_capacity(n);
        aligned.push(q[0]);
        for i in 1..n {
            let prev: UnitQuaternion<f64> = aligned[i - 1];
            let cur = if prev.coords.dot(&q[i].coords) < 0.0 {
                UnitQuaternion::new_unchecked(-q[i].into_inner())
            } else {
                q[i]
            };
            aligned.push(cur);
        }
        let mut axis = Vec::with_capacity(n.saturating_sub(1));
        let mut theta_knot = Vec::with_capacity(n);
        theta_knot.push(0.0);
        for i in 0..n.saturating_sub(1) {
            let rel = aligned[i + 1] * aligned[i].inverse();
            let (u, phi) = match rel.axis_angle() {
                Some((u, phi)) => (u.into_inner(), phi),
                None => (Vector3::zeros(), 0.0),
            };
            axis.push(u);
            theta_knot.push(theta_knot[i] + phi);
        }
        let theta = Spline::new(
            t,
            theta_knot.iter().map(|&x| Vector1::new(x)).collect(),
            None,
            None,
        );
        Self {
            q: aligned,
            axis,
            theta_knot,
            theta,
        }
    }

    pub fn knot(&self, i: usize) -> UnitQuaternion<f64> {
        self.q[i]
    }

    /// The cumulative-angle spline (validation checks it finite).
    pub(crate) fn angle_spline(&self) -> &Spline<1> {
        &self.theta
    }

    /// Allocation-free sample at time `t` (clamped to the knot range; a NaN `t` counts as
    /// before the first knot rather than indexing out of range).
    pub fn sample(&self, t: f64) -> OrientationSample {
        let times = self.theta.times();
        let n = times.len();
        if n == 1 || t.is_nan() || t <= times[0] {
            return OrientationSample {
                q: self.q[0],
                omega: Vector3::zeros(),
                alpha: Vector3::zeros(),
            };
        }
        if t >= times[n - 1] {
            return OrientationSample {
                q: self.q[n - 1],
                omega: Vector3::zeros(),
                alpha: Vector3::zeros(),
            };
        }
        let i = times.partition_point(|&k| k <= t) - 1;
        let th = self.theta.sample(t);
        // Rotation about the segment's fixed axis by the angle travelled since knot i: the
        // slerp arc, also valid where the angle spline overshoots the segment's range.
        let q = UnitQuaternion::from_scaled_axis(self.axis[i] * (th.p[0] - self.theta_knot[i]))
            * self.q[i];
        OrientationSample {
            q,
            omega: self.axis[i] * th.v[0],
            alpha: self.axis[i] * th.a[0],
        }
    }
}
