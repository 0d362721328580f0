//! Classical fourth-order Runge-Kutta under zero-order-hold torque.

use super::Environment;
use crate::model::{JVec, RobotModel};
use nalgebra::Vector6;

/// State of a simulated plant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlantState<const N: usize> {
    /// Simulated time, s.
    pub t: f64,
    pub q: JVec<N>,
    pub qd: JVec<N>,
    /// Acceleration at the start of the last step, rad/s^2.
    pub qdd: JVec<N>,
    /// Environment wrench at the end of the last step (what a force sensor reads).
    pub wrench: Vector6<f64>,
}

impl<const N: usize> PlantState<N> {
    pub fn at_rest(q: JVec<N>) -> Self {
        Self {
            t: 0.0,
            q,
            qd: JVec::zeros(),
            qdd: JVec::zeros(),
            wrench: Vector6::zeros(),
        }
    }
}

fn accel<const N: usize, E: Environment<N> + ?Sized>(
    model: &dyn RobotModel<N>,
    env: &E,
    t: f64,
    q: &JVec<N>,
    qd: &JVec<N>,
    tau: &JVec<N>,
) -> JVec<N> {
    let w = env.wrench(model, t, q, qd);
    let tau_total = tau + env.joint_disturbance(t, q, qd);
    model.forward_dynamics(q, qd, &tau_total, Some(&w))
}

/// One RK4 step of length `h` (s) under constant actuator torque `tau`.
pub fn rk4_step<const N: usize, E: Environment<N> + ?Sized>(
    model: &dyn RobotModel<N>,
    env: &E,
    state: &mut PlantState<N>,
    tau: &JVec<N>,
    h: f64,
) {
    let (t, q, qd) = (state.t, state.q, state.qd);
    let k1v = qd;
    let k1a = accel(model, env, t, &q, &qd, tau);
    let k2v = qd + k1a * (h / 2.0);
    let k2a = accel(model, env, t + h / 2.0, &(q + k1v * (h / 2.0)), &k2v, tau);
    let k3v = qd + k2a * (h / 2.0);
    let k3a = accel(model, env, t + h / 2.0, &(q + k2v * (h / 2.0)), &k3v, tau);
    let k4v = qd + k3a * h;
    let k4a = accel(model, env, t + h, &(q + k3v * h), &k4v, tau);
    state.q = q + (k1v + k2v * 2.0 + k3v * 2.0 + k4v) * (h / 6.0);
    state.qd = qd + (k1a + k2a * 2.0 + k3a * 2.0 + k4a) * (h / 6.0);
    state.qdd = k1a;
    state.t = t + h;
}

/// Advance the plant over one control period (s) in `substeps` equal RK4 steps with the
/// torque held constant (zero-order hold), then refresh the sensed wrench.
pub fn integrate_period<const N: usize, E: Environment<N> + ?Sized>(
    model: &dyn RobotModel<N>,
    env: &E,
    state: &mut PlantState<N>,
    tau: &JVec<N>,
    period: f64,
    substeps: usize,
) {
    let n = substeps.max(1);
    let h = period / n as f64;
    let t_end = state.t + period;
    for _ in 0..n {
        rk4_step(model, env, state, tau, h);
    }
    // Land exactly on the period boundary so that long runs do not accumulate rounding.
    state.t = t_end;
    state.wrench = env.wrench(model, state.t, &state.q, &state.qd);
}
