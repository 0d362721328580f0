//! The null-space subtasks of the HyRiSo laws, composed (spec §1.5): ψ_s is the sum of the
//! negative gradients of the active subtask functions, each with its own gain,
//!
//! ```text
//! ψ_s = −k_obs Σ_k Σ_{j∈Ω} (∂f_obs/∂X_sj J_sj)ᵀ − k_lim ∂f_lim/∂q
//! ```
//!
//! over the point obstacles (24) and the control points Ω of the body
//! ([`super::control_points`]), and the joint-limit barrier (25). ψ_s enters v through
//! (I − J⁺J) ([`super::sliding`]), so it never changes the task error (H8).
//!
//! A [`SubtaskSet`] is `Copy` with a fixed capacity ([`MAX_OBSTACLES`]), so the loop can
//! hold one and replace it between cycles without allocating.

use super::control_points::{control_points, CONTROL_POINT_COUNT};
use super::joint_limit_barrier::{JointLimitBarrier, JointLimitBarrierError};
use super::obstacle_barrier::{ObstacleError, PointObstacle};
use crate::model::{Hyriso, JVec};
use nalgebra::Vector2;

/// Largest number of point obstacles in a set.
pub const MAX_OBSTACLES: usize = 8;

/// Why a subtask set is refused.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum SubtaskError {
    #[error("{given} obstacles given, at most {max} are supported")]
    TooManyObstacles { given: usize, max: usize },
    #[error("{name}: must be finite and >= 0, got {value}")]
    Gain { name: &'static str, value: f64 },
    #[error(transparent)]
    Obstacle(#[from] ObstacleError),
    #[error(transparent)]
    JointLimits(#[from] JointLimitBarrierError),
}

/// What the subtasks saw at one configuration.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SubtaskStatus {
    /// min over the control points and obstacles of ‖X_sj − X_k‖, m (∞ without obstacles).
    pub min_obstacle_distance: f64,
    /// A control point at or inside an obstacle's safe distance r (the barrier's guard).
    pub obstacle_violation: bool,
    /// A variable at or past one of the barrier's limits (its guard).
    pub joint_limit_violation: bool,
}

/// The active subtasks: obstacles with their gain, joint limits with theirs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SubtaskSet {
    obstacles: [PointObstacle; MAX_OBSTACLES],
    obstacle_count: usize,
    /// k_ψ of the obstacle subtask, rad²/s (ψ in rad/s, ∂f/∂q in 1/rad: f is a ratio).
    obstacle_gain: f64,
    /// The joint-limit barrier and its k_ψ (rad/s per unit of ∂f/∂q; f's unit depends on the
    /// form: rad⁻¹² for the product over six variables, rad⁻² for the sum).
    joint_limits: Option<(JointLimitBarrier<6>, f64)>,
}

impl Default for SubtaskSet {
    fn default() -> Self {
        Self::none()
    }
}

fn check_gain(name: &'static str, value: f64) -> Result<f64, SubtaskError> {
    if value.is_finite() && value >= 0.0 {
        Ok(value)
    } else {
        Err(SubtaskError::Gain { name, value })
    }
}

impl SubtaskSet {
    /// No subtask: ψ_s = 0.
    pub fn none() -> Self {
        let placeholder = PointObstacle {
            center: Vector2::zeros(),
            avoid_distance: 0.0,
            safe_distance: 0.0,
        };
        Self {
            obstacles: [placeholder; MAX_OBSTACLES],
            obstacle_count: 0,
            obstacle_gain: 0.0,
            joint_limits: None,
        }
    }

    /// These obstacles (each checked by [`PointObstacle::new`]) with gain `gain`, replacing
    /// the set's obstacles.
    pub fn with_obstacles(
        mut self,
        obstacles: &[PointObstacle],
        gain: f64,
    ) -> Result<Self, SubtaskError> {
        if obstacles.len() > MAX_OBSTACLES {
            return Err(SubtaskError::TooManyObstacles {
                given: obstacles.len(),
                max: MAX_OBSTACLES,
            });
        }
        self.obstacle_gain = check_gain("obstacle gain k_psi", gain)?;
        for (slot, o) in self.obstacles.iter_mut().zip(obstacles) {
            *slot = PointObstacle::new(o.center, o.avoid_distance, o.safe_distance)?;
        }
        self.obstacle_count = obstacles.len();
        Ok(self)
    }

    /// The joint-limit barrier with gain `gain` (its limits checked), replacing any.
    pub fn with_joint_limits(
        mut self,
        barrier: JointLimitBarrier<6>,
        gain: f64,
    ) -> Result<Self, SubtaskError> {
        let barrier = JointLimitBarrier::new(barrier.min, barrier.max, barrier.form)?;
        self.joint_limits = Some((barrier, check_gain("joint-limit gain k_psi", gain)?));
        Ok(self)
    }

    /// The set without its joint-limit barrier.
    pub fn without_joint_limits(mut self) -> Self {
        self.joint_limits = None;
        self
    }

    pub fn obstacles(&self) -> &[PointObstacle] {
        &self.obstacles[..self.obstacle_count]
    }

    pub fn obstacle_gain(&self) -> f64 {
        self.obstacle_gain
    }

    pub fn joint_limits(&self) -> Option<&(JointLimitBarrier<6>, f64)> {
        self.joint_limits.as_ref()
    }

    /// No subtask contributes (ψ_s ≡ 0).
    pub fn is_empty(&self) -> bool {
        self.obstacle_count == 0 && self.joint_limits.is_none()
    }

    /// ψ_s at `q` (the control points on `robot`'s body) and what the subtasks saw.
    pub fn psi(&self, robot: &Hyriso, q: &JVec<6>) -> (JVec<6>, SubtaskStatus) {
        let mut psi = JVec::<6>::zeros();
        let mut status = SubtaskStatus {
            min_obstacle_distance: f64::INFINITY,
            obstacle_violation: false,
            joint_limit_violation: false,
        };
        if self.obstacle_count > 0 {
            let points = control_points(robot, q);
            for o in self.obstacles() {
                for p in points.iter().take(CONTROL_POINT_COUNT) {
                    let (share, violated) =
                        o.null_space_term(self.obstacle_gain, &p.position, &p.jacobian);
                    psi += share;
                    status.obstacle_violation |= violated;
                    status.min_obstacle_distance =
                        status.min_obstacle_distance.min(o.distance(&p.position));
                }
            }
        }
        if let Some((barrier, gain)) = &self.joint_limits {
            let (share, violated) = barrier.null_space_term(*gain, q);
            psi += share;
            status.joint_limit_violation = violated;
        }
        (psi, status)
    }
}

#[cfg(test)]
mod tests {
    use super::super::joint_limit_barrier::JointLimitForm;
    use super::super::sliding::{PlanarReference, SlidingReference};
    use super::*;
    use crate::control::hyriso::control_points::control_points;
    use crate::model::{hyriso, JMat};

    const Q0: [f64; 6] = [-0.2966, 0.4820, 0.5247, 0.6474, 0.5419, 0.5335];

    /// An obstacle 4 cm from joint 4 at Q0 (inside R = 6 cm, outside r = 3 cm), and one
    /// 4.5 cm from segment 3's chord midpoint.
    fn near_the_body() -> SubtaskSet {
        let robot = hyriso();
        let pts = control_points(&robot, &JVec::from(Q0));
        let obstacles = [
            PointObstacle::new(pts[3].position + Vector2::new(0.04, 0.0), 0.06, 0.03).unwrap(),
            PointObstacle::new(pts[2].position + Vector2::new(0.0, -0.045), 0.06, 0.03).unwrap(),
        ];
        let q_limit = 2.0;
        SubtaskSet::none()
            .with_obstacles(&obstacles, 0.01)
            .unwrap()
            .with_joint_limits(
                JointLimitBarrier::new(
                    JVec::repeat(-q_limit),
                    JVec::from([q_limit, q_limit, 0.6, q_limit, q_limit, q_limit]),
                    JointLimitForm::Product,
                )
                .unwrap(),
                1.0,
            )
            .unwrap()
    }

    /// H8 with the subtasks active: ψ_s is not zero, yet (I − J⁺J)ψ_s does not move the task
    /// (J (I − J⁺J) ψ_s = 0) and on the sliding surface the task error still decays as
    /// designed (ė = −Λe).
    #[test]
    fn h8_the_active_subtasks_do_not_change_the_task_error() {
        let robot = hyriso();
        let set = near_the_body();
        let sr = SlidingReference::planar(5.0);
        let q = JVec::from(Q0);
        let (psi, status) = set.psi(&robot, &q);
        assert!(psi.norm() > 1e-3, "{psi}");
        assert!(!status.obstacle_violation && !status.joint_limit_violation);
        assert!((status.min_obstacle_distance - 0.04).abs() < 1e-12);
        let j = sr.jacobian(&robot, &q);
        let (pinv, _, _) = sr.pseudo_inverse(&j).unwrap();
        let moved = j * (JMat::<6>::identity() - pinv * j) * psi;
        assert!(moved.norm() < 1e-12 * psi.norm(), "{moved}");
        let r = PlanarReference {
            position: sr.position(&robot, &q) + Vector2::new(0.01, -0.02),
            velocity: Vector2::new(0.05, 0.02),
            acceleration: Vector2::zeros(),
        };
        let field = |q: &JVec<6>| set.psi(&robot, q).0;
        let first = sr.signals(&robot, &q, &JVec::zeros(), &r, &field).unwrap();
        let on = sr.signals(&robot, &q, &first.v, &r, &field).unwrap();
        assert!((on.e_dot + sr.lambda * on.e).norm() < 1e-12);
        // The reference v with and without the subtask differs in joint space only.
        let without = sr
            .signals(&robot, &q, &JVec::zeros(), &r, &|_| JVec::zeros())
            .unwrap();
        assert!((first.v - without.v).norm() > 1e-4);
        assert!((j * (first.v - without.v)).norm() < 1e-12 * psi.norm());
    }

    /// The composition is the sum of each subtask's share.
    #[test]
    fn the_set_sums_the_subtasks_shares() {
        let robot = hyriso();
        let set = near_the_body();
        let q = JVec::from(Q0);
        let pts = control_points(&robot, &q);
        let mut expected = JVec::<6>::zeros();
        for o in set.obstacles() {
            for p in &pts {
                expected += o.null_space_term(0.01, &p.position, &p.jacobian).0;
            }
        }
        let (barrier, gain) = set.joint_limits().unwrap();
        expected += barrier.null_space_term(*gain, &q).0;
        assert!((set.psi(&robot, &q).0 - expected).norm() < 1e-15);
        assert_eq!(SubtaskSet::none().psi(&robot, &q).0, JVec::<6>::zeros());
    }

    /// A control point inside an obstacle's safe distance r: the guard reports it, and the
    /// push is away from the obstacle (ψ_s moves that point outward: −∂f J ψ > 0 along it).
    #[test]
    fn a_control_point_inside_r_flags_a_violation() {
        let robot = hyriso();
        let q = JVec::from(Q0);
        let pts = control_points(&robot, &q);
        let o = PointObstacle::new(pts[3].position + Vector2::new(0.02, 0.0), 0.06, 0.03).unwrap();
        let set = SubtaskSet::none().with_obstacles(&[o], 0.01).unwrap();
        let (psi, status) = set.psi(&robot, &q);
        assert!(status.obstacle_violation);
        assert!((status.min_obstacle_distance - 0.02).abs() < 1e-12);
        let point_velocity = pts[3].jacobian * psi;
        assert!(point_velocity.dot(&(pts[3].position - o.center)) > 0.0);
        let inside_limit = SubtaskSet::none()
            .with_joint_limits(
                JointLimitBarrier::new(
                    JVec::repeat(-2.0),
                    JVec::from([2.0, 2.0, 0.5, 2.0, 2.0, 2.0]),
                    JointLimitForm::Sum,
                )
                .unwrap(),
                1e-3,
            )
            .unwrap();
        let (psi, status) = inside_limit.psi(&robot, &q);
        assert!(status.joint_limit_violation);
        assert!(psi[2] < 0.0, "{psi}");
    }

    #[test]
    fn bad_sets_are_refused_with_the_reason() {
        let o = PointObstacle {
            center: Vector2::new(0.5, 0.3),
            avoid_distance: 0.06,
            safe_distance: 0.03,
        };
        let e = SubtaskSet::none()
            .with_obstacles(&[o; 9], 0.01)
            .unwrap_err();
        assert_eq!(e.to_string(), "9 obstacles given, at most 8 are supported");
        let e = SubtaskSet::none().with_obstacles(&[o], -1.0).unwrap_err();
        assert_eq!(
            e.to_string(),
            "obstacle gain k_psi: must be finite and >= 0, got -1"
        );
        let bad = PointObstacle {
            safe_distance: 0.0,
            ..o
        };
        let e = SubtaskSet::none().with_obstacles(&[bad], 0.01).unwrap_err();
        assert_eq!(
            e.to_string(),
            "obstacle at (0.5, 0.3) m: need 0 < r < R (minimum safe distance below the avoidance distance), got R = 0.06 m, r = 0 m"
        );
    }
}
