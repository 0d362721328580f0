//! The two passivity-based laws on the per-row regressor (spec §1.3, §1.4):
//!
//! ```text
//! adaptive (9):   p = Y_2 Θ̂_2 − K_s s,   Θ̂̇_2 = −Γ Y_2ᵀ s          (Γ = γ I)
//! robust (17-19): p = Y_2 (Θ_0 + δu) − K_s s,
//!                 δu = −ρ Y_2ᵀs / ‖Y_2ᵀs‖  if ‖Y_2ᵀs‖ > ε,   −(ρ/ε) Y_2ᵀs  otherwise
//! closed loop (15)/(18):  M_0 ṡ + C_0 s + D_0 s + K_s s = Y_2 Θ̃_2
//! ```
//!
//! p is in actuator units (N m on revolute rows, kPa on curvature rows); the robot applies
//! τ = A p. The review's adaptation law is printed without s ("Θ̇_2 = −ΓY_2ᵀ"); the robust
//! term's printed form is garbled; both as the spec reconstructs them (the forms the
//! theorems need). The estimate is integrated by explicit Euler over the control period
//! (chosen: the loop's own sampling; the Lyapunov argument is continuous-time).

use nalgebra::SVector;

use super::regressor::{RowParameters, RowRegressor, ROWS};
use crate::model::JVec;

/// K_s, the sliding-variable gain per row, actuator units per (rad/s): N m s/rad on
/// revolute rows, kPa s/rad on curvature rows.
pub type SlidingGain = SVector<f64, ROWS>;

/// p = Y_2 Θ − K_s s for a parameter vector Θ (estimate or nominal + δu).
pub fn passivity_command(
    y2: &RowRegressor,
    theta: &RowParameters,
    ks: &SlidingGain,
    s: &JVec<ROWS>,
) -> JVec<ROWS> {
    y2 * theta - ks.component_mul(s)
}

/// The adaptive estimate Θ̂_2 with its gain.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AdaptiveEstimate {
    /// Θ̂_2, normalised (1 = nominal).
    pub theta: RowParameters,
    /// γ of Γ = γ I, 1/s per (actuator unit × rad/s) in normalised units. Spec: 1.
    pub gamma: f64,
}

impl AdaptiveEstimate {
    /// Starting at `theta0` (the spec: the controller's nominal model, all ones).
    pub fn new(theta0: RowParameters, gamma: f64) -> Self {
        Self {
            theta: theta0,
            gamma,
        }
    }

    /// Θ̂_2 ← Θ̂_2 − γ dt Y_2ᵀ s.
    pub fn adapt(&mut self, y2: &RowRegressor, s: &JVec<ROWS>, dt: f64) {
        self.theta -= y2.transpose() * s * (self.gamma * dt);
    }
}

/// The robust (Spong 1992) term with its constants.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpongTerm {
    /// ρ ≥ ‖Θ̃_0‖ (normalised units). Spec: 1.2 × the true ‖Θ_0 − Θ_2‖.
    pub rho: f64,
    /// ε, the boundary layer of ‖Y_2ᵀ s‖ (actuator units × rad/s). Spec: 0.05.
    pub epsilon: f64,
}

impl SpongTerm {
    /// δu for (Y_2, s).
    pub fn delta_u(&self, y2: &RowRegressor, s: &JVec<ROWS>) -> RowParameters {
        let w = y2.transpose() * s;
        let n = w.norm();
        if n > self.epsilon {
            w * (-self.rho / n)
        } else {
            w * (-self.rho / self.epsilon)
        }
    }

    /// The ultimate bound δ = √(ερ / (4 λ_min(Q))) of ‖s‖, for λ_min(Q) of Q = D_0 + K_s
    /// (or D + A K_s with the per-row bound, spec §1.4).
    pub fn ultimate_bound(&self, lambda_min_q: f64) -> f64 {
        (self.epsilon * self.rho / (4.0 * lambda_min_q)).sqrt()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::hyriso::regressor::{
        actuation_of, parameters_of, HyrisoRegressor, ROW_PARAMETERS,
    };
    use crate::control::hyriso::sliding::{PlanarReference, SlidingReference};
    use crate::model::{hyriso_from, HyrisoParams, JMat, RobotModel};
    use nalgebra::Vector2;

    /// H10: with p from (9) applied through the true robot (τ = A_true p), the plant's q̈
    /// satisfies M_0 ṡ + C_0 s + D_0 s + K_s s = Y_2 Θ̃_2 (ṡ = q̈ − a), to 1e-8. C is the
    /// Christoffel matrix the regressor is built on (`christoffel_times`): the identity needs
    /// the same C as Y, and the model's own `coriolis_matrix` is another factorisation (equal
    /// to it only when multiplied by q̇).
    #[test]
    fn h10_the_closed_loop_identity_holds_with_the_plants_acceleration() {
        let nominal = HyrisoParams::nominal();
        let mut p = nominal;
        p.rigid_mass[0] *= 1.25;
        p.soft_mass[1] *= 0.8;
        p.stiffness[0] *= 1.3;
        p.damping[1] *= 0.7;
        p.soft_actuation[0] *= 0.7;
        p.joint_actuation[1] *= 1.1;
        let truth = hyriso_from(&p);
        let reg = HyrisoRegressor::new(&nominal);
        let sr = SlidingReference::planar(5.0);
        let ks = SlidingGain::from([1.0, 0.5, 0.1, 2.5, 0.05, 1.0]);
        let theta_true = reg.row_parameters(&p);
        let mut rnd = crate::control::hyriso::test_rng(0x9e37_79b9_7f4a_7c15);
        let q0 = JVec::<6>::from([-0.2966, 0.4820, 0.5247, 0.6474, 0.5419, 0.5335]);
        for _ in 0..10 {
            let q = q0 + JVec::<6>::from_fn(|_, _| 0.2 * rnd());
            let qd = JVec::<6>::from_fn(|_, _| 0.5 * rnd());
            let r = PlanarReference {
                position: sr.position(&truth, &q) + Vector2::new(0.01 * rnd(), 0.01 * rnd()),
                velocity: Vector2::new(0.1 * rnd(), 0.1 * rnd()),
                acceleration: Vector2::new(0.3 * rnd(), 0.3 * rnd()),
            };
            let sig = sr
                .signals(&truth, &q, &qd, &r, &|q: &JVec<6>| q.map(|x| 0.01 * x))
                .unwrap();
            let y2 = reg.per_row(&reg.physical(&q, &qd, &sig.v, &sig.a));
            // An estimate off the truth in every entry.
            let theta_hat = RowParameters::from_fn(|k, _| 1.0 + 0.3 * ((k as f64) * 0.7).sin());
            let cmd = passivity_command(&y2, &theta_hat, &ks, &sig.s);
            let a_true = actuation_of(&p);
            let qdd = truth.forward_dynamics(&q, &qd, &a_true.component_mul(&cmd), None);
            let s_dot = qdd - sig.a;
            let a_inv = JMat::<6>::from_diagonal(&a_true.map(|x| 1.0 / x));
            let lhs = a_inv
                * (truth.mass_matrix(&q) * s_dot
                    + reg.christoffel_times(&parameters_of(&p), &q, &qd, &sig.s)
                    + truth.damping_matrix() * sig.s)
                + ks.component_mul(&sig.s);
            let rhs = y2 * (theta_hat - theta_true);
            let err = (lhs - rhs).norm();
            assert!(err <= 1e-8 * rhs.norm().max(1.0), "{err}: {lhs} vs {rhs}");
        }
    }

    /// H11 (22): sᵀY_2(Θ̃_0 + δu) ≤ ερ/4 inside the boundary layer and ≤ 0 outside it, for
    /// any Θ̃_0 with ‖Θ̃_0‖ ≤ ρ.
    #[test]
    fn h11_the_robust_term_bounds_the_lyapunov_cross_term() {
        let term = SpongTerm {
            rho: 2.0,
            epsilon: 0.05,
        };
        let mut rnd = crate::control::hyriso::test_rng(0x1234_5678_9abc_def1);
        let (mut inside, mut outside) = (0, 0);
        for k in 0..2000 {
            let scale = 10f64.powf(-3.0 + 4.0 * (k as f64 / 2000.0));
            let y2 = RowRegressor::from_fn(|_, _| scale * rnd());
            let s = JVec::<6>::from_fn(|_, _| rnd());
            let mut err0 = RowParameters::from_fn(|_, _| rnd());
            err0 *= term.rho * rnd().abs() / err0.norm();
            let cross = s.dot(&(y2 * (err0 + term.delta_u(&y2, &s))));
            if (y2.transpose() * s).norm() > term.epsilon {
                outside += 1;
                assert!(cross <= 1e-12, "outside: {cross}");
            } else {
                inside += 1;
                assert!(
                    cross <= term.epsilon * term.rho / 4.0 + 1e-15,
                    "inside: {cross}"
                );
            }
        }
        // Both branches were exercised.
        assert!(inside > 100 && outside > 100, "{inside} / {outside}");
    }

    /// The adaptation law moves Θ̂ against Y_2ᵀ s, and nothing moves at s = 0.
    #[test]
    fn the_estimate_moves_against_the_gradient_and_rests_on_the_surface() {
        let y2 = RowRegressor::from_fn(|i, k| ((i * 7 + k) as f64 * 0.13).sin());
        let s = JVec::<6>::from([0.1, -0.2, 0.05, 0.0, 0.3, -0.1]);
        let mut est = AdaptiveEstimate::new(RowParameters::repeat(1.0), 1.0);
        est.adapt(&y2, &s, 1e-3);
        let step = est.theta - RowParameters::repeat(1.0);
        assert!((step + y2.transpose() * s * 1e-3).norm() < 1e-15);
        let before = est.theta;
        est.adapt(&y2, &JVec::zeros(), 1e-3);
        assert_eq!(est.theta, before);
        assert_eq!(ROW_PARAMETERS, est.theta.len());
    }

    #[test]
    fn the_ultimate_bound_is_the_reviews_radius() {
        let term = SpongTerm {
            rho: 1.5,
            epsilon: 0.05,
        };
        let d = term.ultimate_bound(0.2);
        assert!((d - (0.05f64 * 1.5 / 0.8).sqrt()).abs() < 1e-15);
    }
}
