//! The Tan, Xi & Wang (2004) experiments as scenario values on our PUMA 560 (built from
//! their parameter tables in `tan2004.rs`).

use super::catalog::ScenarioDefinition;
use super::params::ParamError;
use super::path::ScenarioPath;
use crate::control::tan2004::params::Tan2004ParamsError;
use crate::control::tan2004::Tan2004Params;
use crate::model::{JVec, RobotModel, SerialChain};
use nalgebra::{Matrix3, Rotation3, UnitQuaternion};

/// Names accepted by [`scenario`] (the Tan 2004 experiments; the whole catalogue is
/// [`super::SCENARIOS`]).
pub const SCENARIO_NAMES: [&str; 2] = ["tan2004-boundary", "tan2004-interior-wrist"];

/// A Tan 2004 scenario: initial state, desired motion, run length and controller parameters.
#[derive(Clone, Copy, Debug)]
pub struct Scenario {
    pub name: &'static str,
    pub description: &'static str,
    /// Simulated run length, s.
    pub duration: f64,
    /// Initial joint positions (at rest), rad.
    pub q0: JVec<6>,
    pub path: ScenarioPath,
    pub params: Tan2004Params,
}

/// Why a scenario could not be built or run.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ScenarioError {
    #[error("unknown scenario {name:?} (known: {known})")]
    Unknown { name: String, known: String },
    #[error("scenario {name}: the start pose is not reachable (IK residual {residual:.3e})")]
    StartUnreachable { name: &'static str, residual: f64 },
    #[error("scenario {name} needs the PUMA 560 model, got {model:?}")]
    WrongModel { name: &'static str, model: String },
    /// A `--set` assignment (or a scenario's own read of its table) failed.
    #[error("scenario {name}: {error}")]
    Param {
        name: &'static str,
        error: ParamError,
    },
    /// Parameters that parse but do not fit together (a segment ending before it starts).
    #[error("scenario {name}: {message}")]
    Invalid { name: &'static str, message: String },
    #[error("scenario {name}: {error}")]
    Tan2004 {
        name: &'static str,
        error: Tan2004ParamsError,
    },
    #[error("unknown controller {controller:?} (known: {known})")]
    Controller { controller: String, known: String },
}

/// Height of the PUMA's shoulder (joint 2 axis) above the base, m (DH d1).
pub(crate) fn shoulder_height(model: &SerialChain<6>) -> f64 {
    model.joints()[0].dh.map_or(0.67183, |dh| dh.d)
}

/// Tool pointing straight down: tool x = base x, tool z = -base z.
pub fn tool_down() -> UnitQuaternion<f64> {
    let r = Matrix3::new(1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, -1.0);
    UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r))
}

/// Build a Tan 2004 scenario by name for `model` (the PUMA 560), with its default parameters.
pub fn scenario(name: &str, model: &SerialChain<6>) -> Result<Scenario, ScenarioError> {
    if model.name() != "puma560" {
        let name = SCENARIO_NAMES
            .iter()
            .find(|n| **n == name)
            .copied()
            .unwrap_or("?");
        return Err(ScenarioError::WrongModel {
            name,
            model: model.name().to_string(),
        });
    }
    let defaults = match name {
        "tan2004-boundary" => super::tan2004::BOUNDARY.parameters(),
        "tan2004-interior-wrist" => super::tan2004::INTERIOR_WRIST.parameters(),
        _ => {
            return Err(ScenarioError::Unknown {
                name: name.to_string(),
                known: SCENARIO_NAMES.join(", "),
            })
        }
    }
    .defaults();
    super::tan2004::build(name, model, &defaults)
}

/// `q2` at which the PUMA's interior condition vanishes for `q3 = -0.6` rad.
pub const INTERIOR_Q2: f64 = 1.108_612_352_814_691;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::puma560;

    #[test]
    fn interior_q2_zeroes_the_interior_condition() {
        let m = puma560();
        let q = JVec::<6>::from([0.0, INTERIOR_Q2, -0.6, 0.0, 0.0, 0.0]);
        let g = m.singular_conditions(&q).values;
        assert!(g[1].abs() < 1e-12 && g[2] == 0.0, "{g:?}");
    }

    #[test]
    fn unknown_names_are_rejected_with_the_list() {
        let err = scenario("tan2004-nope", &puma560()).unwrap_err();
        assert_eq!(
            err.to_string(),
            "unknown scenario \"tan2004-nope\" (known: tan2004-boundary, tan2004-interior-wrist)"
        );
    }
}
