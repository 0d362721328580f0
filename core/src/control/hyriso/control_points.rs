//! The control points Ω of the obstacle subtask on the body of the `hyriso` robot (spec §3.2
//! HY2): the joints 2, 3, 4 and the chord midpoints of the two soft segments, each with its
//! planar position and position Jacobian through the augmented chain (`J = J_aug Jξ`, the
//! composition [`crate::model::SerialChain::link_points_kinematics`] documents).
//!
//! Where each point sits on the augmented chain of `model::hyriso` (link frames at the
//! distal end of each augmented joint): link 0 (θ1) ends at joint 2, link 1 (θ2) at joint 3,
//! link 4 (the first half chord of segment 3) at that segment's chord midpoint (where its
//! mass is lumped), link 5 (the second half chord) at the segment's tip = joint 4, link 9 at
//! segment 4's chord midpoint. The tip (link 11) is not a control point: it is the task
//! (the spec's choice; its path keeps 0.07 m from both HY2 obstacles).

use crate::model::{Hyriso, JVec, LinkPoint, PointKinematics};
use nalgebra::{SMatrix, Vector2, Vector3};

/// How many control points.
pub const CONTROL_POINT_COUNT: usize = 5;

/// Their names, in order (docs, metrics, plots).
pub const CONTROL_POINT_NAMES: [&str; CONTROL_POINT_COUNT] = [
    "joint2",
    "joint3",
    "chord_midpoint3",
    "joint4",
    "chord_midpoint4",
];

/// Augmented-chain links of the control points (frame origins).
const CONTROL_POINT_LINKS: [usize; CONTROL_POINT_COUNT] = [0, 1, 4, 5, 9];

/// One control point at one configuration: planar position and position Jacobian.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ControlPoint {
    /// X_s, m (base frame, x y).
    pub position: Vector2<f64>,
    /// ∂X_s/∂q, m/rad (m per unit curvature angle on the κ columns).
    pub jacobian: SMatrix<f64, 2, 6>,
}

/// Every control point of `robot` at `q` (one kinematic pass of the 12-joint augmented
/// chain; no allocation).
pub fn control_points(robot: &Hyriso, q: &JVec<6>) -> [ControlPoint; CONTROL_POINT_COUNT] {
    let s = robot.augmented_state(q, &JVec::zeros());
    let points = CONTROL_POINT_LINKS.map(|link| LinkPoint::new(link, Vector3::zeros()));
    let mut out = [PointKinematics::<12> {
        position: Vector3::zeros(),
        jacobian: SMatrix::zeros(),
        jdot_qd: Vector3::zeros(),
    }; CONTROL_POINT_COUNT];
    robot
        .augmented()
        .link_points_kinematics(&s.xi, &JVec::zeros(), &points, &mut out)
        .expect("the control points' links exist on the 12-joint augmented chain");
    out.map(|k| {
        let j = k.jacobian * s.jxi;
        ControlPoint {
            position: Vector2::new(k.position.x, k.position.y),
            jacobian: SMatrix::<f64, 2, 6>::from_fn(|r, c| j[(r, c)]),
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{hyriso, tip_position, HyrisoParams, RobotModel};

    fn states() -> [JVec<6>; 4] {
        [
            JVec::<6>::from([-0.2966, 0.4820, 0.5247, 0.6474, 0.5419, 0.5335]),
            JVec::<6>::from([0.3, -0.5, 0.3, 1e-9, 0.3, -0.4]),
            JVec::<6>::from([-0.7, 1.1, -0.4, 1.3, 0.2, -0.9]),
            JVec::<6>::zeros(),
        ]
    }

    /// The points against the planar geometry built by hand: rigid links, then each soft
    /// segment's constant-curvature tip (`soft_segment::tip_position`), and the chord
    /// midpoints halfway between a segment's base and tip.
    #[test]
    fn the_control_points_are_the_joints_and_the_chord_midpoints() {
        let robot = hyriso();
        let p = HyrisoParams::nominal();
        let rot = |a: f64, v: [f64; 2]| {
            let (s, c) = a.sin_cos();
            Vector2::new(c * v[0] - s * v[1], s * v[0] + c * v[1])
        };
        for q in states() {
            let pts = control_points(&robot, &q);
            let j2 = rot(q[0], [p.rigid_length[0], 0.0]);
            let j3 = j2 + rot(q[0] + q[1], [p.rigid_length[1], 0.0]);
            let base3 = q[0] + q[1] + q[2];
            let j4 = j3 + rot(base3, tip_position(p.soft_length[0], q[3]));
            let base4 = base3 + q[3] + q[4];
            let tip = j4 + rot(base4, tip_position(p.soft_length[1], q[5]));
            let expected = [j2, j3, 0.5 * (j3 + j4), j4, 0.5 * (j4 + tip)];
            for (k, (pt, e)) in pts.iter().zip(expected).enumerate() {
                assert!(
                    (pt.position - e).norm() < 1e-12,
                    "{} at {q}: {} vs {e}",
                    CONTROL_POINT_NAMES[k],
                    pt.position
                );
            }
            let fk = robot.fk(&q).translation.vector;
            assert!((Vector2::new(fk.x, fk.y) - tip).norm() < 1e-12);
        }
    }

    /// The Jacobians against central differences of the positions (the chord midpoints'
    /// columns go through the half-chord map, including its series near κ = 0).
    #[test]
    fn the_control_point_jacobians_match_finite_differences() {
        let robot = hyriso();
        let h = 1e-6;
        for q in states() {
            let pts = control_points(&robot, &q);
            for c in 0..6 {
                let mut dq = JVec::<6>::zeros();
                dq[c] = h;
                let (plus, minus) = (
                    control_points(&robot, &(q + dq)),
                    control_points(&robot, &(q - dq)),
                );
                for k in 0..CONTROL_POINT_COUNT {
                    let fd = (plus[k].position - minus[k].position) / (2.0 * h);
                    let col = pts[k].jacobian.column(c);
                    assert!(
                        (fd - col).norm() < 1e-8,
                        "{} column {c} at {q}: {col} vs {fd}",
                        CONTROL_POINT_NAMES[k]
                    );
                }
            }
        }
    }
}
