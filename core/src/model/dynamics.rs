//! Rigid-body dynamics of a [`SerialChain`] with spatial vectors in base coordinates.
//!
//! - RNEA: `v_i = v_{i-1} + S_i qd_i`, `a_i = a_{i-1} + S_i qdd_i + (v_i x S_i) qd_i`,
//!   `f_i = I_i a_i + v_i x* I_i v_i`, forces summed tip to base, `tau_i = S_i . f_i`.
//!   Gravity enters as a base acceleration of `-g`.
//! - CRBA: composite inertias are sums of world-frame inertias; `M_ij = S_i . (I^c_j S_j)`.
//! - Coriolis matrix: `C = sum_i J_i^T (I_i Jdot_i + (v_i x* I_i) J_i)`, for which
//!   `Mdot - 2C = sum_i (Jdot_i^T I_i J_i - J_i^T I_i Jdot_i) + J_i^T ((v_i x)^T I_i - I_i (v_i x)) J_i`
//!   is skew-symmetric and `C qd` equals the RNEA velocity terms.
//! - Forward dynamics: `M qdd = tau + friction - (C qd + g) + J^T w`, solved by Cholesky.

use super::chain::SerialChain;
use super::kinematics::KinematicState;
pub(crate) use super::linalg::solve_spd;
use super::spatial::{cross_force, cross_motion, join, SpatialInertia};
use super::{CycleTerms, JMat, JVec, JointLimits, RobotModel, SingularConditions, TaskSpace};
use nalgebra::{Isometry3, Vector3, Vector6};

impl<const N: usize> SerialChain<N> {
    /// World-frame spatial inertia of every link.
    fn inertias(&self, ks: &KinematicState<N>) -> [SpatialInertia; N] {
        let mut out = [SpatialInertia::zero(); N];
        for i in 0..N {
            let inertial = &self.joints[i].inertial;
            if inertial.m == 0.0 && inertial.i == nalgebra::Matrix3::zeros() {
                continue;
            }
            let f = &ks.frames[i];
            let c = f.p + f.r * inertial.r;
            let i_c = f.r * inertial.i * f.r.transpose();
            out[i] = SpatialInertia::from_body(inertial.m, &c, &i_c);
        }
        out
    }

    /// Recursive Newton-Euler: rigid-body torque for `(q, qd, qdd)`, optionally with gravity
    /// and an end-effector wrench. No armature, no friction.
    fn rnea_with(
        &self,
        ks: &KinematicState<N>,
        inertias: &[SpatialInertia; N],
        qd: &JVec<N>,
        qdd: &JVec<N>,
        gravity: bool,
        wrench: Option<&Vector6<f64>>,
    ) -> JVec<N> {
        let mut f = [Vector6::zeros(); N];
        let mut v = Vector6::zeros();
        let mut a = if gravity {
            join(&Vector3::zeros(), &(-self.gravity))
        } else {
            Vector6::zeros()
        };
        for i in 0..N {
            let s = &ks.axes[i];
            v += s * qd[i];
            a += s * qdd[i] + cross_motion(&v, s) * qd[i];
            let iv = inertias[i].apply(&v);
            f[i] = inertias[i].apply(&a) + cross_force(&v, &iv);
        }
        if let (Some(w), true) = (wrench, N > 0) {
            // Environment force on the tool point p, moment about p: as a spatial force about
            // the base origin it is [n + p x f; f]. The joints need not supply it.
            let force = Vector3::new(w[0], w[1], w[2]);
            let moment = Vector3::new(w[3], w[4], w[5]) + ks.ee.p.cross(&force);
            f[N - 1] -= join(&moment, &force);
        }
        let mut tau = JVec::<N>::zeros();
        let mut acc = Vector6::zeros();
        for i in (0..N).rev() {
            acc += f[i];
            tau[i] = ks.axes[i].dot(&acc);
        }
        tau
    }

    fn crba_with(&self, ks: &KinematicState<N>, inertias: &[SpatialInertia; N]) -> JMat<N> {
        let mut m = JMat::<N>::zeros();
        let mut composite = SpatialInertia::zero();
        for j in (0..N).rev() {
            composite.add_mut(&inertias[j]);
            let force = composite.apply(&ks.axes[j]);
            for i in 0..=j {
                let mij = ks.axes[i].dot(&force);
                m[(i, j)] = mij;
                m[(j, i)] = mij;
            }
        }
        if !self.rigid {
            for j in 0..N {
                m[(j, j)] += self.joints[j].drive.armature();
            }
        }
        m
    }

    fn friction_at(&self, qd: &JVec<N>) -> JVec<N> {
        if self.rigid {
            return JVec::zeros();
        }
        JVec::from_fn(|i, _| self.joints[i].drive.friction(qd[i]))
    }

    fn armature_torque(&self, qdd: &JVec<N>) -> JVec<N> {
        if self.rigid {
            return JVec::zeros();
        }
        JVec::from_fn(|i, _| self.joints[i].drive.armature() * qdd[i])
    }
}

impl<const N: usize> RobotModel<N> for SerialChain<N> {
    fn name(&self) -> &str {
        &self.name
    }

    fn task_space(&self) -> TaskSpace {
        self.task_space
    }

    fn limits(&self) -> &JointLimits<N> {
        &self.limits
    }

    fn rigid(&self) -> bool {
        self.rigid
    }

    fn fk(&self, q: &JVec<N>) -> Isometry3<f64> {
        self.kinematic_state(q).ee.to_isometry()
    }

    fn frame_count(&self) -> usize {
        N
    }

    fn frames_to(&self, q: &JVec<N>, out: &mut [Isometry3<f64>]) {
        let ks = self.kinematic_state(q);
        for (o, f) in out.iter_mut().zip(ks.frames.iter()) {
            *o = f.to_isometry();
        }
    }

    fn jacobian(&self, q: &JVec<N>) -> super::Jacobian<N> {
        let ks = self.kinematic_state(q);
        self.point_jacobian(&ks, &ks.ee.p)
    }

    fn jdot_qd(&self, q: &JVec<N>, qd: &JVec<N>) -> Vector6<f64> {
        let ks = self.kinematic_state(q);
        let (v, sdot) = self.velocities(&ks, qd);
        self.jdot_qd_from(&ks, &v, &sdot, qd)
    }

    fn mass_matrix(&self, q: &JVec<N>) -> JMat<N> {
        let ks = self.kinematic_state(q);
        let inertias = self.inertias(&ks);
        self.crba_with(&ks, &inertias)
    }

    fn gravity(&self, q: &JVec<N>) -> JVec<N> {
        let ks = self.kinematic_state(q);
        let inertias = self.inertias(&ks);
        self.rnea_with(&ks, &inertias, &JVec::zeros(), &JVec::zeros(), true, None)
    }

    fn coriolis(&self, q: &JVec<N>, qd: &JVec<N>) -> JVec<N> {
        let ks = self.kinematic_state(q);
        let inertias = self.inertias(&ks);
        self.rnea_with(&ks, &inertias, qd, &JVec::zeros(), false, None)
    }

    fn coriolis_matrix(&self, q: &JVec<N>, qd: &JVec<N>) -> JMat<N> {
        let ks = self.kinematic_state(q);
        let inertias = self.inertias(&ks);
        let (v, sdot) = self.velocities(&ks, qd);
        // suffix[l] accumulates sum_{i >= m} B_{i,l} while m walks from the tip to the base,
        // with B_{i,l} = I_i Sdot_l + v_i x* (I_i S_l) for l <= i.
        let mut suffix = [Vector6::zeros(); N];
        let mut c = JMat::<N>::zeros();
        for m in (0..N).rev() {
            for l in 0..=m {
                let b = inertias[m].apply(&sdot[l])
                    + cross_force(&v[m], &inertias[m].apply(&ks.axes[l]));
                suffix[l] += b;
            }
            // Row m, columns l <= m use max(m, l) = m; column m, rows k < m also use m.
            for l in 0..=m {
                c[(m, l)] = ks.axes[m].dot(&suffix[l]);
            }
            for k in 0..m {
                c[(k, m)] = ks.axes[k].dot(&suffix[m]);
            }
        }
        c
    }

    fn friction(&self, _q: &JVec<N>, qd: &JVec<N>) -> JVec<N> {
        self.friction_at(qd)
    }

    fn inverse_dynamics(
        &self,
        q: &JVec<N>,
        qd: &JVec<N>,
        qdd: &JVec<N>,
        wrench: Option<&Vector6<f64>>,
    ) -> JVec<N> {
        let ks = self.kinematic_state(q);
        let inertias = self.inertias(&ks);
        self.rnea_with(&ks, &inertias, qd, qdd, true, wrench) + self.armature_torque(qdd)
            - self.friction_at(qd)
    }

    fn forward_dynamics(
        &self,
        q: &JVec<N>,
        qd: &JVec<N>,
        tau: &JVec<N>,
        wrench: Option<&Vector6<f64>>,
    ) -> JVec<N> {
        let ks = self.kinematic_state(q);
        let inertias = self.inertias(&ks);
        let m = self.crba_with(&ks, &inertias);
        let bias = self.rnea_with(&ks, &inertias, qd, &JVec::zeros(), true, wrench);
        let rhs = tau + self.friction_at(qd) - bias;
        solve_spd(m, rhs)
    }

    fn cycle_terms(&self, q: &JVec<N>, qd: &JVec<N>) -> CycleTerms<N> {
        let ks = self.kinematic_state(q);
        let inertias = self.inertias(&ks);
        let (v, sdot) = self.velocities(&ks, qd);
        let zero = JVec::zeros();
        CycleTerms {
            pose: ks.ee.to_isometry(),
            jacobian: self.point_jacobian(&ks, &ks.ee.p),
            jdot_qd: self.jdot_qd_from(&ks, &v, &sdot, qd),
            mass: self.crba_with(&ks, &inertias),
            coriolis: self.rnea_with(&ks, &inertias, qd, &zero, false, None),
            gravity: self.rnea_with(&ks, &inertias, &zero, &zero, true, None),
        }
    }

    fn singular_conditions(&self, q: &JVec<N>) -> SingularConditions {
        match self.singular {
            Some(f) => f(self, q),
            None => SingularConditions::NONE,
        }
    }
}

#[cfg(test)]
mod tests {
    use crate::model::{puma560, JMat, JVec, RobotModel};

    fn state(seed: u64) -> (JVec<6>, JVec<6>, JVec<6>) {
        // Small deterministic pseudo-random generator (no dev-dependency needed here).
        let mut x = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        let mut next = || {
            x = x
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((x >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        };
        let q = JVec::<6>::from_fn(|_, _| 3.0 * next());
        let qd = JVec::<6>::from_fn(|_, _| 2.0 * next());
        let qdd = JVec::<6>::from_fn(|_, _| 5.0 * next());
        (q, qd, qdd)
    }

    #[test]
    fn rnea_equals_mass_matrix_coriolis_and_gravity() {
        let robot = puma560().to_rigid();
        for seed in 0..20 {
            let (q, qd, qdd) = state(seed);
            let tau = robot.inverse_dynamics(&q, &qd, &qdd, None);
            let m = robot.mass_matrix(&q);
            let c = robot.coriolis_matrix(&q, &qd);
            let expected = m * qdd + c * qd + robot.gravity(&q);
            assert!((tau - expected).norm() < 1e-10, "{tau} vs {expected}");
            assert!((robot.coriolis(&q, &qd) - c * qd).norm() < 1e-10);
        }
    }

    #[test]
    fn mdot_minus_two_c_is_skew_symmetric() {
        let robot = puma560();
        for seed in 0..20 {
            let (q, qd, _) = state(seed);
            let h = 1e-6;
            let mdot: JMat<6> =
                (robot.mass_matrix(&(q + qd * h)) - robot.mass_matrix(&(q - qd * h))) / (2.0 * h);
            let n = mdot - robot.coriolis_matrix(&q, &qd) * 2.0;
            assert!(
                (n + n.transpose()).norm() < 1e-7,
                "{}",
                (n + n.transpose()).norm()
            );
        }
    }

    #[test]
    fn forward_dynamics_inverts_inverse_dynamics() {
        let robot = puma560();
        for seed in 0..20 {
            let (q, qd, qdd) = state(seed);
            let tau = robot.inverse_dynamics(&q, &qd, &qdd, None);
            let back = robot.forward_dynamics(&q, &qd, &tau, None);
            assert!((back - qdd).norm() < 1e-8, "{back} vs {qdd}");
        }
    }

    #[test]
    fn jdot_qd_matches_finite_difference_of_jacobian() {
        let robot = puma560();
        for seed in 0..20 {
            let (q, qd, _) = state(seed);
            let h = 1e-6;
            let jd = (robot.jacobian(&(q + qd * h)) - robot.jacobian(&(q - qd * h))) / (2.0 * h);
            assert!((jd * qd - robot.jdot_qd(&q, &qd)).norm() < 1e-6);
        }
    }

    #[test]
    fn wrench_maps_through_the_jacobian_transpose() {
        let robot = puma560().to_rigid();
        let (q, qd, qdd) = state(3);
        let w = nalgebra::Vector6::new(10.0, -5.0, 3.0, 1.0, 0.5, -2.0);
        let with = robot.inverse_dynamics(&q, &qd, &qdd, Some(&w));
        let without = robot.inverse_dynamics(&q, &qd, &qdd, None);
        assert!((without - with - robot.jacobian(&q).transpose() * w).norm() < 1e-10);
    }
}
