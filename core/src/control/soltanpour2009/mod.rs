//! Robust backstepping control in joint and task space with uncertain kinematics and
//! dynamics after Soltanpour & Shafiei (2009), Elektronika ir Elektrotechnika 8(96), 75–80.
//! Every equation of the paper was lost in extraction: the laws here are the spec's
//! reconstructions (shared/specs/soltanpour-shafiei-2009-robust-backstepping-task-space.md);
//! docs/soltanpour2009.md lists every interpretation and where we differ from the spec.
//!
//! One controller type, [`RobustBackstepping`], with four laws ([`Law`]), registered as
//! `backstepping-joint` (25), `backstepping-task` (28), `backstepping-task-jhat` (29) and
//! `backstepping-sensorless` (30).

pub mod controller;
pub mod error;
pub mod params;

pub use controller::{
    BacksteppingSignals, Law, RobustBackstepping, JOINT_DIAGNOSTICS, TASK_DIAGNOSTICS,
};
pub use error::BacksteppingError;
pub use params::{BacksteppingParams, InitialError};
