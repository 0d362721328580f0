//! Why a controller table could not be built from its configuration.

/// A `[controllers]` setting (or the initial controller) the table cannot be built with.
/// Messages name the key as written in the configuration file.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum RegistryError {
    #[error("{key}: {given} values given, the robot has {joints} joints (give 1 or {joints})")]
    JointCount {
        key: String,
        given: usize,
        joints: usize,
    },
    #[error("{key}: no built-in default for robot {robot}; set {key}")]
    NoDefault { key: String, robot: String },
    #[error("{key}: must be in {range}, got {value}")]
    OutOfRange {
        key: String,
        range: String,
        value: String,
    },
    /// `[controllers.hybrid]` does not parse or is out of range (the message names the key).
    #[error("[controllers.hybrid]: {message}")]
    Hybrid { message: String },
    /// `[controllers.sharifi2015]` does not parse or is out of range (the message names the
    /// key), or the model's bounds could not be computed.
    #[error("[controllers.sharifi2015]: {message}")]
    Sharifi2015 { message: String },
    /// `[controllers.backstepping]` (Soltanpour & Shafiei 2009) could not be read or built.
    #[error("[controllers.backstepping]: {message}")]
    Backstepping { message: String },
    /// `[controllers.compliance]` (Kazerooni 1990) could not be read or built.
    #[error("[controllers.compliance]: {message}")]
    Compliance { message: String },
    /// `[controllers.hyriso]` (the HyRiSo review) could not be read or built.
    #[error("[controllers.hyriso]: {message}")]
    Hyriso { message: String },
    /// `[controllers] tracking` names no controller of the table.
    #[error(
        "controllers.tracking: unknown controller {name:?} (controllers that track \
         trajectories: {trackers}; \"\" turns the switch off)"
    )]
    UnknownTracking { name: String, trackers: String },
    /// `[controllers] tracking` names a controller that does not track trajectories.
    #[error(
        "controllers.tracking: {name:?} does not track trajectories (choose one of: \
         {trackers}; \"\" turns the switch off)"
    )]
    NotTracking { name: String, trackers: String },
    /// A controller name (the initial controller) that is not in the table.
    #[error("controller: unknown controller {name:?} (available: {available})")]
    UnknownController { name: String, available: String },
}
