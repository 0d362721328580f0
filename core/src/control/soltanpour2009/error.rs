//! Why a backstepping controller could not be built.

use crate::control::boundary_layer::BoundaryLayerError;
use crate::model::PerturbationError;

#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum BacksteppingError {
    /// A setting outside its range.
    #[error("{key}: must be in {range}, got {value}")]
    OutOfRange {
        key: &'static str,
        range: &'static str,
        value: f64,
    },
    #[error("robust: unknown form '{0}' (known: linear, unit_vector)")]
    RobustForm(String),
    #[error("initial_error: unknown source '{0}' (known: estimated, measured)")]
    InitialError(String),
    #[error(transparent)]
    Robust(#[from] BoundaryLayerError),
    #[error("estimated model: {0}")]
    Estimate(#[from] PerturbationError),
    /// The task laws need a square position Jacobian (task = end-effector position).
    #[error(
        "{law}: the robot's task space has {rows} position coordinates and {joints} joints; \
         the task-space laws need as many position coordinates as joints"
    )]
    TaskDimension {
        law: &'static str,
        rows: usize,
        joints: usize,
    },
}
