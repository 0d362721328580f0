//! Classical fourth-order Runge-Kutta under zero-order-hold torque, with steps split at the
//! environment's non-smooth events.
//!
//! RK4's accuracy needs a smooth right-hand side; a penalty wall's force has a kink where
//! contact begins and ends, and a stage that straddles it makes an energy error of order
//! `k h² d` per crossing, of either sign (measured on a 1e6 N/m wall: +150 % of the impact
//! energy over 17 bounces at 2 substeps of 1 ms, +19 % at 8). So when the environment's
//! switching function ([`Environment::event`]) changes sign over a step, the step is split
//! at the crossing (regula falsi on the step fraction, a few RK4 trial steps) and finished
//! from there: no stage sees the kink. Smooth environments (`event` = None) take plain steps,
//! bit for bit what they took before.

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

/// Regula-falsi iterations locating an event inside a step (the switching function is smooth
/// along the step, so a few give the crossing to far below the step's own error).
const EVENT_ITERATIONS: usize = 8;

/// One step of length `h` that splits at a sign change of the environment's switching
/// function: the part before the event, then the rest (at most one split per step).
fn step_with_events<const N: usize, E: Environment<N> + ?Sized>(
    model: &dyn RobotModel<N>,
    env: &E,
    state: &mut PlantState<N>,
    tau: &JVec<N>,
    h: f64,
) {
    let Some(g0) = env.event(model, &state.q, &state.qd) else {
        rk4_step(model, env, state, tau, h);
        return;
    };
    let start = *state;
    rk4_step(model, env, state, tau, h);
    // The acceleration at the step's start, which `qdd` reports whatever the split.
    let qdd0 = state.qdd;
    let g1 = env.event(model, &state.q, &state.qd).unwrap_or(g0);
    if !(g0 != 0.0 && g1 != 0.0 && (g0 < 0.0) != (g1 < 0.0)) {
        return;
    }
    // Bracket [a, b] of the step fraction with g(a), g(b) of opposite signs.
    let (mut a, mut ga, mut b, mut gb) = (0.0, g0, 1.0, g1);
    let mut at = start;
    for _ in 0..EVENT_ITERATIONS {
        let theta = (a - ga * (b - a) / (gb - ga)).clamp(a, b);
        let mut trial = start;
        rk4_step(model, env, &mut trial, tau, theta * h);
        let g = env.event(model, &trial.q, &trial.qd).unwrap_or(0.0);
        if g == 0.0 || !g.is_finite() {
            a = theta;
            at = trial;
            break;
        }
        if (g < 0.0) == (ga < 0.0) {
            (a, ga, at) = (theta, g, trial);
        } else {
            (b, gb) = (theta, g);
        }
    }
    // Finish from the last point on the start's side of the event (up to the crossing).
    *state = at;
    rk4_step(model, env, state, tau, (1.0 - a) * h);
    state.qdd = qdd0;
    state.t = start.t + h;
}

/// Advance the plant over one control period (s) in `substeps` equal RK4 steps with the
/// torque held constant (zero-order hold), each split at an environment event, then refresh
/// the sensed wrench.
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
        step_with_events(model, env, state, tau, h);
    }
    // Land exactly on the period boundary so that long runs do not accumulate rounding.
    state.t = t_end;
    state.wrench = env.wrench(model, state.t, &state.q, &state.qd);
}
