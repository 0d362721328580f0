//! Registering the compliance controller of Kazerooni (1990) (`compliance`) from
//! `[controllers.compliance]`.
//!
//! Registered for the paper's robot (`ddarm`) by default and for any other built-in serial
//! chain only with the section (its `kp`, `kv` per joint), and only where the task space has
//! as many position coordinates as joints (the bound (14) needs a square J).

use super::robot::serial_chain;
use super::RegistryError;
use crate::control::kazerooni1990::{Compliance, ComplianceParams, SubmissionBound};

/// The robot the compliance controller is registered for without a section.
pub const COMPLIANCE_DEFAULT_ROBOT: &str = "ddarm";

/// The period the controller is built for; it adopts the loop's at its first step.
const BUILD_PERIOD_S: f64 = 1e-3;

fn error(message: String) -> RegistryError {
    RegistryError::Compliance { message }
}

/// The parameters of the compliance controller for `robot` (None when not registered).
fn params(
    section: Option<&toml::Value>,
    robot: &str,
) -> Result<Option<ComplianceParams>, RegistryError> {
    match section {
        Some(v) => v
            .clone()
            .try_into()
            .map(Some)
            .map_err(|e: toml::de::Error| error(e.to_string().trim_end().to_owned())),
        None if robot == COMPLIANCE_DEFAULT_ROBOT => Ok(Some(ComplianceParams::default())),
        None => Ok(None),
    }
}

/// The submission check of the bound (14) for the compliance controller of `robot`, from
/// the same section the controller is built from (None when it is not registered).
pub fn submission_bound<const N: usize>(
    section: Option<&toml::Value>,
    robot: &str,
) -> Result<Option<SubmissionBound<N>>, RegistryError> {
    let Some(params) = params(section, robot)? else {
        return Ok(None);
    };
    SubmissionBound::from_params(&params)
        .map(Some)
        .map_err(|e| error(e.to_string()))
}

/// The compliance controller for `robot` (None when not registered).
pub fn build<const N: usize>(
    section: Option<&toml::Value>,
    robot: &str,
) -> Result<Option<Compliance<N>>, RegistryError> {
    let Some(params) = params(section, robot)? else {
        return Ok(None);
    };
    let Some(model) = serial_chain::<N>(robot) else {
        return Err(error(format!(
            "robot {robot} is not a built-in serial chain of {N} joints"
        )));
    };
    Compliance::new(&params, &model, BUILD_PERIOD_S)
        .map(Some)
        .map_err(|e| error(e.to_string()))
}

#[cfg(test)]
mod tests {
    use crate::control::registry::{build_table, ControllersConfig};

    fn config(section: &str) -> ControllersConfig {
        toml::from_str(section).unwrap()
    }

    #[test]
    fn compliance_is_registered_for_the_ddarm_by_default_only() {
        let t = build_table::<2>(&ControllersConfig::default(), "ddarm").unwrap();
        assert!(t.index_of("compliance").is_some());
        let t = build_table::<2>(&ControllersConfig::default(), "elbow2").unwrap();
        assert!(t.index_of("compliance").is_none());
        let t = build_table::<2>(&config("[compliance]\n"), "elbow2").unwrap();
        assert!(t.index_of("compliance").is_some());
    }

    #[test]
    fn bad_sections_are_refused_naming_the_key() {
        let err = |s: &str, robot: &str| {
            build_table::<2>(&config(s), robot)
                .err()
                .expect("must be refused")
                .to_string()
        };
        assert_eq!(
            err("[compliance]\nh0 = -0.1\n", "ddarm"),
            "[controllers.compliance]: h0: must be finite and >= 0 (m/N), got -0.1"
        );
        assert_eq!(
            err("[compliance]\nkp = [300.0]\n", "ddarm"),
            "[controllers.compliance]: kp: 1 values given, the robot has 2 joints"
        );
        assert!(err("[compliance]\nstiffness = 3\n", "ddarm")
            .starts_with("[controllers.compliance]: unknown field `stiffness`"));
        let six = build_table::<6>(&config("[compliance]\n"), "puma560")
            .err()
            .unwrap()
            .to_string();
        assert!(
            six.starts_with("[controllers.compliance]: compliance bound: robot puma560 has 3"),
            "{six}"
        );
    }
}
