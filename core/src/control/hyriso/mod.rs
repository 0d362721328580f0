//! Building blocks of the HyRiSo passivity-based task-space laws (issue 13; the review in
//! `shared/seeds/hyriso-passivity-based-task-space-control.txt`, corrected by the spec
//! `shared/specs/hyriso-passivity-based-task-space-control.md`; docs/hyriso.md):
//!
//! - [`sliding`]: the sliding variable s and the reference signals v, a of §1.2 (corrected:
//!   s = q̇ − J⁺(Ẋ_d − Λe) − (I − J⁺J)ψ_s), usable by any redundant robot with a planar
//!   position task;
//! - [`obstacle_barrier`]: the obstacle-avoidance subtask (24) for point obstacles;
//! - [`joint_limit_barrier`]: the joint-limit subtask (25), the printed product and the sum;
//! - [`regressor`]: Y(q, q̇, v, a) of the hyriso dynamics and the per-row normalised Y_2 of
//!   the extended linearity (8);
//! - [`passivity`]: the command p = Y_2 Θ − K_s s, the adaptive estimate (9) and the robust
//!   (Spong) term (17)-(19) with its ultimate bound.
//!
//! - [`sampled_damping`]: the laws' damping in its backward-Euler form over the control
//!   period (the sampled published law diverges where λ_min(M) is small);
//! - [`control_points`]: the body points Ω (joints, chord midpoints) with their Jacobians;
//! - [`subtasks`]: the composed null-space term ψ_s of the obstacle and joint-limit
//!   subtasks, a `Copy` set of fixed capacity;
//! - [`controller`]: `hyriso-adaptive` / `hyriso-robust` as controllers.

pub mod control_points;
pub mod controller;
pub mod joint_limit_barrier;
pub mod obstacle_barrier;
pub mod passivity;
pub mod regressor;
pub mod sampled_damping;
pub mod sliding;
pub mod subtasks;

pub use control_points::{control_points, ControlPoint, CONTROL_POINT_NAMES};
pub use controller::{HyrisoPassivity, PassivityLaw, PassivityParams};
pub use joint_limit_barrier::{JointLimitBarrier, JointLimitForm};
pub use obstacle_barrier::PointObstacle;
pub use sampled_damping::{explicit_loop_gain, implicit_damping_force, SampledDamping};
pub use sliding::{PlanarReference, SlidingError, SlidingReference, SlidingSignals};
pub use subtasks::{SubtaskError, SubtaskSet, SubtaskStatus, MAX_OBSTACLES};

/// The tests' deterministic uniform numbers in [-1, 1) (xorshift64), one stream per seed.
#[cfg(test)]
pub(crate) fn test_rng(mut seed: u64) -> impl FnMut() -> f64 {
    move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    }
}
