//! Controllers by name: the table the daemon builds once before its loop starts (switching
//! selects an index and never allocates), and building it from the `[controllers]`
//! configuration. The same table is rebuilt offline from a recording's configuration by
//! `armctl replay --verify` ([`crate::record::resim`]), so that both run identical
//! controllers.

mod build;
mod config;
mod error;
mod gains;
mod hyriso;
mod kazerooni1990;
mod robot;
mod sharifi2015;
mod soltanpour2009;
mod table;

pub use build::{build_table, per_joint, select_tracking_controller, HYBRID_IK_ITERATIONS_MAX};
pub use config::{ControllersConfig, HoldConfig, JointConfig};
pub use error::RegistryError;
pub use gains::{default_gains, RobotGains};
pub use hyriso::{HyrisoConfig, HyrisoSubtasksConfig, HYRISO_ROBOT};
pub use kazerooni1990::{
    submission_bound as compliance_submission_bound, COMPLIANCE_DEFAULT_ROBOT,
};
pub use sharifi2015::SHARIFI2015_DEFAULT_ROBOT;
pub use soltanpour2009::BACKSTEPPING_DEFAULT_ROBOT;
pub use table::{ControllerEntry, ControllerTable};
