//! The obstacle-avoidance subtask (24) of the review for a point obstacle X_0 and a point
//! X_s on the robot:
//!
//! ```text
//! f(d) = [min(0, (d² − R²) / (d² − r²))]²,   d = ‖X_s − X_0‖,   r < R
//! ∂f/∂X_s = 2 g (R² − r²) / (d² − r²)² · 2 (X_s − X_0),   g = (d² − R²)/(d² − r²)
//! ```
//!
//! f = 0 for d ≥ R (R: the avoidance distance), grows without bound as d → r⁺ (r: the minimum
//! safe distance). The robot's null-space term is ψ_s = −k_ψ Σ (∂f/∂X_s J_s)ᵀ over the
//! control points and obstacles. Guard (spec §1.5): inside the safe distance the printed
//! formula flips sign (the ratio turns positive, f = 0: the barrier would vanish exactly
//! where it is needed), so d² is clamped to at least (1 + 1e-4) r² and the state reported as
//! a violation.

use nalgebra::{SMatrix, Vector2};

use crate::model::JVec;

/// How far above r² the clamped d² stays, relative (spec §1.5).
pub const SAFE_DISTANCE_GUARD: f64 = 1e-4;

/// A point obstacle with its avoidance band.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PointObstacle {
    /// X_0, m (base frame, planar).
    pub center: Vector2<f64>,
    /// R: the barrier starts at this distance, m.
    pub avoid_distance: f64,
    /// r: the minimum safe distance, m (0 < r < R).
    pub safe_distance: f64,
}

/// Why an obstacle is refused.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum ObstacleError {
    #[error("obstacle at ({x}, {y}) m: the centre must be finite")]
    Center { x: f64, y: f64 },
    #[error(
        "obstacle at ({x}, {y}) m: need 0 < r < R (minimum safe distance below the avoidance distance), got R = {avoid} m, r = {safe} m"
    )]
    Distances {
        x: f64,
        y: f64,
        avoid: f64,
        safe: f64,
    },
}

/// f, its gradient with respect to the point and whether the safe distance is violated.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BarrierValue {
    pub value: f64,
    /// ∂f/∂X_s, 1/m.
    pub gradient: Vector2<f64>,
    /// The point is at or inside r (d² clamped).
    pub violated: bool,
}

impl PointObstacle {
    /// An obstacle, checked.
    pub fn new(
        center: Vector2<f64>,
        avoid_distance: f64,
        safe_distance: f64,
    ) -> Result<Self, ObstacleError> {
        if !(center.x.is_finite() && center.y.is_finite()) {
            return Err(ObstacleError::Center {
                x: center.x,
                y: center.y,
            });
        }
        if !(safe_distance > 0.0 && avoid_distance > safe_distance && avoid_distance.is_finite()) {
            return Err(ObstacleError::Distances {
                x: center.x,
                y: center.y,
                avoid: avoid_distance,
                safe: safe_distance,
            });
        }
        Ok(Self {
            center,
            avoid_distance,
            safe_distance,
        })
    }

    /// Distance from `point` to the obstacle, m.
    pub fn distance(&self, point: &Vector2<f64>) -> f64 {
        (point - self.center).norm()
    }

    /// f(d) and ∂f/∂X_s at `point`.
    pub fn barrier(&self, point: &Vector2<f64>) -> BarrierValue {
        let (big, small) = (
            self.avoid_distance * self.avoid_distance,
            self.safe_distance * self.safe_distance,
        );
        let diff = point - self.center;
        let d2_raw = diff.norm_squared();
        if d2_raw >= big {
            return BarrierValue {
                value: 0.0,
                gradient: Vector2::zeros(),
                violated: false,
            };
        }
        let floor = (1.0 + SAFE_DISTANCE_GUARD) * small;
        let violated = d2_raw < floor;
        let d2 = d2_raw.max(floor);
        let g = (d2 - big) / (d2 - small);
        let dg_dd2 = (big - small) / ((d2 - small) * (d2 - small));
        // At a violation the direction is kept (away from the centre); at the centre itself
        // there is none, and the gradient is zero rather than NaN.
        BarrierValue {
            value: g * g,
            gradient: diff * (2.0 * g * dg_dd2 * 2.0),
            violated,
        }
    }

    /// This obstacle's share of ψ_s for one control point with position Jacobian `jacobian`
    /// (2 × N, m/rad): −k_ψ (∂f/∂X_s J_s)ᵀ, and whether the point is inside r.
    pub fn null_space_term<const N: usize>(
        &self,
        gain: f64,
        point: &Vector2<f64>,
        jacobian: &SMatrix<f64, 2, N>,
    ) -> (JVec<N>, bool) {
        let b = self.barrier(point);
        (jacobian.transpose() * b.gradient * -gain, b.violated)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn obstacle() -> PointObstacle {
        PointObstacle::new(Vector2::new(0.62, 0.30), 0.06, 0.03).unwrap()
    }

    fn at(d: f64) -> Vector2<f64> {
        // Along a direction that is not an axis.
        obstacle().center + Vector2::new(0.6, 0.8) * d
    }

    /// H12: 0 at and beyond R, positive inside, unbounded as d → r⁺.
    #[test]
    fn h12_the_barrier_is_zero_beyond_r_and_unbounded_at_the_safe_distance() {
        let o = obstacle();
        let (big_r, r) = (o.avoid_distance, o.safe_distance);
        assert_eq!(o.barrier(&at(big_r)).value, 0.0);
        assert_eq!(o.barrier(&at(big_r + 1e-3)).value, 0.0);
        assert_eq!(o.barrier(&at(big_r + 1e-3)).gradient, Vector2::zeros());
        let mid = o.barrier(&at(0.5 * (big_r + r)));
        // g = (d² − R²)/(d² − r²) at d = 0.045: (0.002025 − 0.0036)/(0.002025 − 0.0009).
        let g: f64 = (0.045f64.powi(2) - 0.0036) / (0.045f64.powi(2) - 0.0009);
        assert!(
            (mid.value - g * g).abs() < 1e-12,
            "{} vs {}",
            mid.value,
            g * g
        );
        // The spec's r + 1e-6 lies inside the guard ((1 + 1e-4) r² is d = r + 1.5 µm at
        // r = 3 cm): there the violation is reported; just outside it the barrier is huge.
        assert!(o.barrier(&at(r + 1e-6)).violated);
        let near = o.barrier(&at(r + 1e-5));
        assert!(near.value > 1e7 && !near.violated, "{near:?}");
        assert!(o.barrier(&at(r + 1e-4)).value < near.value);
    }

    /// H12: the gradient matches a central finite difference (1e-6 relative) and points away
    /// from the obstacle, so ψ = −k ∂f pushes the point away.
    #[test]
    fn h12_the_gradient_matches_finite_differences_and_pushes_away() {
        let o = obstacle();
        for d in [0.035, 0.045, 0.055] {
            let p = at(d);
            let b = o.barrier(&p);
            let h = 1e-8;
            let fd = Vector2::new(
                (o.barrier(&(p + Vector2::new(h, 0.0))).value
                    - o.barrier(&(p - Vector2::new(h, 0.0))).value)
                    / (2.0 * h),
                (o.barrier(&(p + Vector2::new(0.0, h))).value
                    - o.barrier(&(p - Vector2::new(0.0, h))).value)
                    / (2.0 * h),
            );
            let rel = (b.gradient - fd).norm() / fd.norm();
            assert!(rel < 1e-6, "d = {d}: {} vs {fd} ({rel})", b.gradient);
            // −∂f points away from the centre.
            assert!((-b.gradient).dot(&(p - o.center)) > 0.0);
        }
    }

    /// Guard: inside r the barrier does not vanish (the printed formula would give 0) and the
    /// violation is reported.
    #[test]
    fn inside_the_safe_distance_the_barrier_holds_and_reports_a_violation() {
        let o = obstacle();
        let inside = o.barrier(&at(0.02));
        assert!(inside.violated);
        assert!(inside.value > 1e6, "{inside:?}");
        assert!((-inside.gradient).dot(&(at(0.02) - o.center)) > 0.0);
        let centre = o.barrier(&o.center);
        assert!(centre.violated && centre.gradient == Vector2::zeros());
    }

    #[test]
    fn bad_obstacles_are_refused_with_the_values() {
        let e = PointObstacle::new(Vector2::new(0.1, 0.2), 0.03, 0.06).unwrap_err();
        assert_eq!(
            e.to_string(),
            "obstacle at (0.1, 0.2) m: need 0 < r < R (minimum safe distance below the avoidance distance), got R = 0.03 m, r = 0.06 m"
        );
        let e = PointObstacle::new(Vector2::new(f64::NAN, 0.2), 0.06, 0.03).unwrap_err();
        assert_eq!(
            e.to_string(),
            "obstacle at (NaN, 0.2) m: the centre must be finite"
        );
    }

    /// ψ's share for a point: −k Jᵀ ∂f, the joint-space image of the push.
    #[test]
    fn the_null_space_term_is_the_pulled_back_gradient() {
        let o = obstacle();
        let j = SMatrix::<f64, 2, 3>::new(1.0, 0.5, 0.0, 0.0, 0.2, 1.0);
        let p = at(0.04);
        let (psi, violated) = o.null_space_term(0.01, &p, &j);
        assert!(!violated);
        let expected = j.transpose() * o.barrier(&p).gradient * -0.01;
        assert_eq!(psi, expected);
    }
}
