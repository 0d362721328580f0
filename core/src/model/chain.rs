//! Serial-chain description: joints, link inertials and drives.

use super::{JVec, JointLimits, SingularConditions, TaskSpace};
use nalgebra::{Isometry3, Matrix3, Translation3, UnitQuaternion, Vector3};

/// Joint type.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JointKind {
    Revolute,
    Prismatic,
}

/// Mass properties of the link carried by a joint, in that link's frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Inertial {
    /// Mass, kg.
    pub m: f64,
    /// Centre of mass in the link frame, m.
    pub r: Vector3<f64>,
    /// Inertia tensor about the centre of mass, link frame, kg m^2.
    pub i: Matrix3<f64>,
}

impl Inertial {
    pub fn massless() -> Self {
        Self {
            m: 0.0,
            r: Vector3::zeros(),
            i: Matrix3::zeros(),
        }
    }

    /// From the `[Ixx, Iyy, Izz, Ixy, Iyz, Ixz]` layout of the robot files.
    pub fn from_parts(m: f64, r: [f64; 3], i: [f64; 6]) -> Self {
        let [xx, yy, zz, xy, yz, xz] = i;
        Self {
            m,
            r: Vector3::from(r),
            i: Matrix3::new(xx, xy, xz, xy, yy, yz, xz, yz, zz),
        }
    }
}

/// Motor and transmission of one joint (motor-side quantities, as in Corke's models).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Drive {
    /// Motor rotor inertia, kg m^2 (motor side).
    pub jm: f64,
    /// Gear ratio (signed; only |G| matters for the dynamics).
    pub g: f64,
    /// Viscous friction coefficient, N m s/rad (motor side).
    pub b: f64,
    /// Coulomb friction `[for qd > 0, for qd < 0]`, N m (motor side; the second is negative).
    pub tc: [f64; 2],
}

impl Drive {
    pub const NONE: Drive = Drive {
        jm: 0.0,
        g: 1.0,
        b: 0.0,
        tc: [0.0, 0.0],
    };

    /// Reflected motor inertia at the joint, `Jm G^2`.
    pub fn armature(&self) -> f64 {
        self.jm * self.g * self.g
    }

    /// Friction torque acting on the joint at joint velocity `qd`:
    /// `-|G| (B |G| qd + Tc)`, with the Coulomb term chosen by the sign of `qd` (zero at rest).
    pub fn friction(&self, qd: f64) -> f64 {
        let g = self.g.abs();
        let coulomb = if qd > 0.0 {
            self.tc[0]
        } else if qd < 0.0 {
            self.tc[1]
        } else {
            0.0
        };
        // `+ 0.0` turns the -0.0 of a joint at rest into 0.0 (printed output stays clean).
        -g * (self.b * g * qd + coulomb) + 0.0
    }
}

/// Standard Denavit-Hartenberg parameters of a joint (kept for introspection and for the
/// robot-specific singular conditions).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dh {
    pub a: f64,
    pub d: f64,
    pub alpha: f64,
    pub offset: f64,
}

/// One joint and the link it moves.
///
/// The frame of link `i` is `frame(i-1) * motion(q_i) * fixed`, where `motion` rotates about
/// (revolute) or translates along (prismatic) `axis`, a unit vector in frame `i-1`. Standard
/// DH is the special case `axis = z`, `motion = Rz(q + offset)`, `fixed = Tz(d) Tx(a) Rx(alpha)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Joint {
    pub kind: JointKind,
    pub axis: Vector3<f64>,
    /// Added to the joint variable before the motion is applied.
    pub offset: f64,
    fixed: Isometry3<f64>,
    /// `fixed` as a rotation matrix and translation, cached because the kinematic pass runs
    /// several times per control cycle.
    fixed_r: Matrix3<f64>,
    fixed_p: Vector3<f64>,
    pub inertial: Inertial,
    pub drive: Drive,
    pub dh: Option<Dh>,
}

impl Joint {
    /// A revolute joint from standard DH parameters.
    pub fn revolute_dh(dh: Dh, inertial: Inertial, drive: Drive) -> Self {
        let fixed = Isometry3::from_parts(
            Translation3::new(dh.a, 0.0, dh.d),
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), dh.alpha),
        );
        let mut joint = Self::new(JointKind::Revolute, Vector3::z(), fixed, inertial);
        joint.offset = dh.offset;
        joint.drive = drive;
        joint.dh = Some(dh);
        joint
    }

    /// A joint moving about/along `axis` (frame `i-1`), followed by `fixed`.
    pub fn new(
        kind: JointKind,
        axis: Vector3<f64>,
        fixed: Isometry3<f64>,
        inertial: Inertial,
    ) -> Self {
        Self {
            kind,
            axis: axis.normalize(),
            offset: 0.0,
            fixed,
            fixed_r: fixed.rotation.to_rotation_matrix().into_inner(),
            fixed_p: fixed.translation.vector,
            inertial,
            drive: Drive::NONE,
            dh: None,
        }
    }

    /// Transform from the moved joint frame to the link frame.
    pub fn fixed(&self) -> &Isometry3<f64> {
        &self.fixed
    }

    pub fn set_fixed(&mut self, fixed: Isometry3<f64>) {
        self.fixed = fixed;
        self.fixed_r = fixed.rotation.to_rotation_matrix().into_inner();
        self.fixed_p = fixed.translation.vector;
    }

    #[inline(always)]
    pub(crate) fn fixed_parts(&self) -> (&Matrix3<f64>, &Vector3<f64>) {
        (&self.fixed_r, &self.fixed_p)
    }
}

/// Robot-specific singular-condition function.
pub type SingularFn<const N: usize> = fn(&SerialChain<N>, &JVec<N>) -> SingularConditions;

/// A serial chain of `N` joints.
#[derive(Clone, Debug)]
pub struct SerialChain<const N: usize> {
    pub(crate) name: String,
    pub(crate) joints: [Joint; N],
    /// World-to-base transform (pose of frame 0).
    pub(crate) base: Isometry3<f64>,
    /// Last-link-to-tool transform (the end-effector point and orientation).
    pub(crate) tool: Isometry3<f64>,
    /// Gravity acceleration in base coordinates, m/s^2.
    pub(crate) gravity: Vector3<f64>,
    pub(crate) limits: JointLimits<N>,
    pub(crate) task_space: TaskSpace,
    pub(crate) rigid: bool,
    pub(crate) singular: Option<SingularFn<N>>,
}

impl<const N: usize> SerialChain<N> {
    pub fn new(name: impl Into<String>, joints: [Joint; N], gravity: Vector3<f64>) -> Self {
        Self {
            name: name.into(),
            joints,
            base: Isometry3::identity(),
            tool: Isometry3::identity(),
            gravity,
            limits: JointLimits::unlimited(),
            task_space: TaskSpace::Spatial,
            rigid: false,
            singular: None,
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

    pub fn with_tool(mut self, tool: Isometry3<f64>) -> Self {
        self.tool = tool;
        self
    }

    pub fn with_base(mut self, base: Isometry3<f64>) -> Self {
        self.base = base;
        self
    }

    pub fn with_singular_conditions(mut self, f: SingularFn<N>) -> Self {
        self.singular = Some(f);
        self
    }

    /// The same chain without armature and friction (`--rigid`).
    pub fn to_rigid(&self) -> Self {
        let mut c = self.clone();
        c.rigid = true;
        c
    }

    /// The same chain with every mass and inertia multiplied by `factor` (and armature and
    /// friction, which scale the same way): a deliberately perturbed controller model.
    /// A thin caller of [`SerialChain::perturbed`] (module `perturbation`), unchecked as before.
    pub fn to_scaled_dynamics(&self, factor: f64) -> Self {
        self.scaled_unchecked(&super::ChainPerturbation::dynamics(factor))
    }

    pub fn joints(&self) -> &[Joint; N] {
        &self.joints
    }

    pub fn joints_mut(&mut self) -> &mut [Joint; N] {
        &mut self.joints
    }

    pub fn gravity_vector(&self) -> Vector3<f64> {
        self.gravity
    }

    pub fn set_gravity(&mut self, g: Vector3<f64>) {
        self.gravity = g;
    }

    pub fn limits_mut(&mut self) -> &mut JointLimits<N> {
        &mut self.limits
    }

    pub fn set_name(&mut self, name: impl Into<String>) {
        self.name = name.into();
    }

    /// Reflected motor inertia per joint (zero when rigid).
    pub fn armature(&self) -> JVec<N> {
        JVec::from_fn(|i, _| {
            if self.rigid {
                0.0
            } else {
                self.joints[i].drive.armature()
            }
        })
    }
}
