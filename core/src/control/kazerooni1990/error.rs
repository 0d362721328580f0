//! Why a compliance controller could not be built.

use crate::control::first_order_filter::FilterError;
use crate::model::ComplianceBoundError;

#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ComplianceError {
    /// A setting outside its range.
    #[error("{key}: must be {range}, got {value}")]
    OutOfRange {
        key: &'static str,
        range: &'static str,
        value: f64,
    },
    /// A per-joint setting of the wrong length.
    #[error("{key}: {given} values given, the robot has {joints} joints")]
    JointCount {
        key: &'static str,
        given: usize,
        joints: usize,
    },
    #[error("rates: unknown source '{0}' (known: command, compliant)")]
    Rates(String),
    #[error("wall_normal: must be a finite non-zero vector, got {0:?}")]
    Normal([f64; 3]),
    #[error(transparent)]
    Filter(#[from] FilterError),
    #[error(transparent)]
    Bound(#[from] ComplianceBoundError),
}
