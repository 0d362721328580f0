//! Robot selection by name. Kept in one place so that the model registry (core) can replace
//! it; until then it knows the PUMA 560.

use anyhow::{bail, Result};
use armd_core::model::{puma560, JVec, RobotModel};

/// A robot and its default initial pose, by joint count.
pub enum Robot {
    N6(Box<dyn RobotModel<6>>, JVec<6>),
}

/// The PUMA 560's default pose: Corke's nominal configuration `qn` = [0, pi/4, -pi, 0, pi/4, 0]
/// (arm bent, wrist bent: away from the boundary, interior and wrist singularities).
pub fn puma560_default_pose() -> JVec<6> {
    use std::f64::consts::{FRAC_PI_4, PI};
    JVec::<6>::from([0.0, FRAC_PI_4, -PI, 0.0, FRAC_PI_4, 0.0])
}

pub fn with_robot<T>(name: &str, f: impl FnOnce(Robot) -> Result<T>) -> Result<T> {
    match name {
        "puma560" => f(Robot::N6(Box::new(puma560()), puma560_default_pose())),
        other => bail!("robot: unknown robot {other:?} (known: puma560)"),
    }
}
