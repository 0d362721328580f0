//! Desired motion handed to controllers.

use crate::model::JVec;
use nalgebra::{Isometry3, Vector6};

/// Desired joint motion.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointReference<const N: usize> {
    pub q: JVec<N>,
    pub qd: JVec<N>,
    pub qdd: JVec<N>,
}

impl<const N: usize> JointReference<N> {
    /// Standing still at `q`.
    pub fn at_rest(q: JVec<N>) -> Self {
        Self {
            q,
            qd: JVec::zeros(),
            qdd: JVec::zeros(),
        }
    }
}

/// Desired end-effector motion in the base frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TaskReference {
    /// Desired pose (position + unit quaternion).
    pub pose: Isometry3<f64>,
    /// Desired twist `[v; omega]`, m/s and rad/s.
    pub twist: Vector6<f64>,
    /// Desired acceleration `[a; alpha]`, m/s^2 and rad/s^2.
    pub accel: Vector6<f64>,
}

impl TaskReference {
    /// Standing still at `pose`.
    pub fn at_rest(pose: Isometry3<f64>) -> Self {
        Self {
            pose,
            twist: Vector6::zeros(),
            accel: Vector6::zeros(),
        }
    }
}

/// Desired motion for one cycle, in joint or task space.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Reference<const N: usize> {
    Joint(JointReference<N>),
    Task(TaskReference),
}
