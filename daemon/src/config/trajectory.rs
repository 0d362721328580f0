//! `[trajectory]` (validation) and `[executor]` (tolerances, blends) of the daemon
//! configuration, parsed and range-checked at start.

use armd_core::trajectory::{ExecutorConfig, SettingsError, ValidationConfig};

/// A `[trajectory]` or `[executor]` section the daemon refuses. The message carries the
/// whole cause (no `source()`), so `{:#}` does not repeat it.
#[derive(Debug, thiserror::Error)]
pub enum TrajectoryConfigError {
    /// Not the expected shape (unknown key, wrong type).
    #[error("config [{section}]: {error}")]
    Parse {
        section: &'static str,
        error: toml::de::Error,
    },
    /// A value outside its range (names the key, the value and the range).
    #[error("config: {0}")]
    OutOfRange(SettingsError),
}

impl From<SettingsError> for TrajectoryConfigError {
    fn from(e: SettingsError) -> Self {
        TrajectoryConfigError::OutOfRange(e)
    }
}

/// Trajectory settings of the daemon config: `[trajectory]` (validation) and `[executor]`
/// (tolerances, blends), both optional (defaults in `armd_core::trajectory`), each setting
/// range-checked for a loop of period `period` s (no segment, blend or ramp shorter than a
/// cycle; no tolerance NaN, zero or beyond its bound). Called at start-up, before any thread
/// runs, so that a bad section stops the daemon instead of disabling a check.
pub fn trajectory_configs(
    extra: &toml::Table,
    period: f64,
) -> Result<(ValidationConfig, ExecutorConfig), TrajectoryConfigError> {
    let validation: ValidationConfig = match extra.get("trajectory") {
        Some(v) => v
            .clone()
            .try_into()
            .map_err(|error| TrajectoryConfigError::Parse {
                section: "trajectory",
                error,
            })?,
        None => ValidationConfig::default(),
    };
    let executor: ExecutorConfig = match extra.get("executor") {
        Some(v) => v
            .clone()
            .try_into()
            .map_err(|error| TrajectoryConfigError::Parse {
                section: "executor",
                error,
            })?,
        None => ExecutorConfig::default(),
    };
    validation.validate(period)?;
    executor.validate(period)?;
    Ok((validation, executor))
}
