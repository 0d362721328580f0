//! The reachable workspace of a planar arm: the annulus about joint 1's axis that the end
//! effector can reach with every revolute joint free (elbow2: |l1 - l2| <= r <= l1 + l2).
//! The validator checks planar task-space points against it before inverse kinematics, so
//! that a point outside is refused with the point, its radius and the bound it breaks.

use crate::model::{JVec, RobotModel, TaskSpace};
use nalgebra::Vector2;

/// The annulus `r_min <= |p - center| <= r_max` in the base x-y plane, m.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlanarWorkspace {
    /// Joint 1's axis in the base x-y plane, m.
    pub center: [f64; 2],
    /// Smallest reachable distance from the centre: `max(0, 2 l_max - sum l)`, m.
    pub inner_radius: f64,
    /// Largest: the sum of the link lengths (axis to axis, the last from its axis to the
    /// end effector), m.
    pub outer_radius: f64,
}

/// Relative slack on the radius bounds (floating-point noise of the kinematics: the stretched
/// arm's own end point must pass).
const RADIUS_SLACK: f64 = 1e-9;

impl PlanarWorkspace {
    /// The workspace of a planar chain of `N` revolute joints about base z (task space
    /// `planar_xy`), from its kinematics: joint `i`'s axis is the midpoint of frame `i`'s
    /// origin at `q_i = 0` and at `q_i = pi` (the others at 0), the links the distances between
    /// consecutive axes and from the last axis to the end effector. `None` for other robots
    /// (spatial, planar with orientation, or a model whose frames are not one per joint).
    /// Joint limits narrower than a full turn can shrink the real workspace; inverse
    /// kinematics then refuses those points.
    pub fn of<const N: usize>(model: &dyn RobotModel<N>) -> Option<Self> {
        if model.task_space() != (TaskSpace::Planar { orientation: false })
            || model.frame_count() != N
            || N == 0
        {
            return None;
        }
        let mut frames = [nalgebra::Isometry3::identity(); crate::MAX_DOF];
        let origin = |q: &JVec<N>, frames: &mut [nalgebra::Isometry3<f64>], i: usize| {
            model.frames_to(q, &mut frames[..N]);
            let p = frames[i].translation.vector;
            Vector2::new(p[0], p[1])
        };
        let zero = JVec::<N>::zeros();
        let mut axes = [Vector2::zeros(); crate::MAX_DOF];
        for (i, axis) in axes.iter_mut().enumerate().take(N) {
            let mut turned = zero;
            turned[i] = std::f64::consts::PI;
            *axis = (origin(&zero, &mut frames, i) + origin(&turned, &mut frames, i)) / 2.0;
        }
        let end = model.fk(&zero).translation.vector;
        let end = Vector2::new(end[0], end[1]);
        let mut sum = 0.0;
        let mut longest: f64 = 0.0;
        for i in 0..N {
            let next = if i + 1 < N { axes[i + 1] } else { end };
            let l = (next - axes[i]).norm();
            sum += l;
            longest = longest.max(l);
        }
        // Kinematic round-off (cos(pi) terms of 1e-17 m) is no part of the geometry, and a
        // message would print it as 6.123e-17.
        let snap = |v: f64| {
            if v.abs() < 1e-12 * sum.max(1.0) {
                0.0
            } else {
                v
            }
        };
        Some(Self {
            center: [snap(axes[0][0]), snap(axes[0][1])],
            inner_radius: snap((2.0 * longest - sum).max(0.0)),
            outer_radius: sum,
        })
    }

    /// Distance of `p` from the centre, m.
    pub fn radius(&self, p: [f64; 2]) -> f64 {
        (p[0] - self.center[0]).hypot(p[1] - self.center[1])
    }

    /// Whether `p` lies in the annulus (NaN does not).
    pub fn contains(&self, p: [f64; 2]) -> bool {
        let r = self.radius(p);
        let slack = RADIUS_SLACK * self.outer_radius.max(1.0);
        r >= self.inner_radius - slack && r <= self.outer_radius + slack
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{ddarm, elbow2, puma560};

    #[test]
    fn the_elbow_reaches_the_annulus_between_l1_minus_l2_and_l1_plus_l2() {
        let w = PlanarWorkspace::of(&elbow2()).unwrap();
        assert!(
            w.center[0].abs() < 1e-12 && w.center[1].abs() < 1e-12,
            "{w:?}"
        );
        assert!((w.outer_radius - 2.0).abs() < 1e-12, "{w:?}");
        assert!(w.inner_radius.abs() < 1e-12, "{w:?}");
        assert!(w.contains([2.0, 0.0]) && w.contains([0.0, 0.0]) && w.contains([1.0, 1.0]));
        assert!(!w.contains([2.0, 0.01]) && !w.contains([f64::NAN, 0.0]));
    }

    #[test]
    fn unequal_links_leave_a_hole_and_spatial_robots_have_no_planar_workspace() {
        let mut factors = crate::model::ChainPerturbation::<2>::uniform(1.0, 1.0);
        factors.lengths = JVec::<2>::new(1.0, 0.5);
        let short = elbow2().scaled_unchecked(&factors);
        let w = PlanarWorkspace::of(&short).unwrap();
        assert!((w.inner_radius - 0.5).abs() < 1e-12, "{w:?}");
        assert!((w.outer_radius - 1.5).abs() < 1e-12, "{w:?}");
        assert!(!w.contains([0.49, 0.0]) && w.contains([0.5, 0.0]));
        let d = PlanarWorkspace::of(&ddarm()).unwrap();
        assert!(
            d.inner_radius <= d.outer_radius && d.outer_radius > 0.0,
            "{d:?}"
        );
        assert!(PlanarWorkspace::of(&puma560()).is_none());
    }
}
