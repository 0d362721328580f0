//! Serial-chain kinematics and dynamics.
//!
//! Conventions (SI units, radians):
//! - Poses are base-to-end-effector [`Isometry3`]. Planar robots live in the base x-y plane
//!   (z = 0) and rotate about base z.
//! - Geometric Jacobians are 6 x N in the base frame with rows `[v; omega]`: linear velocity
//!   of the end-effector point first, angular velocity second.
//! - `wrench` arguments are the force and moment `[f; n]` that the *environment applies to the
//!   end effector*, in base coordinates, moment about the end-effector point. Inverse
//!   dynamics then reads `tau = M qdd + C qd + g - friction(qd) - J^T wrench`.
//! - The inertia matrix includes reflected motor inertia (`Jm G^2`) unless the model was
//!   built rigid ([`RobotModel::rigid`]).

mod augmented;
mod bounds;
mod chain;
mod compliance_bound;
mod ddarm;
mod dynamics;
mod elbow2;
mod hyriso;
mod kinematics;
mod limits;
mod linalg;
mod perturbation;
mod point_jacobian;
mod puma560;
mod registry;
mod robot_file;
mod singular;
mod soft_segment;
mod spatial;
mod symmetric_eigen;
mod urdf;

pub use augmented::{AugmentedCoordinate, AugmentedState, HybridRobot};
pub use bounds::{
    lumped_uncertainty_bound, model_bounds, model_pair_bounds, BoundsConfig, BoundsError,
    CoriolisBounds, FrictionBounds, GravityBounds, InfEstimate, LumpedUncertaintyBound, MassBounds,
    ModelBounds, ModelPairBounds, SupEstimate, UncertaintySample,
};
pub use chain::{Dh, Drive, Inertial, Joint, JointKind, SerialChain, SingularFn};
pub use compliance_bound::{
    cartesian_compliance, compliance_rows, path_compliance_bound, sigma_max_q_first_order,
    CartesianCompliance, ComplianceBoundError, GainInverse, PathBound,
};
pub use ddarm::{ddarm, ddarm_file, DDARM_TOML};
pub use elbow2::{
    elbow2, elbow2_estimated, elbow2_file, Elbow2Disturbance, ELBOW2_ESTIMATE_GAIN, ELBOW2_TOML,
};
pub use hyriso::{
    hyriso, hyriso_from, Hyriso, HyrisoFile, HyrisoFileError, HyrisoParams, HyrisoParamsError,
    HYRISO_COORDINATES, HYRISO_TOML,
};
pub use limits::JointLimits;
pub use linalg::{solve_lu, solve_spd};
pub use perturbation::{
    ChainPerturbation, Factor, HyrisoPerturbation, HyrisoPerturbationError, PerturbationError,
    PerturbationFactors,
};
pub use point_jacobian::{LinkPoint, PointJacobianError, PointKinematics};
pub use puma560::{puma560, puma560_file, puma560_singular_conditions, PUMA560_TOML};
pub use registry::{
    default_pose, joint_vector, robot_by_name, AnyRobot, AnyRobotFileError, OwnedRobotVisitor,
    RobotVisitor, UnknownRobotError, PUMA560_DEFAULT_POSE, ROBOT_NAMES,
};
pub use robot_file::{RobotFile, RobotFileError};
pub use singular::SingularConditions;
pub use soft_segment::{half_chord, tip_position, HalfChord};
pub use spatial::SpatialInertia;
pub use symmetric_eigen::{max_eigenvalue, min_eigenvalue, spectral_norm, symmetric_eigenvalues};
pub use urdf::{joint_motion, joint_origins, robot_urdf, serial_chain_urdf, UrdfOrigins};

use nalgebra::{Isometry3, SMatrix, SVector, Vector6};

/// Joint-space vector of a robot with `N` joints.
pub type JVec<const N: usize> = SVector<f64, N>;
/// Joint-space square matrix.
pub type JMat<const N: usize> = SMatrix<f64, N, N>;
/// Geometric Jacobian, rows `[v; omega]`.
pub type Jacobian<const N: usize> = SMatrix<f64, 6, N>;

/// Which task coordinates are meaningful for a robot.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TaskSpace {
    /// Full 6-D pose.
    Spatial,
    /// Motion in the base x-y plane: task coordinates (x, y) and, when `orientation` is set,
    /// the rotation angle about base z (Jacobian rows 0, 1 and 5).
    Planar { orientation: bool },
}

impl TaskSpace {
    /// Indices into the 6-row `[v; omega]` Jacobian that make up this task space.
    pub fn rows(self) -> &'static [usize] {
        match self {
            TaskSpace::Spatial => &[0, 1, 2, 3, 4, 5],
            TaskSpace::Planar { orientation: true } => &[0, 1, 5],
            TaskSpace::Planar { orientation: false } => &[0, 1],
        }
    }

    /// The translational rows (`< 3`) of [`TaskSpace::rows`] when there are exactly `N` of
    /// them: the square position Jacobian of an `N`-joint arm (the elbow and direct-drive
    /// arms: rows 0, 1). None otherwise (a spatial 6-joint arm has 3 position rows).
    pub fn position_rows<const N: usize>(self) -> Option<[usize; N]> {
        let mut rows = [0usize; N];
        let mut n = 0;
        for &r in self.rows().iter().filter(|&&r| r < 3) {
            if n == N {
                return None;
            }
            rows[n] = r;
            n += 1;
        }
        (n == N).then_some(rows)
    }

    /// Number of translational rows.
    pub fn position_row_count(self) -> usize {
        self.rows().iter().filter(|&&r| r < 3).count()
    }
}

/// Everything one task-space computed-torque cycle needs, computed with one pass of the
/// kinematics.
#[derive(Clone, Copy, Debug)]
pub struct CycleTerms<const N: usize> {
    pub pose: Isometry3<f64>,
    pub jacobian: Jacobian<N>,
    pub jdot_qd: Vector6<f64>,
    pub mass: JMat<N>,
    pub coriolis: JVec<N>,
    pub gravity: JVec<N>,
}

/// A robot model: kinematics and dynamics of a chain with `N` actuated coordinates.
///
/// Implementations are allocation-free after construction; every method may be called from
/// the real-time loop.
pub trait RobotModel<const N: usize>: Send + Sync {
    /// The robot's registry name (`puma560`, `elbow2`, ...).
    fn name(&self) -> &str;
    /// Which task coordinates the robot controls.
    fn task_space(&self) -> TaskSpace;
    /// Joint position, velocity, acceleration and torque limits.
    fn limits(&self) -> &JointLimits<N>;
    /// Whether armature and friction are left out.
    fn rigid(&self) -> bool;

    /// Base-to-end-effector pose.
    fn fk(&self, q: &JVec<N>) -> Isometry3<f64>;
    /// Number of frames reported by [`RobotModel::frames_to`].
    fn frame_count(&self) -> usize;
    /// Base-to-frame pose of every link frame (and, for augmented models, every
    /// intermediate frame), written to `out[..frame_count()]`.
    fn frames_to(&self, q: &JVec<N>, out: &mut [Isometry3<f64>]);
    /// Geometric Jacobian of the end-effector point in the base frame, rows `[v; omega]`.
    fn jacobian(&self, q: &JVec<N>) -> Jacobian<N>;
    /// `Jdot(q, qd) qd`, rows `[a; alpha]` (classical acceleration of the end-effector point).
    fn jdot_qd(&self, q: &JVec<N>, qd: &JVec<N>) -> Vector6<f64>;

    /// Joint-space inertia matrix (with armature unless rigid).
    fn mass_matrix(&self, q: &JVec<N>) -> JMat<N>;
    /// Gravity torque `g(q)`.
    fn gravity(&self, q: &JVec<N>) -> JVec<N>;
    /// Coriolis and centrifugal torque `C(q, qd) qd`.
    fn coriolis(&self, q: &JVec<N>, qd: &JVec<N>) -> JVec<N>;
    /// Coriolis matrix in a form for which `Mdot - 2C` is skew-symmetric.
    fn coriolis_matrix(&self, q: &JVec<N>, qd: &JVec<N>) -> JMat<N>;
    /// Joint friction torque acting on the joints at velocity `qd` (zero if rigid). For
    /// models with passive elasticity (soft segments) this also holds `-(K q + D qd)`: every
    /// joint torque that is neither inertial, gravitational nor actuated.
    fn friction(&self, q: &JVec<N>, qd: &JVec<N>) -> JVec<N>;
    /// Actuator torque that produces `qdd` at `(q, qd)` under `wrench`:
    /// `M qdd + C qd + g - friction - J^T wrench`.
    fn inverse_dynamics(
        &self,
        q: &JVec<N>,
        qd: &JVec<N>,
        qdd: &JVec<N>,
        wrench: Option<&Vector6<f64>>,
    ) -> JVec<N>;
    /// Joint acceleration produced by actuator torque `tau` under `wrench`.
    fn forward_dynamics(
        &self,
        q: &JVec<N>,
        qd: &JVec<N>,
        tau: &JVec<N>,
        wrench: Option<&Vector6<f64>>,
    ) -> JVec<N>;
    /// FK, Jacobian, `Jdot qd`, M, `C qd` and g in one pass.
    fn cycle_terms(&self, q: &JVec<N>, qd: &JVec<N>) -> CycleTerms<N>;
    /// Named singular-condition values (empty for robots that define none).
    fn singular_conditions(&self, q: &JVec<N>) -> SingularConditions;
}
