//! Model-based friction compensation at a reference velocity, continuous through zero.

use crate::model::{JVec, RobotModel};

/// Half-width of the band around zero velocity in which Coulomb compensation is blended
/// linearly from one sign to the other, rad/s.
///
/// Why: the PUMA 560's Coulomb friction reflected through its gears is up to 25 N m (joint 1).
/// Compensating it with the sign of a reference velocity that hovers around zero (a task-space
/// path mapped through `J^-1` leaves ~1e-6 rad/s of numerical noise on joints that should
/// stand still) flips the torque by 50 N m from one cycle to the next. Seen in the live
/// boundary demo as rate-limited +-25 N m chatter on joint 1.
pub const FRICTION_BLEND_VELOCITY: f64 = 0.01;

/// Friction torque the model predicts at `(q, v)`, with each joint's Coulomb step replaced by a
/// linear ramp for `|v_i| < FRICTION_BLEND_VELOCITY`. Terms that do not depend on the sign
/// of the velocity (viscous, elastic `K q`, damping `D qd`) are unchanged: the ramp
/// interpolates between the model evaluated at `-band` and at `+band`, which is exact for
/// anything linear in velocity.
///
/// Assumes friction is separable per joint (joint `i` depends only on `v_i`), as it is for
/// every model in this crate.
pub fn friction_at_reference<const N: usize>(
    model: &dyn RobotModel<N>,
    q: &JVec<N>,
    v: &JVec<N>,
) -> JVec<N> {
    let band = FRICTION_BLEND_VELOCITY;
    if (0..N).all(|i| v[i].abs() >= band) {
        return model.friction(q, v);
    }
    let mut v_minus = *v;
    let mut v_plus = *v;
    for i in 0..N {
        if v[i].abs() < band {
            v_minus[i] = -band;
            v_plus[i] = band;
        }
    }
    let f_minus = model.friction(q, &v_minus);
    let f_plus = model.friction(q, &v_plus);
    let f_exact = model.friction(q, v);
    JVec::from_fn(|i, _| {
        if v[i].abs() < band {
            let s = (v[i] + band) / (2.0 * band);
            f_minus[i] + (f_plus[i] - f_minus[i]) * s
        } else {
            f_exact[i]
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::puma560;

    #[test]
    fn compensation_is_continuous_through_zero_and_exact_outside_the_band() {
        let robot = puma560();
        let q = JVec::<6>::zeros();
        let tiny = JVec::<6>::repeat(1e-6);
        let a = friction_at_reference(&robot, &q, &tiny);
        let b = friction_at_reference(&robot, &q, &(-tiny));
        // Regression (chatter_on_joint1_in_live_boundary_demo): a 2e-6 rad/s sign flip used to
        // change joint 1's compensation by ~50 N m.
        assert!((a - b).norm() < 0.05, "{a} vs {b}");
        let fast = JVec::<6>::repeat(0.5);
        assert_eq!(
            friction_at_reference(&robot, &q, &fast),
            robot.friction(&q, &fast)
        );
        let zero = friction_at_reference(&robot, &q, &JVec::zeros());
        let mid = (robot.friction(&q, &JVec::repeat(-0.01))
            + robot.friction(&q, &JVec::repeat(0.01)))
            / 2.0;
        assert!((zero - mid).norm() < 1e-12);
    }
}
