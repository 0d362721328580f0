//! The planar 2R2S hybrid rigid-soft robot of the HyRiSo review (rigid, rigid, soft, soft):
//! its parameters, its robot file and the augmented rigid chain built from them
//! ([`super::augmented`]).

use super::augmented::{AugmentedCoordinate, HybridRobot};
use super::{Inertial, JVec, Joint, JointKind, JointLimits, SerialChain, TaskSpace};
use nalgebra::{Isometry3, Matrix3, Translation3, UnitQuaternion, Vector3};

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
    pub fn validate(&self) -> Result<(), HyrisoParamsError> {
        let all = |v: &[f64], ok: fn(f64) -> bool| v.iter().all(|x| x.is_finite() && ok(*x));
        let positive = |x: f64| x > 0.0;
        let non_negative = |x: f64| x >= 0.0;
        if !all(&self.rigid_length, positive) || !all(&self.soft_length, positive) {
            return Err(HyrisoParamsError::Lengths);
        }
        if !all(&self.rigid_mass, positive)
            || !all(&self.soft_mass, non_negative)
            || !all(&self.motor_mass, non_negative)
            || !all(&[self.ee_mass], non_negative)
        {
            return Err(HyrisoParamsError::Masses);
        }
        // Without these two inertias M is singular at straight segments (docs/models.md).
        if !all(&self.motor_inertia, non_negative)
            || !all(&[self.motor_inertia[2], self.ee_inertia], positive)
        {
            return Err(HyrisoParamsError::Inertias);
        }
        if !all(&self.stiffness, non_negative) || !all(&self.damping, non_negative) {
            return Err(HyrisoParamsError::Elastic);
        }
        if !all(&self.joint_actuation, |x| x != 0.0) || !all(&self.soft_actuation, |x| x != 0.0) {
            return Err(HyrisoParamsError::Actuation);
        }
        if !all(&self.q_limit, positive)
            || !all(&self.qd_max, positive)
            || !all(&self.tau_max, positive)
        {
            return Err(HyrisoParamsError::Limits);
        }
        Ok(())
    }
}

/// Parameters for which the 2R2S model is not physical or its M is singular.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum HyrisoParamsError {
    #[error("rigid_length and soft_length must be positive")]
    Lengths,
    #[error("rigid_mass must be positive, the other masses non-negative")]
    Masses,
    #[error(
        "motor_inertia[2] and ee_inertia must be positive (M is singular at straight segments otherwise)"
    )]
    Inertias,
    #[error("stiffness and damping must be non-negative")]
    Elastic,
    #[error("actuator mappings must be finite and non-zero")]
    Actuation,
    #[error("q_limit, qd_max and tau_max must be positive")]
    Limits,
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
    Invalid {
        name: String,
        what: HyrisoParamsError,
    },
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
        hyriso_from(&self.parameters).with_name(self.name.clone())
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
        // No mass, but possibly a rotational inertia (the regressor's unit models build a
        // link with only its housing's inertia).
        let mut i = Matrix3::zeros();
        i[(2, 2)] = izz;
        return Inertial {
            m: 0.0,
            r: Vector3::zeros(),
            i,
        };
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
