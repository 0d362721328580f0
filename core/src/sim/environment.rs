//! What acts on the robot besides its actuators.

use crate::model::{JVec, RobotModel};
use nalgebra::Vector6;

/// External effects on the plant, evaluated at every integration stage.
pub trait Environment<const N: usize> {
    /// Wrench `[f; n]` the environment applies to the end effector (base coordinates, moment
    /// about the end-effector point) at time `t` (s) and state `(q, qd)`.
    fn wrench(&self, model: &dyn RobotModel<N>, t: f64, q: &JVec<N>, qd: &JVec<N>) -> Vector6<f64>;

    /// Disturbance torque acting directly on the joints, N m.
    fn joint_disturbance(&self, _t: f64, _q: &JVec<N>, _qd: &JVec<N>) -> JVec<N> {
        JVec::zeros()
    }

    /// A switching function of the environment's non-smooth events (a contact beginning or
    /// ending), continuous in the state, whose sign changes exactly at the event; None when
    /// the environment is smooth. The integrator splits a step at a sign change so that no
    /// RK4 stage straddles the kink (`integrator.rs`).
    fn event(&self, _model: &dyn RobotModel<N>, _q: &JVec<N>, _qd: &JVec<N>) -> Option<f64> {
        None
    }
}

/// No contact, no disturbance.
#[derive(Clone, Copy, Debug, Default)]
pub struct FreeSpace;

impl<const N: usize> Environment<N> for FreeSpace {
    fn wrench(&self, _: &dyn RobotModel<N>, _: f64, _: &JVec<N>, _: &JVec<N>) -> Vector6<f64> {
        Vector6::zeros()
    }
}

/// A constant wrench `[f; n]` (N, N m; base coordinates, moment about the end-effector
/// point) on the end effector, from t = 0: the patient's push of Sharifi et al. (2015)
/// offline.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ConstantWrench(pub Vector6<f64>);

impl<const N: usize> Environment<N> for ConstantWrench {
    fn wrench(&self, _: &dyn RobotModel<N>, _: f64, _: &JVec<N>, _: &JVec<N>) -> Vector6<f64> {
        self.0
    }
}
