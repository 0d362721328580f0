//! Hybrid rigid-soft (HyRiSo) robots: rigid links and planar constant-curvature soft
//! segments in series, modelled through an augmented rigid robot.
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
    CycleTerms, Inertial, JMat, JVec, Jacobian, Joint, JointKind, JointLimits, RobotModel,
    SerialChain, SingularConditions, TaskSpace,
};
use nalgebra::{Isometry3, Matrix3, SMatrix, Translation3, UnitQuaternion, Vector3, Vector6};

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

/// Parameters of the planar 2R2S HyRiSo robot (rigid, rigid, soft, soft; every joint
/// revolute). SI units. See docs/models.md for where each value comes from.
#[derive(Clone, Copy, Debug, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HyrisoParams {
    /// Rigid link lengths, m.
    pub rigid_length: [f64; 2],
    /// Rigid link masses (lumped at each link's midpoint), kg.
    pub rigid_mass: [f64; 2],
    /// Soft segment lengths, m.
    pub soft_length: [f64; 2],
    /// Soft segment masses (lumped at the midpoint of each segment's chord), kg.
    pub soft_mass: [f64; 2],
    /// Motor masses of revolute joints 2, 3 and 4 (joint 1's motor sits on the base), kg.
    pub motor_mass: [f64; 3],
    /// Rotational inertia of those motors' housings about their joint axis, kg m^2. Each
    /// housing is fixed to the distal end of the link before its joint (for joint 4: the
    /// tip of soft segment 3, turning with the tip tangent).
    pub motor_inertia: [f64; 3],
    /// End-effector mass at the tip, kg.
    pub ee_mass: f64,
    /// End-effector rotational inertia about the tip (z), kg m^2.
    pub ee_inertia: f64,
    /// Curvature stiffness of the soft segments, N m/rad.
    pub stiffness: [f64; 2],
    /// Curvature damping of the soft segments, N m s/rad.
    pub damping: [f64; 2],
    /// Actuator mapping: revolute joints, N m per N m of motor torque command.
    pub joint_actuation: [f64; 4],
    /// Actuator mapping: soft segments, N m of generalized curvature force per kPa.
    pub soft_actuation: [f64; 2],
    /// Symmetric position limits |q_i| <= q_limit_i (rad).
    pub q_limit: [f64; 6],
    /// Velocity limits, rad/s.
    pub qd_max: [f64; 6],
    /// Generalized force limits, N m.
    pub tau_max: [f64; 6],
}

impl HyrisoParams {
    /// The parameters of the `hyriso` robot, from `core/data/hyriso.toml` (chosen, the seed
    /// gives none; docs/models.md).
    pub fn nominal() -> HyrisoParams {
        HyrisoFile::from_toml_str(HYRISO_TOML)
            .expect("embedded hyriso.toml is valid")
            .parameters
    }

    /// Reject parameters for which the model is not physical or M is singular.
    pub fn validate(&self) -> Result<(), &'static str> {
        let all = |v: &[f64], ok: fn(f64) -> bool| v.iter().all(|x| x.is_finite() && ok(*x));
        let positive = |x: f64| x > 0.0;
        let non_negative = |x: f64| x >= 0.0;
        if !all(&self.rigid_length, positive) || !all(&self.soft_length, positive) {
            return Err("rigid_length and soft_length must be positive");
        }
        if !all(&self.rigid_mass, positive)
            || !all(&self.soft_mass, non_negative)
            || !all(&self.motor_mass, non_negative)
            || !all(&[self.ee_mass], non_negative)
        {
            return Err("rigid_mass must be positive, the other masses non-negative");
        }
        // Without these two inertias M is singular at straight segments (docs/models.md).
        if !all(&self.motor_inertia, non_negative)
            || !all(&[self.motor_inertia[2], self.ee_inertia], positive)
        {
            return Err("motor_inertia[2] and ee_inertia must be positive (M is singular at straight segments otherwise)");
        }
        if !all(&self.stiffness, non_negative) || !all(&self.damping, non_negative) {
            return Err("stiffness and damping must be non-negative");
        }
        if !all(&self.joint_actuation, |x| x != 0.0) || !all(&self.soft_actuation, |x| x != 0.0) {
            return Err("actuator mappings must be finite and non-zero");
        }
        if !all(&self.q_limit, positive)
            || !all(&self.qd_max, positive)
            || !all(&self.tau_max, positive)
        {
            return Err("q_limit, qd_max and tau_max must be positive");
        }
        Ok(())
    }
}

/// The project's hyriso definition.
pub const HYRISO_TOML: &str = include_str!("../../data/hyriso.toml");

/// Why a hybrid-robot file could not be turned into a model.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum HyrisoFileError {
    #[error("hybrid robot file: {0}")]
    Parse(String),
    #[error("hybrid robot file '{name}': kind '{kind}' is not supported (expected hybrid_2r2s)")]
    Kind { name: String, kind: String },
    #[error("hybrid robot file '{name}': {what}")]
    Invalid { name: String, what: &'static str },
}

/// A hybrid rigid-soft robot file: `name`, `kind = "hybrid_2r2s"` and a `[parameters]`
/// table with the fields of [`HyrisoParams`].
#[derive(Debug, Clone, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HyrisoFile {
    pub name: String,
    pub kind: String,
    pub parameters: HyrisoParams,
}

impl HyrisoFile {
    pub fn from_toml_str(text: &str) -> Result<Self, HyrisoFileError> {
        let file: HyrisoFile =
            toml::from_str(text).map_err(|e| HyrisoFileError::Parse(e.message().to_string()))?;
        if file.kind != "hybrid_2r2s" {
            return Err(HyrisoFileError::Kind {
                name: file.name,
                kind: file.kind,
            });
        }
        file.parameters
            .validate()
            .map_err(|what| HyrisoFileError::Invalid {
                name: file.name.clone(),
                what,
            })?;
        Ok(file)
    }

    /// The robot this file describes.
    pub fn to_robot(&self) -> Hyriso {
        let mut robot = hyriso_from(&self.parameters);
        robot.name = self.name.clone();
        robot
    }
}

/// Configuration layout of `hyriso`: `q = [theta1, theta2, theta3, kappa3, theta4, kappa4]`
/// (joint angles of the four revolute joints, curvature angles of the two soft segments).
pub const HYRISO_COORDINATES: [&str; 6] =
    ["theta1", "theta2", "theta3", "kappa3", "theta4", "kappa4"];

/// The 2R2S HyRiSo robot: 6 configuration variables, 12 augmented joints.
pub type Hyriso = HybridRobot<6, 12>;

/// Point masses `(m, r)` in one link frame as an [`Inertial`] (mass, centre of mass and
/// rotational inertia about it), plus an extra rotational inertia `izz` about z.
fn lumped(points: &[(f64, Vector3<f64>)], izz: f64) -> Inertial {
    let m: f64 = points.iter().map(|p| p.0).sum();
    if m == 0.0 {
        return Inertial::massless();
    }
    let c = points
        .iter()
        .fold(Vector3::zeros(), |acc, p| acc + p.1 * p.0)
        / m;
    let mut i = Matrix3::zeros();
    for (mk, rk) in points {
        let d = rk - c;
        i += (Matrix3::identity() * d.norm_squared() - d * d.transpose()) * *mk;
    }
    i[(2, 2)] += izz;
    Inertial { m, r: c, i }
}

fn revolute_z(fixed_x: f64, inertial: Inertial) -> Joint {
    Joint::new(
        JointKind::Revolute,
        Vector3::z(),
        Isometry3::from_parts(
            Translation3::new(fixed_x, 0.0, 0.0),
            UnitQuaternion::identity(),
        ),
        inertial,
    )
}

fn prismatic_x(inertial: Inertial) -> Joint {
    Joint::new(
        JointKind::Prismatic,
        Vector3::x(),
        Isometry3::identity(),
        inertial,
    )
}

/// Build the 2R2S HyRiSo robot (named `hyriso`) from its parameters. Call
/// [`HyrisoParams::validate`] first for parameters from outside the program.
pub fn hyriso_from(p: &HyrisoParams) -> Hyriso {
    let o = Vector3::zeros();
    let [l1, l2] = p.rigid_length;
    let [ls3, ls4] = p.soft_length;
    let none = Inertial::massless();
    // Link frames sit at the distal end of each rigid link, so a link's midpoint is at
    // -L/2 along its x axis and the next joint's motor at the frame origin.
    let joints = [
        // theta1: rigid link 1 with motor 2 at its tip.
        revolute_z(
            l1,
            lumped(
                &[
                    (p.rigid_mass[0], Vector3::new(-0.5 * l1, 0.0, 0.0)),
                    (p.motor_mass[0], o),
                ],
                p.motor_inertia[0],
            ),
        ),
        // theta2: rigid link 2 with motor 3 at its tip.
        revolute_z(
            l2,
            lumped(
                &[
                    (p.rigid_mass[1], Vector3::new(-0.5 * l2, 0.0, 0.0)),
                    (p.motor_mass[1], o),
                ],
                p.motor_inertia[1],
            ),
        ),
        // theta3: the revolute joint at the base of soft segment 3.
        revolute_z(0.0, none),
        // Segment 3 as RPPR: half the bend, half chord (mass at the chord midpoint), the
        // other half chord, the other half of the bend to the tip tangent, which carries
        // motor 4. The housing's rotational inertia matters: with point masses only, the
        // motion (theta3, kappa3, theta4) = (-1, 2, -1) of a straight segment 3 moves no
        // mass to first order (the chord does not change), and M would be singular there.
        revolute_z(0.0, none),
        prismatic_x(lumped(&[(p.soft_mass[0], o)], 0.0)),
        prismatic_x(none),
        revolute_z(0.0, lumped(&[(p.motor_mass[2], o)], p.motor_inertia[2])),
        // theta4, then segment 4 as RPPR carrying the end effector at its tip frame (its
        // rotational inertia keeps M positive definite at kappa4 = 0 for the same reason).
        revolute_z(0.0, none),
        revolute_z(0.0, none),
        prismatic_x(lumped(&[(p.soft_mass[1], o)], 0.0)),
        prismatic_x(none),
        revolute_z(0.0, lumped(&[(p.ee_mass, o)], p.ee_inertia)),
    ];
    use AugmentedCoordinate::{HalfAngle, HalfChord, Joint as J};
    let map = [
        J { q: 0 },
        J { q: 1 },
        J { q: 2 },
        HalfAngle { q: 3 },
        HalfChord { q: 3, length: ls3 },
        HalfChord { q: 3, length: ls3 },
        HalfAngle { q: 3 },
        J { q: 4 },
        HalfAngle { q: 5 },
        HalfChord { q: 5, length: ls4 },
        HalfChord { q: 5, length: ls4 },
        HalfAngle { q: 5 },
    ];
    // Horizontal plane: gravity along -z, parallel to every joint axis, exerts no torque.
    let chain = SerialChain::new("hyriso-augmented", joints, Vector3::new(0.0, 0.0, -9.81))
        .with_task_space(TaskSpace::Planar { orientation: false });
    let k = JVec::<6>::from([0.0, 0.0, 0.0, p.stiffness[0], 0.0, p.stiffness[1]]);
    let d = JVec::<6>::from([0.0, 0.0, 0.0, p.damping[0], 0.0, p.damping[1]]);
    let a = JVec::<6>::from([
        p.joint_actuation[0],
        p.joint_actuation[1],
        p.joint_actuation[2],
        p.soft_actuation[0],
        p.joint_actuation[3],
        p.soft_actuation[1],
    ]);
    let limits = JointLimits {
        q_min: -JVec::from(p.q_limit),
        q_max: JVec::from(p.q_limit),
        qd_max: JVec::from(p.qd_max),
        qdd_max: JVec::repeat(f64::INFINITY),
        tau_max: JVec::from(p.tau_max),
    };
    HybridRobot::new("hyriso", chain, map, k, d, a)
        .with_limits(limits)
        .with_task_space(TaskSpace::Planar { orientation: false })
}

/// The `hyriso` robot with its nominal parameters (`core/data/hyriso.toml`).
pub fn hyriso() -> Hyriso {
    HyrisoFile::from_toml_str(HYRISO_TOML)
        .expect("embedded hyriso.toml is valid")
        .to_robot()
}
