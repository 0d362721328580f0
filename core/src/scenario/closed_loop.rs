//! The offline closed loop every scenario runs, for any joint count: plant model, environment
//! and controller in one process, deterministic.
//!
//! Each control period `k` (time `t = k dt`):
//! 1. the controller's input is prefilled from the plant state (`t`, `dt`, `q`, `qd`, the
//!    environment wrench the force sensor reads, no measured torque, reference and goal at
//!    rest at `q`) and the scenario's [`LoopHooks::input`] sets the reference and goal (and may
//!    change the sensed wrench, e.g. add sensor noise);
//! 2. the controller steps against the nominal model;
//! 3. the torque goes through the daemon's clamp ([`guard_torque`]: NaN stays NaN);
//! 4. [`LoopHooks::record`] sees the cycle (and the controller, for tests that inspect it);
//! 5. a non-finite torque stops the run ("non-finite torque at t = ... s"), then
//!    [`LoopHooks::check`] may stop it with its own reason;
//! 6. the plant is integrated over the period under the applied torque
//!    ([`crate::sim::integrate_period`], RK4, zero-order hold, `substeps` steps).
//!
//! The Tan 2004 runner (`runner.rs`) is one user; scenarios on other robots and controllers
//! write their own hooks and keep the same loop.

use crate::control::{ControlInput, ControlOutput, Controller, Reference};
use crate::model::{JVec, JointLimits, RobotModel};
use crate::sim::{integrate_period, Environment, PlantState};
use crate::trajectory::Compact;

/// Loop settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LoopSettings {
    /// Control period, s.
    pub dt: f64,
    /// Periods to run.
    pub cycles: usize,
    /// RK4 substeps per period.
    pub substeps: usize,
}

/// One cycle as the hooks see it.
#[derive(Clone, Copy, Debug)]
pub struct Cycle<'a, const N: usize> {
    pub k: usize,
    pub t: f64,
    /// Plant state at the start of the period (what the controller measured).
    pub state: &'a PlantState<N>,
    pub input: &'a ControlInput<N>,
    pub output: &'a ControlOutput<N>,
    /// Torque after the clamp, N m.
    pub tau_applied: &'a JVec<N>,
}

/// What a scenario adds to the loop.
pub trait LoopHooks<const N: usize, C: ?Sized> {
    /// Set the cycle's reference and goal (prefilled at rest at `q`); may also change the
    /// sensed wrench or measured torque.
    fn input(&mut self, input: &mut ControlInput<N>, state: &PlantState<N>);
    /// Record the cycle (called for every cycle that ran, including the last one of an
    /// aborted run).
    fn record(&mut self, controller: &C, cycle: &Cycle<N>);
    /// Stop the run with a reason (after the loop's own non-finite-torque check).
    fn check(&mut self, _cycle: &Cycle<N>) -> Option<String> {
        None
    }
}

/// How a run ended.
#[derive(Clone, Debug, PartialEq)]
pub struct LoopEnd<const N: usize> {
    /// Why the run stopped early (None: all cycles ran).
    pub abort_reason: Option<String>,
    /// Cycles recorded.
    pub cycles: usize,
    /// Plant state after the last integration.
    pub state: PlantState<N>,
}

/// The daemon's torque clamp, offline: within `±tau_max` unchanged, outside clamped, NaN (in
/// the torque or the limit) NaN. Not `f64::clamp`: that panics on a NaN limit.
pub fn guard_torque<const N: usize>(tau: &JVec<N>, tau_max: &JVec<N>) -> JVec<N> {
    tau.zip_map(tau_max, |tau, max| {
        if tau >= -max && tau <= max {
            tau
        } else if tau > max {
            max
        } else if tau < -max {
            -max
        } else {
            f64::NAN
        }
    })
}

/// "joint J velocity V rad/s exceeded F x its limit at t = T s" when some `|qd_i|` exceeds
/// `factor` times its limit (NaN counts as exceeded).
pub fn velocity_divergence<const N: usize>(
    state: &PlantState<N>,
    limits: &JointLimits<N>,
    factor: f64,
    t: f64,
) -> Option<String> {
    let i = (0..N).find(|&i| {
        let v = state.qd[i].abs();
        v.is_nan() || v > factor * limits.qd_max[i]
    })?;
    Some(format!(
        "joint {} velocity {:.2} rad/s exceeded {} x its limit at t = {t:.3} s",
        i + 1,
        Compact(state.qd[i]),
        factor
    ))
}

/// Run the loop from rest at `q0` (the controller is reset there against `nominal`).
pub fn run_closed_loop<const N: usize, C, H, E>(
    plant: &dyn RobotModel<N>,
    nominal: &dyn RobotModel<N>,
    env: &E,
    controller: &mut C,
    hooks: &mut H,
    q0: JVec<N>,
    settings: &LoopSettings,
) -> LoopEnd<N>
where
    C: Controller<N> + ?Sized,
    H: LoopHooks<N, C>,
    E: Environment<N> + ?Sized,
{
    let dt = settings.dt;
    let tau_max = plant.limits().tau_max;
    let mut state = PlantState::at_rest(q0);
    controller.reset(nominal, &state.q, &state.qd);
    let mut abort_reason = None;
    let mut cycles = 0;
    for k in 0..settings.cycles {
        let t = k as f64 * dt;
        let rest = Reference::Joint(crate::control::JointReference::at_rest(state.q));
        let mut input = ControlInput {
            t,
            dt,
            q: state.q,
            qd: state.qd,
            tau_measured: JVec::zeros(),
            wrench: state.wrench,
            reference: rest,
            goal: rest,
        };
        hooks.input(&mut input, &state);
        let output = controller.step(nominal, &input);
        let tau_applied = guard_torque(&output.tau, &tau_max);
        let cycle = Cycle {
            k,
            t,
            state: &state,
            input: &input,
            output: &output,
            tau_applied: &tau_applied,
        };
        hooks.record(controller, &cycle);
        cycles += 1;
        if !output
            .tau
            .iter()
            .chain(tau_applied.iter())
            .all(|v| v.is_finite())
        {
            abort_reason = Some(format!("non-finite torque at t = {t:.3} s"));
            break;
        }
        if let Some(reason) = hooks.check(&cycle) {
            abort_reason = Some(reason);
            break;
        }
        integrate_period(plant, env, &mut state, &tau_applied, dt, settings.substeps);
    }
    LoopEnd {
        abort_reason,
        cycles,
        state,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::{Hold, HoldGains};
    use crate::model::elbow2;
    use crate::sim::FreeSpace;

    struct Count {
        recorded: usize,
        stop_at: usize,
    }

    impl<C: ?Sized> LoopHooks<2, C> for Count {
        fn input(&mut self, _: &mut ControlInput<2>, _: &PlantState<2>) {}
        fn record(&mut self, _: &C, _: &Cycle<2>) {
            self.recorded += 1;
        }
        fn check(&mut self, c: &Cycle<2>) -> Option<String> {
            (c.k == self.stop_at).then(|| format!("stopped at {}", c.k))
        }
    }

    #[test]
    fn the_guard_clamps_and_keeps_nan() {
        let max = JVec::<2>::new(10.0, f64::NAN);
        let out = guard_torque(&JVec::<2>::new(-20.0, 1.0), &max);
        assert_eq!(out[0], -10.0);
        assert!(out[1].is_nan());
        assert!(guard_torque(&JVec::<2>::new(f64::NAN, 0.0), &JVec::repeat(1.0))[0].is_nan());
    }

    #[test]
    fn a_hook_can_stop_the_run_and_the_last_cycle_is_recorded() {
        let m = elbow2();
        let q0 = JVec::<2>::new(0.0, 1.0);
        let mut hold = Hold::new(HoldGains::uniform(100.0, 20.0));
        let mut hooks = Count {
            recorded: 0,
            stop_at: 7,
        };
        let settings = LoopSettings {
            dt: 1e-3,
            cycles: 100,
            substeps: 2,
        };
        let end = run_closed_loop(&m, &m, &FreeSpace, &mut hold, &mut hooks, q0, &settings);
        assert_eq!(end.abort_reason.as_deref(), Some("stopped at 7"));
        assert_eq!((end.cycles, hooks.recorded), (8, 8));
        // Seven periods were integrated: the plant's clock says so.
        assert!((end.state.t - 0.007).abs() < 1e-15);
    }
}
