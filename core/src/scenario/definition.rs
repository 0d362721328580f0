//! The Tan, Xi & Wang (2004) experiments as scenario definitions on our PUMA 560.

use super::path::{ScenarioPath, Segment};
use crate::control::tan2004::replanning::dls_inverse_kinematics;
use crate::control::tan2004::{pose_error, Tan2004Params};
use crate::model::{JVec, RobotModel, SerialChain};
use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, UnitQuaternion};

/// Names accepted by [`scenario`].
pub const SCENARIO_NAMES: [&str; 2] = ["tan2004-boundary", "tan2004-interior-wrist"];

/// A scenario: initial state, desired motion, run length and controller parameters.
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

/// Why a scenario could not be built.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ScenarioError {
    #[error("unknown scenario {name:?} (known: {known})")]
    Unknown { name: String, known: String },
    #[error("scenario {name}: the start pose is not reachable (IK residual {residual:.3e})")]
    StartUnreachable { name: &'static str, residual: f64 },
    #[error("scenario {name} needs the PUMA 560 model, got {model:?}")]
    WrongModel { name: &'static str, model: String },
}

/// Height of the PUMA's shoulder (joint 2 axis) above the base, m (DH d1).
fn shoulder_height(model: &SerialChain<6>) -> f64 {
    model.joints()[0].dh.map_or(0.67183, |dh| dh.d)
}

/// Tool pointing straight down: tool x = base x, tool z = -base z.
pub fn tool_down() -> UnitQuaternion<f64> {
    let r = Matrix3::new(1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, -1.0);
    UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r))
}

/// Build a scenario by name for `model` (the PUMA 560).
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
    match name {
        "tan2004-boundary" => boundary(model),
        "tan2004-interior-wrist" => Ok(interior_wrist()),
        _ => Err(ScenarioError::Unknown {
            name: name.to_string(),
            known: SCENARIO_NAMES.join(", "),
        }),
    }
}

/// The paper's Fig. 4 experiment: along x from 0.7 to 0.9 m at y = 0.15, z = -0.297 in the
/// paper's shoulder frame. Mapping onto our base frame: our shoulder (the joint-2 axis) sits
/// `d1` above the base origin and our arm's shoulder offset `d3` points to -y at `q1 = 0`
/// while the paper's points to +y, so `(x, y, z)_paper -> (x, -y, z + d1)_base`; the line
/// then keeps the same relation to the arm's plane and to the shoulder. Full stretch puts the
/// wrist centre 0.864 m from the shoulder, i.e. at x = 0.8115 m on this line, so the second
/// half of the move asks for an unreachable point: the arm has to reach and stay at the
/// boundary singularity (γ_b = 0). Orientation: tool pointing down, constant (the paper does
/// not give one; this keeps the wrist far from its singularity, |s5| ≈ 0.9).
fn boundary(model: &SerialChain<6>) -> Result<Scenario, ScenarioError> {
    let z = shoulder_height(model) - 0.297;
    let start = Isometry3::from_parts(Translation3::new(0.7, -0.15, z), tool_down());
    let end = Isometry3::from_parts(Translation3::new(0.9, -0.15, z), tool_down());
    // Elbow branch of Corke's nominal pose qn (γ_b < 0), wrist flipped to point down.
    let seed = JVec::<6>::from([0.0, -0.1, -2.05, 0.0, -1.0, -std::f64::consts::PI]);
    let q0 = dls_inverse_kinematics(model, &seed, &start, 1.0, 1e-3, 5000, 1e-14);
    let residual = pose_error(&start, &model.fk(&q0)).norm();
    // A NaN residual (IK diverged) is unreachable too.
    if residual.is_nan() || residual > 1e-8 {
        return Err(ScenarioError::StartUnreachable {
            name: "tan2004-boundary",
            residual,
        });
    }
    Ok(Scenario {
        name: "tan2004-boundary",
        description:
            "line along x from 0.7 to 0.9 m into the stretched arm (boundary singularity), \
                      paper Fig. 4",
        duration: 7.0,
        q0,
        path: ScenarioPath::new(&[Segment::Line {
            start,
            end,
            t0: 0.5,
            t1: 4.5,
        }]),
        params: Tan2004Params::default(),
    })
}

/// The paper's Fig. 5 experiment: interior and wrist singularities both reached at t = 8 s,
/// left again around t = 12 s. Two trajectories, each the end-effector trace of a straight
/// joint-space line (quintic timing):
/// 1. from a regular pose to the double singular configuration
///    `q* = (0, q2*, -0.6, 0, 0, 0)` (γ_i = 0: wrist centre straight above the shoulder;
///    γ_w = s5 = 0), arriving at rest at t = 8 s; the reference then stays there;
/// 2. from 11 s to 13.6 s, from `q*` out to a regular pose on the other side of both
///    singularities (every |γ| > ε at both ends).
fn interior_wrist() -> Scenario {
    // q2* solves a2 c2 + a3 c23 - d4 s23 = 0 for q3 = -0.6 (see the test below).
    let q_star = JVec::<6>::from([0.0, INTERIOR_Q2, -0.6, 0.0, 0.0, 0.0]);
    let half = JVec::<6>::from([0.3, 0.35, 0.2, 0.3, 0.35, -0.2]);
    let qa = q_star - half;
    let qb = q_star + half;
    Scenario {
        name: "tan2004-interior-wrist",
        description:
            "into the double interior + wrist singularity at t = 8 s, out again from t = 11 s, \
                      paper Fig. 5",
        duration: 15.0,
        q0: qa,
        path: ScenarioPath::new(&[
            Segment::JointLine {
                qa,
                qb: q_star,
                t0: 0.0,
                t1: 8.0,
            },
            Segment::JointLine {
                qa: q_star,
                qb,
                t0: 11.0,
                t1: 13.6,
            },
        ]),
        params: Tan2004Params::default(),
    }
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
