//! Robot selection by name through the model registry, as owned trait objects for the two
//! supported joint counts, with each robot's default initial pose.

use anyhow::Result;
use armd_core::model::{robot_by_name, AnyRobot, JVec, RobotModel};

/// A robot and its default initial pose, by joint count.
pub enum Robot {
    N2(Box<dyn RobotModel<2>>, JVec<2>),
    N6(Box<dyn RobotModel<6>>, JVec<6>),
}

/// The PUMA 560's default pose: Corke's nominal configuration `qn` = [0, pi/4, -pi, 0, pi/4, 0]
/// (arm bent, wrist bent: away from the boundary, interior and wrist singularities).
pub fn puma560_default_pose() -> JVec<6> {
    use std::f64::consts::{FRAC_PI_4, PI};
    JVec::<6>::from([0.0, FRAC_PI_4, -PI, 0.0, FRAC_PI_4, 0.0])
}

/// Default pose of robots without a documented one: zero, moved inside the joint limits.
fn inside_limits<const N: usize>(model: &dyn RobotModel<N>) -> JVec<N> {
    let l = model.limits();
    JVec::<N>::from_fn(|i, _| 0.0f64.clamp(l.q_min[i], l.q_max[i]))
}

fn pose6(model: &dyn RobotModel<6>) -> JVec<6> {
    if model.name() == "puma560" {
        puma560_default_pose()
    } else {
        inside_limits(model)
    }
}

/// The robot registered under `name`.
pub fn robot(name: &str) -> Result<Robot> {
    Ok(
        match robot_by_name(name).map_err(|e| anyhow::anyhow!("robot: {e}"))? {
            AnyRobot::Serial2(m) => {
                let q = inside_limits(&m);
                Robot::N2(Box::new(m), q)
            }
            AnyRobot::Serial6(m) => {
                let q = pose6(&m);
                Robot::N6(Box::new(m), q)
            }
            AnyRobot::Hyriso(m) => {
                let q = inside_limits(m.as_ref());
                Robot::N6(m, q)
            }
        },
    )
}
