//! Trajectories: waypoints from clients, validation, C2 interpolation, and the executor the
//! control loop runs every cycle.
//!
//! - [`Trajectory`]: validated and preallocated; `sample(t)` is allocation-free.
//! - [`Spline`] / [`OrientationPath`]: quintic Hermite interpolation (C2), slerp orientation.
//! - [`TrajectoryError`]: why a trajectory was rejected; points 0-based, joints 1-based.
//! - [`SettingsError`]: a `[trajectory]` / `[executor]` setting outside its range.
//! - [`Compact`]: how numbers are printed in these messages.

mod error;
mod executor;
mod file;
mod ik;
mod number;
mod orientation;
mod reach;
mod settings;
mod spline;
mod validate;
mod validated;
mod waypoint;
mod workspace;

/// How a trajectory ends and why it was aborted: the status's enums (`crate::wire`), used by
/// the executor as they are.
pub use crate::wire::{AbortReason, TrajectoryState};
pub use error::{Between, Quantity, RejectCode, TrajectoryError};
pub use executor::{Executor, ExecutorConfig, ExecutorOutput, Progress};
pub use file::{joint_csv, parse_trajectory, parse_trajectory_reach, task_csv, FileError};
pub use ik::{solve_ik, IkConfig, IkFailure};
pub use number::Compact;
pub use orientation::{OrientationPath, OrientationSample};
pub use reach::{BoundaryReach, ReachPolicy};
pub use settings::{
    SettingsError, MAX_DURATION_CEILING, MAX_POINTS_CEILING, MAX_SEGMENT_DURATION_CEILING,
};
pub use spline::{Spline, SplinePoint};
pub use validate::{StartPolicy, ValidationConfig, Validator};
pub use validated::{BuildError, Trajectory};
pub use waypoint::{JointWaypoint, PlanarWaypoint, Space, TaskWaypoint, Waypoints};
pub use workspace::PlanarWorkspace;
