//! The sliding variable and the reference signals of the passivity-based task-space laws,
//! spec §1.2 (the review's (5)/(6) corrected so that s = 0 gives ė = −Λe):
//!
//! ```text
//! s = q̇ − v,   v = J⁺(Ẋ_d − Λe) + (I − J⁺J) ψ_s,   e = X − X_d,   ė = J q̇ − Ẋ_d
//! a = v̇ = J̇⁺(Ẋ_d − Λe) + J⁺(Ẍ_d − Λė) − (J̇⁺J + J⁺J̇) ψ_s + (I − J⁺J) ψ̇_s
//! J⁺ = Jᵀ(JJᵀ)⁻¹,   J̇⁺ = −J⁺J̇J⁺ + (I − J⁺J) J̇ᵀ (JJᵀ)⁻¹
//! ```
//!
//! v depends on q and t only, so a needs no q̈. J̇ and ψ̇_s are central directional
//! differences along q̇ (`(J(q + h q̇) − J(q − h q̇)) / 2h`, the spec's implementation choice):
//! no state, exact for the quadratic part, error O(h² ‖q̇‖²).

use crate::model::{JMat, JVec, RobotModel};
use nalgebra::{Matrix2, SMatrix, Vector2};

/// The task Jacobian of a planar position task (rows x, y of the geometric Jacobian), m/rad.
pub type PlanarJacobian<const N: usize> = SMatrix<f64, 2, N>;

/// A planar position reference at one instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlanarReference {
    /// X_d, m.
    pub position: Vector2<f64>,
    /// Ẋ_d, m/s.
    pub velocity: Vector2<f64>,
    /// Ẍ_d, m/s².
    pub acceleration: Vector2<f64>,
}

impl PlanarReference {
    /// At rest at `position`.
    pub fn at_rest(position: Vector2<f64>) -> Self {
        Self {
            position,
            velocity: Vector2::zeros(),
            acceleration: Vector2::zeros(),
        }
    }
}

/// One cycle's signals.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SlidingSignals<const N: usize> {
    /// e = X − X_d, m.
    pub e: Vector2<f64>,
    /// ė = J q̇ − Ẋ_d, m/s.
    pub e_dot: Vector2<f64>,
    /// s = q̇ − v (joint units per second).
    pub s: JVec<N>,
    /// v = q̇ − s.
    pub v: JVec<N>,
    /// a = v̇.
    pub a: JVec<N>,
    /// det(J Jᵀ), m⁴ (how far from a task singularity).
    pub det_jjt: f64,
}

/// Why the signals could not be formed.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum SlidingError {
    /// J loses rank: J⁺ = Jᵀ(JJᵀ)⁻¹ does not exist (e.g. the hyriso arm straight, q = 0).
    #[error("the task Jacobian is singular here: det(J J^T) = {det:e} m^4, below {min:e}")]
    Singular { det: f64, min: f64 },
}

/// The sliding-variable construction with its constants.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SlidingReference {
    /// Λ, positive definite, 1/s. Spec's choice: 5 I.
    pub lambda: Matrix2<f64>,
    /// Rows of the geometric Jacobian that form the planar task (x, y: `[0, 1]`).
    pub rows: [usize; 2],
    /// h of the directional differences, s. Chosen 1e-4 s (q moves by h q̇ ≈ 1e-4 rad).
    pub difference_step_s: f64,
    /// det(JJᵀ) below which J⁺ is refused, m⁴. Chosen 1e-10 (the spec's HY1a path keeps
    /// ≥ 0.036).
    pub min_det: f64,
}

impl SlidingReference {
    /// The spec's constants: Λ = 5 I, rows x, y.
    pub fn planar(lambda: f64) -> Self {
        Self {
            lambda: Matrix2::identity() * lambda,
            rows: [0, 1],
            difference_step_s: 1e-4,
            min_det: 1e-10,
        }
    }

    /// The planar task Jacobian at `q`.
    pub fn jacobian<const N: usize>(
        &self,
        model: &dyn RobotModel<N>,
        q: &JVec<N>,
    ) -> PlanarJacobian<N> {
        let j = model.jacobian(q);
        PlanarJacobian::<N>::from_fn(|r, c| j[(self.rows[r], c)])
    }

    /// The planar task position at `q`, m.
    pub fn position<const N: usize>(&self, model: &dyn RobotModel<N>, q: &JVec<N>) -> Vector2<f64> {
        let t = model.fk(q).translation.vector;
        Vector2::new(t[self.rows[0]], t[self.rows[1]])
    }

    /// J⁺ = Jᵀ(JJᵀ)⁻¹ and (JJᵀ)⁻¹, or the singularity.
    pub fn pseudo_inverse<const N: usize>(
        &self,
        j: &PlanarJacobian<N>,
    ) -> Result<(SMatrix<f64, N, 2>, Matrix2<f64>, f64), SlidingError> {
        let jjt = j * j.transpose();
        let det = jjt.determinant();
        let w = match jjt.try_inverse() {
            Some(w) if det.abs() >= self.min_det => w,
            _ => {
                return Err(SlidingError::Singular {
                    det,
                    min: self.min_det,
                })
            }
        };
        Ok((j.transpose() * w, w, det))
    }

    /// s, v, a at (q, q̇) for the reference `r` and the null-space term `psi` (ψ_s as a
    /// function of q; `|_| JVec::zeros()` for none).
    pub fn signals<const N: usize>(
        &self,
        model: &dyn RobotModel<N>,
        q: &JVec<N>,
        qd: &JVec<N>,
        r: &PlanarReference,
        psi: &dyn Fn(&JVec<N>) -> JVec<N>,
    ) -> Result<SlidingSignals<N>, SlidingError> {
        let j = self.jacobian(model, q);
        let (j_pinv, w, det) = self.pseudo_inverse(&j)?;
        let h = self.difference_step_s;
        let (q_plus, q_minus) = (q + qd * h, q - qd * h);
        let j_dot = (self.jacobian(model, &q_plus) - self.jacobian(model, &q_minus)) / (2.0 * h);
        let null = JMat::<N>::identity() - j_pinv * j;
        let j_pinv_dot = -j_pinv * j_dot * j_pinv + null * j_dot.transpose() * w;
        let e = self.position(model, q) - r.position;
        let e_dot = j * qd - r.velocity;
        let u = r.velocity - self.lambda * e;
        let u_dot = r.acceleration - self.lambda * e_dot;
        let psi_q = psi(q);
        let psi_dot = (psi(&q_plus) - psi(&q_minus)) / (2.0 * h);
        let v = j_pinv * u + null * psi_q;
        let a = j_pinv_dot * u + j_pinv * u_dot - (j_pinv_dot * j + j_pinv * j_dot) * psi_q
            + null * psi_dot;
        Ok(SlidingSignals {
            e,
            e_dot,
            s: qd - v,
            v,
            a,
            det_jjt: det,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::hyriso;

    /// A bent configuration of hyriso (the spec's HY1a start) and two more.
    fn states() -> [JVec<6>; 3] {
        [
            JVec::<6>::from([-0.2966, 0.4820, 0.5247, 0.6474, 0.5419, 0.5335]),
            JVec::<6>::from([0.3, 0.5, 0.3, 0.4, 0.3, 0.4]),
            JVec::<6>::from([-0.7, 1.1, -0.4, 1.3, 0.2, -0.9]),
        ]
    }

    /// H8: J(I − J⁺J) = 0 and JJ⁺ = I₂ (null-space motion does not affect the task).
    #[test]
    fn h8_null_space_motion_does_not_move_the_task() {
        let robot = hyriso();
        let sr = SlidingReference::planar(5.0);
        for q in states() {
            let j = sr.jacobian(&robot, &q);
            let (pinv, _, det) = sr.pseudo_inverse(&j).unwrap();
            assert!(det > 1e-6, "{det}");
            let null = JMat::<6>::identity() - pinv * j;
            assert!((j * null).abs().max() < 1e-12, "{}", (j * null).abs().max());
            assert!((j * pinv - Matrix2::identity()).abs().max() < 1e-12);
        }
    }

    /// The straight arm (q = 0) is a task singularity (spec §2.2 item 3): refused.
    #[test]
    fn the_straight_arm_is_refused_as_singular() {
        let robot = hyriso();
        let sr = SlidingReference::planar(5.0);
        let r = PlanarReference::at_rest(Vector2::new(0.9, 0.0));
        let err = sr
            .signals(&robot, &JVec::zeros(), &JVec::zeros(), &r, &|_| {
                JVec::zeros()
            })
            .unwrap_err();
        assert!(matches!(err, SlidingError::Singular { .. }), "{err}");
        assert!(err
            .to_string()
            .starts_with("the task Jacobian is singular here: det(J J^T) = "));
    }

    /// s = 0 ⇒ ė = −Λe: with q̇ = v the task error obeys the designed first-order law, for any
    /// null-space term.
    #[test]
    fn on_the_sliding_surface_the_task_error_decays_as_designed() {
        let robot = hyriso();
        let sr = SlidingReference::planar(5.0);
        let psi = |q: &JVec<6>| JVec::<6>::from_fn(|i, _| 0.3 * (q[i] - 0.2 * i as f64).sin());
        for q in states() {
            let r = PlanarReference {
                position: sr.position(&robot, &q) + Vector2::new(0.01, -0.02),
                velocity: Vector2::new(0.05, 0.02),
                acceleration: Vector2::new(-0.1, 0.3),
            };
            let first = sr.signals(&robot, &q, &JVec::zeros(), &r, &psi).unwrap();
            let on = sr.signals(&robot, &q, &first.v, &r, &psi).unwrap();
            assert!(on.s.norm() < 1e-12, "{}", on.s.norm());
            let decay = on.e_dot + sr.lambda * on.e;
            assert!(decay.norm() < 1e-12, "{decay}");
        }
    }

    /// a = v̇ along a moving state (v depends on q and t only): against a central difference
    /// of v in time.
    #[test]
    fn a_is_the_time_derivative_of_v() {
        let robot = hyriso();
        let sr = SlidingReference::planar(5.0);
        let psi = |q: &JVec<6>| JVec::<6>::from_fn(|i, _| 0.2 * (1.5 * q[i]).cos());
        let q0 = states()[0];
        let c = JVec::<6>::from([0.4, -0.3, 0.5, 0.2, -0.6, 0.3]);
        let d = JVec::<6>::from([-0.2, 0.5, 0.1, -0.4, 0.3, 0.2]);
        let q_at = |t: f64| q0 + c * t + d * (t * t);
        let qd_at = |t: f64| c + d * (2.0 * t);
        let r_at = |t: f64| PlanarReference {
            position: Vector2::new(0.55 + 0.1 * (t * 1.3).cos(), 0.25 + 0.1 * (t * 1.3).sin()),
            velocity: Vector2::new(-0.13 * (t * 1.3).sin(), 0.13 * (t * 1.3).cos()),
            acceleration: Vector2::new(-0.169 * (t * 1.3).cos(), -0.169 * (t * 1.3).sin()),
        };
        let v_at = |t: f64| {
            sr.signals(&robot, &q_at(t), &qd_at(t), &r_at(t), &psi)
                .unwrap()
                .v
        };
        for t in [0.0, 0.1, 0.25] {
            let a = sr
                .signals(&robot, &q_at(t), &qd_at(t), &r_at(t), &psi)
                .unwrap()
                .a;
            let dt = 1e-5;
            let fd = (v_at(t + dt) - v_at(t - dt)) / (2.0 * dt);
            let err = (a - fd).norm() / fd.norm().max(1e-3);
            assert!(err < 1e-5, "t = {t}: a {a} vs dv/dt {fd} ({err})");
        }
    }
}
