//! Robots modelled through an augmented rigid robot (Della Santina et al., IJRR 2020): rigid
//! links and planar constant-curvature soft segments in series. The robot of the seed paper
//! with its parameters is in [`super::hyriso`].
//!
//! Configuration `q` (N values) holds the revolute joint angles and the curvature angles of
//! the soft segments. Each soft segment of length `L` becomes the RPPR chain
//! `[q/2, h(q), h(q), q/2]` with `h(q) = L sin(q/2)/q` ([`super::soft_segment`]); revolute
//! joints map one-to-one. So the augmented configuration is `xi = m(q)` (NA values), every
//! `xi_k` a function of exactly one `q_i`, and by the chain rule (`Jxi = dm/dq`):
//!
//! - `M = Jxi^T M_xi Jxi`, `g = Jxi^T g_xi`,
//! - `C = Jxi^T C_xi Jxi + Jxi^T M_xi Jxi_dot` (keeps `Mdot - 2C` skew-symmetric, because
//!   `Mdot - 2C = Jxi^T (M_xi_dot - 2 C_xi) Jxi + Jxi_dot^T M_xi Jxi - Jxi^T M_xi Jxi_dot`),
//! - `J = J_aug Jxi`, `Jdot qd = J_aug_dot xid + J_aug Jxi_dot qd`,
//! - passive elasticity and damping of the segments, `friction() = -(K q + D qd)`,
//!
//! and the full dynamics read `M qdd + C qd + D qd + K q + g = tau = A p` with `A` the
//! (diagonal) actuator mapping from the actuator inputs `p` (motor torque, chamber
//! pressure) to generalized forces.

use super::soft_segment::half_chord;
use super::{
    CycleTerms, JMat, JVec, Jacobian, JointLimits, RobotModel, SerialChain, SingularConditions,
    TaskSpace,
};
use nalgebra::{Isometry3, SMatrix, Vector6};

/// How one augmented coordinate depends on the configuration.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum AugmentedCoordinate {
    /// `xi = q[i]` (a revolute joint).
    Joint { q: usize },
    /// `xi = q[i] / 2` (the two revolute joints of an RPPR segment).
    HalfAngle { q: usize },
    /// `xi = L sin(q[i]/2) / q[i]` (the two prismatic joints of an RPPR segment).
    HalfChord { q: usize, length: f64 },
}

impl AugmentedCoordinate {
    fn index(&self) -> usize {
        match *self {
            Self::Joint { q } | Self::HalfAngle { q } | Self::HalfChord { q, .. } => q,
        }
    }

    /// Value, first and second derivative with respect to the configuration variable.
    #[inline]
    fn eval(&self, qi: f64) -> (f64, f64, f64) {
        match *self {
            Self::Joint { .. } => (qi, 1.0, 0.0),
            Self::HalfAngle { .. } => (0.5 * qi, 0.5, 0.0),
            Self::HalfChord { length, .. } => {
                let hc = half_chord(length, qi);
                (hc.h, hc.dh, hc.ddh)
            }
        }
    }
}

/// Augmented configuration, its velocity and the map's derivatives at one state.
#[derive(Clone, Copy, Debug)]
pub struct AugmentedState<const N: usize, const NA: usize> {
    pub xi: JVec<NA>,
    pub xid: JVec<NA>,
    /// `Jxi = d xi / d q`.
    pub jxi: SMatrix<f64, NA, N>,
    /// `Jxi_dot qd`.
    pub jxi_dot_qd: JVec<NA>,
}

/// A robot whose dynamics are those of an augmented rigid chain constrained to `xi = m(q)`.
#[derive(Clone, Debug)]
pub struct HybridRobot<const N: usize, const NA: usize> {
    name: String,
    /// The augmented rigid robot (always rigid: no armature, no friction of its own).
    augmented: SerialChain<NA>,
    map: [AugmentedCoordinate; NA],
    /// Diagonal of the stiffness matrix K, N m/rad (zero for revolute joints).
    stiffness: JVec<N>,
    /// Diagonal of the damping matrix D, N m s/rad.
    damping: JVec<N>,
    /// Diagonal of the actuator mapping A (generalized force per unit actuator input).
    actuation: JVec<N>,
    /// Which configuration variables are soft-segment curvatures.
    is_curvature: [bool; N],
    limits: JointLimits<N>,
    task_space: TaskSpace,
    rigid: bool,
}

impl<const N: usize, const NA: usize> HybridRobot<N, NA> {
    /// A hybrid robot from its augmented chain and the map. `stiffness`, `damping` and
    /// `actuation` are the diagonals of K, D and A.
    pub fn new(
        name: impl Into<String>,
        augmented: SerialChain<NA>,
        map: [AugmentedCoordinate; NA],
        stiffness: JVec<N>,
        damping: JVec<N>,
        actuation: JVec<N>,
    ) -> Self {
        let mut is_curvature = [false; N];
        for c in &map {
            assert!(
                c.index() < N,
                "augmented coordinate refers to q[{}] of {N}",
                c.index()
            );
            if let AugmentedCoordinate::HalfChord { q, .. } = c {
                is_curvature[*q] = true;
            }
        }
        Self {
            name: name.into(),
            augmented: augmented.to_rigid(),
            map,
            stiffness,
            damping,
            actuation,
            is_curvature,
            limits: JointLimits::unlimited(),
            task_space: TaskSpace::Planar { orientation: false },
            rigid: false,
        }
    }

    /// The same robot under another registry name (a robot file names its robot).
    pub fn with_name(mut self, name: impl Into<String>) -> Self {
        self.name = name.into();
        self
    }

    pub fn with_limits(mut self, limits: JointLimits<N>) -> Self {
        self.limits = limits;
        self
    }

    pub fn with_task_space(mut self, task_space: TaskSpace) -> Self {
        self.task_space = task_space;
        self
    }

    /// The same robot without the passive stiffness and damping terms (`--rigid`): only the
    /// augmented rigid-body dynamics remain.
    pub fn to_rigid(&self) -> Self {
        let mut r = self.clone();
        r.rigid = true;
        r
    }

    /// The same robot with every mass and inertia multiplied by `mass_factor` and K, D by
    /// `elastic_factor`: a deliberately perturbed controller model.
    pub fn to_scaled(&self, mass_factor: f64, elastic_factor: f64) -> Self {
        let mut r = self.clone();
        r.augmented = r.augmented.to_scaled_dynamics(mass_factor);
        r.stiffness *= elastic_factor;
        r.damping *= elastic_factor;
        r
    }

    /// The augmented rigid robot.
    pub fn augmented(&self) -> &SerialChain<NA> {
        &self.augmented
    }

    /// Curvature stiffness matrix K (diagonal), N m/rad.
    pub fn stiffness_matrix(&self) -> JMat<N> {
        JMat::from_diagonal(&self.stiffness)
    }

    /// Curvature damping matrix D (diagonal), N m s/rad.
    pub fn damping_matrix(&self) -> JMat<N> {
        JMat::from_diagonal(&self.damping)
    }

    /// Actuator mapping A (diagonal): `tau = A p`.
    pub fn actuator_mapping(&self) -> JMat<N> {
        JMat::from_diagonal(&self.actuation)
    }

    /// Whether configuration variable `i` is a curvature (otherwise a revolute joint angle).
    pub fn is_curvature(&self, i: usize) -> bool {
        self.is_curvature[i]
    }

    /// The map `xi = m(q)` and its derivatives at `(q, qd)`.
    pub fn augmented_state(&self, q: &JVec<N>, qd: &JVec<N>) -> AugmentedState<N, NA> {
        let mut s = AugmentedState {
            xi: JVec::zeros(),
            xid: JVec::zeros(),
            jxi: SMatrix::zeros(),
            jxi_dot_qd: JVec::zeros(),
        };
        for (k, c) in self.map.iter().enumerate() {
            let i = c.index();
            let (v, d, dd) = c.eval(q[i]);
            s.xi[k] = v;
            s.jxi[(k, i)] = d;
            s.xid[k] = d * qd[i];
            s.jxi_dot_qd[k] = dd * qd[i] * qd[i];
        }
        s
    }

    /// `Jxi_dot = d/dt (d xi / d q)`.
    pub fn jxi_dot(&self, q: &JVec<N>, qd: &JVec<N>) -> SMatrix<f64, NA, N> {
        let mut out = SMatrix::<f64, NA, N>::zeros();
        for (k, c) in self.map.iter().enumerate() {
            let i = c.index();
            out[(k, i)] = c.eval(q[i]).2 * qd[i];
        }
        out
    }

    /// Passive generalized forces `-(K q + D qd)`.
    fn passive(&self, q: &JVec<N>, qd: &JVec<N>) -> JVec<N> {
        if self.rigid {
            return JVec::zeros();
        }
        -(self.stiffness.component_mul(q) + self.damping.component_mul(qd))
    }

    fn project_mass(&self, s: &AugmentedState<N, NA>) -> JMat<N> {
        let m_xi = self.augmented.mass_matrix(&s.xi);
        let m = s.jxi.transpose() * m_xi * s.jxi;
        // Symmetrize away the rounding of the triple product.
        (m + m.transpose()) * 0.5
    }
}

impl<const N: usize, const NA: usize> RobotModel<N> for HybridRobot<N, NA> {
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
        let s = self.augmented_state(q, &JVec::zeros());
        self.augmented.fk(&s.xi)
    }

    fn frame_count(&self) -> usize {
        NA
    }

    fn frames_to(&self, q: &JVec<N>, out: &mut [Isometry3<f64>]) {
        let s = self.augmented_state(q, &JVec::zeros());
        self.augmented.frames_to(&s.xi, out);
    }

    fn jacobian(&self, q: &JVec<N>) -> Jacobian<N> {
        let s = self.augmented_state(q, &JVec::zeros());
        self.augmented.jacobian(&s.xi) * s.jxi
    }

    fn jdot_qd(&self, q: &JVec<N>, qd: &JVec<N>) -> Vector6<f64> {
        let s = self.augmented_state(q, qd);
        self.augmented.jdot_qd(&s.xi, &s.xid) + self.augmented.jacobian(&s.xi) * s.jxi_dot_qd
    }

    fn mass_matrix(&self, q: &JVec<N>) -> JMat<N> {
        let s = self.augmented_state(q, &JVec::zeros());
        self.project_mass(&s)
    }

    fn gravity(&self, q: &JVec<N>) -> JVec<N> {
        let s = self.augmented_state(q, &JVec::zeros());
        s.jxi.transpose() * self.augmented.gravity(&s.xi)
    }

    fn coriolis(&self, q: &JVec<N>, qd: &JVec<N>) -> JVec<N> {
        let s = self.augmented_state(q, qd);
        let c_xi = self.augmented.coriolis(&s.xi, &s.xid);
        let m_xi = self.augmented.mass_matrix(&s.xi);
        s.jxi.transpose() * (c_xi + m_xi * s.jxi_dot_qd)
    }

    fn coriolis_matrix(&self, q: &JVec<N>, qd: &JVec<N>) -> JMat<N> {
        let s = self.augmented_state(q, qd);
        let c_xi = self.augmented.coriolis_matrix(&s.xi, &s.xid);
        let m_xi = self.augmented.mass_matrix(&s.xi);
        let jxi_dot = self.jxi_dot(q, qd);
        s.jxi.transpose() * (c_xi * s.jxi + m_xi * jxi_dot)
    }

    fn friction(&self, q: &JVec<N>, qd: &JVec<N>) -> JVec<N> {
        self.passive(q, qd)
    }

    fn inverse_dynamics(
        &self,
        q: &JVec<N>,
        qd: &JVec<N>,
        qdd: &JVec<N>,
        wrench: Option<&Vector6<f64>>,
    ) -> JVec<N> {
        let s = self.augmented_state(q, qd);
        let xidd = s.jxi * qdd + s.jxi_dot_qd;
        // The augmented chain is rigid, so its inverse dynamics are the rigid-body RNEA with
        // gravity and the wrench; J_aug^T w projects to Jxi^T J_aug^T w = J^T w.
        let tau_xi = self
            .augmented
            .inverse_dynamics(&s.xi, &s.xid, &xidd, wrench);
        s.jxi.transpose() * tau_xi - self.passive(q, qd)
    }

    fn forward_dynamics(
        &self,
        q: &JVec<N>,
        qd: &JVec<N>,
        tau: &JVec<N>,
        wrench: Option<&Vector6<f64>>,
    ) -> JVec<N> {
        let s = self.augmented_state(q, qd);
        let m = self.project_mass(&s);
        // Bias: everything but M qdd, i.e. inverse dynamics at qdd = 0.
        let tau_xi = self
            .augmented
            .inverse_dynamics(&s.xi, &s.xid, &s.jxi_dot_qd, wrench);
        let bias = s.jxi.transpose() * tau_xi - self.passive(q, qd);
        super::solve_spd(m, tau - bias)
    }

    fn cycle_terms(&self, q: &JVec<N>, qd: &JVec<N>) -> CycleTerms<N> {
        let s = self.augmented_state(q, qd);
        let aug = self.augmented.cycle_terms(&s.xi, &s.xid);
        let m = s.jxi.transpose() * aug.mass * s.jxi;
        let jt = s.jxi.transpose();
        CycleTerms {
            pose: aug.pose,
            jacobian: aug.jacobian * s.jxi,
            jdot_qd: aug.jdot_qd + aug.jacobian * s.jxi_dot_qd,
            mass: (m + m.transpose()) * 0.5,
            coriolis: jt * (aug.coriolis + aug.mass * s.jxi_dot_qd),
            gravity: jt * aug.gravity,
        }
    }

    fn singular_conditions(&self, _q: &JVec<N>) -> SingularConditions {
        SingularConditions::NONE
    }
}
