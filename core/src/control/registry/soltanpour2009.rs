//! Registering the four robust backstepping laws of Soltanpour & Shafiei (2009)
//! (`backstepping-joint`, `-task`, `-task-jhat`, `-sensorless`) from
//! `[controllers.backstepping]`.
//!
//! Registered for the paper's robot (`elbow2`) by default and for any other serial chain
//! only when the section is present; the task laws only where the robot's task space has as
//! many position coordinates as joints (the planar two-link arms). Each controller holds its
//! estimated model: the registered robot perturbed by `kinematic_scale` and `model_scale`.

use super::robot::serial_chain;
use super::RegistryError;
use crate::control::soltanpour2009::{BacksteppingParams, Law, RobustBackstepping};

/// The robot the backstepping laws are registered for without a section.
pub const BACKSTEPPING_DEFAULT_ROBOT: &str = "elbow2";

/// The backstepping controllers for `robot` (empty when not registered).
pub fn build<const N: usize>(
    section: Option<&toml::Value>,
    robot: &str,
) -> Result<Vec<RobustBackstepping<N>>, RegistryError> {
    let error = |message: String| RegistryError::Backstepping { message };
    let params: BacksteppingParams = match section {
        Some(v) => v
            .clone()
            .try_into()
            .map_err(|e: toml::de::Error| error(e.to_string().trim_end().to_owned()))?,
        None if robot == BACKSTEPPING_DEFAULT_ROBOT => BacksteppingParams::default(),
        None => return Ok(Vec::new()),
    };
    params.validate().map_err(|e| error(e.to_string()))?;
    let Some(truth) = serial_chain::<N>(robot) else {
        return Err(error(format!(
            "robot {robot} is not a built-in serial chain of {N} joints"
        )));
    };
    let mut out = Vec::new();
    for law in Law::ALL {
        match RobustBackstepping::new(law, &params, &truth) {
            Ok(c) => out.push(c),
            // A robot whose task space does not fit the task laws keeps the joint law.
            Err(crate::control::soltanpour2009::BacksteppingError::TaskDimension { .. }) => {}
            Err(e) => return Err(error(e.to_string())),
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use crate::control::registry::{build_table, ControllersConfig};

    fn config(section: &str) -> ControllersConfig {
        toml::from_str(section).unwrap()
    }

    #[test]
    fn the_four_laws_are_registered_for_the_elbow_by_default_and_elsewhere_with_a_section() {
        let t = build_table::<2>(&ControllersConfig::default(), "elbow2").unwrap();
        for name in [
            "backstepping-joint",
            "backstepping-task",
            "backstepping-task-jhat",
            "backstepping-sensorless",
        ] {
            assert!(t.index_of(name).is_some(), "{name}");
        }
        let t = build_table::<6>(&ControllersConfig::default(), "puma560").unwrap();
        assert!(t.index_of("backstepping-joint").is_none());
        // The PUMA's task space is the 6-D pose: only the joint law fits.
        let t = build_table::<6>(&config("[backstepping]\n"), "puma560").unwrap();
        assert!(t.index_of("backstepping-joint").is_some());
        assert!(t.index_of("backstepping-task").is_none());
    }

    #[test]
    fn bad_sections_are_refused_by_key_with_the_range() {
        let err = |s: &str| {
            build_table::<2>(&config(s), "elbow2")
                .err()
                .unwrap()
                .to_string()
        };
        assert_eq!(
            err("[backstepping]\nalpha = -1.0\n"),
            "[controllers.backstepping]: alpha: must be in [0, 10000], got -1"
        );
        assert_eq!(
            err("[backstepping]\nlambda = 0.0\n"),
            "[controllers.backstepping]: lambda: must be in (0, 1000] (lambda > 0 makes e -> 0 \
             on z = 0), got 0"
        );
        assert_eq!(
            err("[backstepping]\nmodel_scale = nan\n"),
            "[controllers.backstepping]: model_scale: must be in [0.5, 2], got NaN"
        );
        assert_eq!(
            err("[backstepping]\nrobust = \"sign\"\n"),
            "[controllers.backstepping]: robust: unknown form 'sign' (known: linear, unit_vector)"
        );
        assert!(err("[backstepping]\ngain = 3\n")
            .starts_with("[controllers.backstepping]: unknown field `gain`"));
    }
}
