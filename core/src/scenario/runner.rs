//! Offline scenario runner: plant model and controller in one process, deterministic.
//!
//! The Tan 2004 scenarios on the generic closed loop of `closed_loop.rs`: each 1 ms cycle the
//! plant state is sampled, the scenario's reference for the cycle is built, the controller
//! steps against the nominal model, the torque goes through the same guard as in the daemon
//! (non-finite → abort, clamp to the torque limits), and the plant (the PUMA with armature
//! and friction) is integrated over the period by [`crate::sim::integrate_period`] (RK4,
//! zero-order hold).

use super::closed_loop::{run_closed_loop, velocity_divergence, Cycle, LoopHooks, LoopSettings};
use super::definition::Scenario;
use super::metrics::{ScenarioMetrics, TimeInRegion};
use super::path::error_norms;
use crate::control::tan2004::{
    DampedLeastSquares, HybridController, Switching, TaskComputedTorque,
};
use crate::control::{
    ControlDiagnostics, ControlInput, Controller, JointComputedTorque, JointGains, Reference,
    Region,
};
use crate::model::{JVec, RobotModel};
use crate::sim::{FreeSpace, PlantState};
use crate::trajectory::Compact;
use nalgebra::{Vector3, Vector6};

/// The controllers a scenario can run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ScenarioController {
    Hybrid,
    Task,
    Dls,
    Joint,
}

impl ScenarioController {
    pub const NAMES: [&'static str; 4] = ["hybrid", "task", "dls", "joint"];

    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "hybrid" => Some(Self::Hybrid),
            "task" => Some(Self::Task),
            "dls" => Some(Self::Dls),
            "joint" => Some(Self::Joint),
            _ => None,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Self::Hybrid => "hybrid",
            Self::Task => "task",
            Self::Dls => "dls",
            Self::Joint => "joint",
        }
    }
}

/// Runner settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RunConfig {
    /// RK4 substeps per control period.
    pub substeps: usize,
    /// Abort when the task position error exceeds this, m.
    pub divergence_position_m: f64,
    /// Abort when a joint velocity exceeds this multiple of its limit.
    pub divergence_velocity_factor: f64,
    /// Override of the scenario's duration, s (shorter runs for tests).
    pub duration: Option<f64>,
}

impl Default for RunConfig {
    fn default() -> Self {
        Self {
            substeps: 2,
            divergence_position_m: 0.5,
            divergence_velocity_factor: 4.0,
            duration: None,
        }
    }
}

/// One recorded cycle (plain data for plots).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TraceSample {
    pub t: f64,
    pub q: [f64; 6],
    pub qd: [f64; 6],
    pub x_des: [f64; 3],
    pub x: [f64; 3],
    pub position_error: f64,
    pub orientation_error: f64,
    /// Singular conditions of the plant at `q` (γ_b, γ_i, γ_w), whatever the controller.
    pub gamma: [f64; 3],
    /// Torque the controller asked for, and what the guard applied.
    pub tau_cmd: [f64; 6],
    pub tau_applied: [f64; 6],
    pub diagnostics: ControlDiagnostics,
}

/// A finished run.
#[derive(Clone, Debug)]
pub struct ScenarioRun {
    pub metrics: ScenarioMetrics,
    pub trace: Vec<TraceSample>,
    /// Thresholds in force (ε, μ, μ + δ per condition), for plots.
    pub eps: [f64; 3],
    pub mu: [f64; 3],
    pub mu_delta: [f64; 3],
}

/// Run `scenario` with the named controller kind (parameters from the scenario).
pub fn run_scenario<M: RobotModel<6>>(
    scenario: &Scenario,
    kind: ScenarioController,
    plant: &M,
    nominal: &M,
    config: &RunConfig,
) -> ScenarioRun {
    let p = &scenario.params;
    match kind {
        ScenarioController::Hybrid => run_with(
            scenario,
            &mut HybridController::<6>::new(p),
            kind,
            plant,
            nominal,
            config,
            |_, _| {},
        ),
        ScenarioController::Task => run_with(
            scenario,
            &mut TaskComputedTorque::new(p),
            kind,
            plant,
            nominal,
            config,
            |_, _| {},
        ),
        ScenarioController::Dls => run_with(
            scenario,
            &mut DampedLeastSquares::new(p),
            kind,
            plant,
            nominal,
            config,
            |_, _| {},
        ),
        ScenarioController::Joint => {
            let gains = JointGains {
                kp: JVec::from(p.kp_q),
                kv: JVec::from(p.kv_q),
            };
            run_with(
                scenario,
                &mut JointComputedTorque::new(gains),
                kind,
                plant,
                nominal,
                config,
                |_, _| {},
            )
        }
    }
}

/// The Tan scenarios' hooks into the generic closed loop: joint or task reference from the
/// scenario path, a [`TraceSample`] per cycle, and the divergence checks.
struct TanHooks<'a, M, F> {
    scenario: &'a Scenario,
    plant: &'a M,
    nominal: &'a M,
    joint_level: bool,
    warm: JVec<6>,
    config: &'a RunConfig,
    trace: Vec<TraceSample>,
    observe: F,
}

impl<C, M, F> LoopHooks<6, C> for TanHooks<'_, M, F>
where
    C: Controller<6>,
    M: RobotModel<6>,
    F: FnMut(&C, &TraceSample),
{
    fn input(&mut self, input: &mut ControlInput<6>, _state: &PlantState<6>) {
        let (path, nominal, t) = (&self.scenario.path, self.nominal, input.t);
        input.reference = if self.joint_level {
            Reference::Joint(path.joint_reference(nominal, t, &mut self.warm))
        } else {
            Reference::Task(path.task_reference(nominal, t))
        };
        input.goal = path.goal(nominal, t, self.joint_level);
        // The Tan experiments run in free space without a force sensor.
        input.wrench = Vector6::zeros();
    }

    fn record(&mut self, controller: &C, c: &Cycle<6>) {
        let desired = self.scenario.path.task_reference(self.nominal, c.t).pose;
        let actual = self.plant.fk(&c.state.q);
        let (position_error, orientation_error) = error_norms(&desired, &actual);
        let sample = TraceSample {
            t: c.t,
            q: c.state.q.into(),
            qd: c.state.qd.into(),
            x_des: desired.translation.vector.into(),
            x: actual.translation.vector.into(),
            position_error,
            orientation_error,
            gamma: self.plant.singular_conditions(&c.state.q).values,
            tau_cmd: c.output.tau.into(),
            tau_applied: (*c.tau_applied).into(),
            diagnostics: c.output.diagnostics,
        };
        self.trace.push(sample);
        (self.observe)(controller, &sample);
    }

    fn check(&mut self, c: &Cycle<6>) -> Option<String> {
        let t = c.t;
        let position_error = self.trace.last().map_or(f64::NAN, |s| s.position_error);
        if position_error.is_nan() || position_error > self.config.divergence_position_m {
            return Some(format!(
                "task position error {:.3} m exceeded {} m at t = {t:.3} s",
                Compact(position_error),
                self.config.divergence_position_m
            ));
        }
        velocity_divergence(
            c.state,
            self.plant.limits(),
            self.config.divergence_velocity_factor,
            t,
        )
    }
}

/// Run `scenario` with a given controller value, calling `observe(controller, sample)` after
/// every cycle (tests use it to inspect the hybrid controller's replanned paths).
pub fn run_with<C: Controller<6>, M: RobotModel<6>>(
    scenario: &Scenario,
    controller: &mut C,
    kind: ScenarioController,
    plant: &M,
    nominal: &M,
    config: &RunConfig,
    observe: impl FnMut(&C, &TraceSample),
) -> ScenarioRun {
    let params = &scenario.params;
    let dt = params.period;
    let duration = config.duration.unwrap_or(scenario.duration);
    let cycles = (duration / dt).round() as usize;
    let limits = *plant.limits();
    // A controller that takes no task references is run on the joint-space reference.
    let joint_level = !controller.takes_task_references();
    let goal_position = scenario
        .path
        .task_reference(nominal, scenario.path.end_time())
        .pose
        .translation
        .vector;
    let mut hooks = TanHooks {
        scenario,
        plant,
        nominal,
        joint_level,
        warm: scenario.q0,
        config,
        trace: Vec::with_capacity(cycles),
        observe,
    };
    let end = run_closed_loop(
        plant,
        nominal,
        &FreeSpace,
        controller,
        &mut hooks,
        scenario.q0,
        &LoopSettings {
            dt,
            cycles,
            substeps: config.substeps,
        },
    );
    let trace = hooks.trace;
    let metrics = summarize(
        scenario,
        kind,
        duration,
        &trace,
        &limits.tau_max,
        goal_position,
        end.abort_reason,
    );
    let mu_delta = std::array::from_fn(|i| params.mu[i] + params.delta[i]);
    ScenarioRun {
        metrics,
        trace,
        eps: params.eps,
        mu: params.mu,
        mu_delta,
    }
}

/// Metrics of a trace (one sample per control period of `scenario.params.period`); also used
/// by `armctl scenario run --live` on the cycles a daemon recorded.
pub fn summarize(
    scenario: &Scenario,
    kind: ScenarioController,
    duration: f64,
    trace: &[TraceSample],
    tau_max: &JVec<6>,
    goal_position: Vector3<f64>,
    abort_reason: Option<String>,
) -> ScenarioMetrics {
    let dt = scenario.params.period;
    let mu = scenario.params.mu;
    let mut m = ScenarioMetrics {
        scenario: scenario.name.to_string(),
        controller: kind.name().to_string(),
        duration_s: duration,
        simulated_s: trace.len() as f64 * dt,
        completed: abort_reason.is_none(),
        diverged: abort_reason.is_some(),
        abort_reason,
        reached_singular: false,
        reached_singular_at_s: None,
        time_at_singular_s: 0.0,
        min_abs_gamma: [f64::INFINITY; 3],
        final_abs_gamma: [f64::NAN; 3],
        torque_limit_hit: false,
        torque_limit_hit_at_s: None,
        saturated_cycles: 0,
        max_abs_torque: vec![0.0; 6],
        torque_limits: tau_max.iter().copied().collect(),
        max_abs_joint_velocity: vec![0.0; 6],
        max_position_error_m: 0.0,
        final_position_error_m: f64::NAN,
        rms_position_error_m: 0.0,
        max_orientation_error_rad: 0.0,
        final_orientation_error_rad: f64::NAN,
        final_goal_error_m: f64::NAN,
        switches: 0,
        joint_level_switches: 0,
        time_in_region_s: TimeInRegion::default(),
        final_velocity_reversals: 0,
    };
    let mut sum_sq = 0.0;
    let mut prev: Option<&TraceSample> = None;
    // For controllers without regions: where the hybrid automaton would be.
    let mut automaton = Switching::new(&scenario.params);
    automaton.reset(&trace.first().map_or([f64::NAN; 3], |s| s.gamma));
    for s in trace {
        let gamma = s.gamma;
        let singular = (0..3).any(|i| gamma[i].abs() < mu[i]);
        if singular {
            m.time_at_singular_s += dt;
            if !m.reached_singular {
                m.reached_singular = true;
                m.reached_singular_at_s = Some(s.t);
            }
        }
        for i in 0..3 {
            if gamma[i].is_finite() {
                m.min_abs_gamma[i] = m.min_abs_gamma[i].min(gamma[i].abs());
            }
        }
        let mut clamped = false;
        for i in 0..6 {
            let tau = s.tau_cmd[i].abs();
            m.max_abs_torque[i] =
                m.max_abs_torque[i].max(if tau.is_finite() { tau } else { f64::INFINITY });
            clamped |= tau.is_nan() || tau > tau_max[i];
            m.max_abs_joint_velocity[i] = m.max_abs_joint_velocity[i].max(s.qd[i].abs());
        }
        if clamped {
            m.saturated_cycles += 1;
            if !m.torque_limit_hit {
                m.torque_limit_hit = true;
                m.torque_limit_hit_at_s = Some(s.t);
            }
        }
        m.max_position_error_m = m.max_position_error_m.max(s.position_error);
        m.max_orientation_error_rad = m.max_orientation_error_rad.max(s.orientation_error);
        sum_sq += s.position_error * s.position_error;
        let would_be = automaton.update(&gamma).region;
        let region = if s.diagnostics.region == Region::None {
            would_be
        } else {
            s.diagnostics.region
        };
        match region {
            Region::Omega2 => m.time_in_region_s.omega2 += dt,
            Region::Omega1 => m.time_in_region_s.omega1 += dt,
            Region::Omega0 | Region::None => m.time_in_region_s.omega0 += dt,
        }
        if let Some(p) = prev {
            if p.diagnostics.mode != s.diagnostics.mode {
                m.switches += 1;
            }
            if (p.diagnostics.ms2 > 0.5) != (s.diagnostics.ms2 > 0.5) {
                m.joint_level_switches += 1;
            }
        }
        prev = Some(s);
    }
    if let Some(last) = trace.last() {
        m.final_abs_gamma = last.gamma.map(f64::abs);
        m.final_position_error_m = last.position_error;
        m.final_orientation_error_rad = last.orientation_error;
        m.final_goal_error_m = (Vector3::from(last.x) - goal_position).norm();
        m.rms_position_error_m = (sum_sq / trace.len() as f64).sqrt();
    }
    // Oscillation indicator: sign reversals of the velocity along the path direction in the
    // last second.
    let direction = {
        let first = trace
            .first()
            .map(|s| Vector3::from(s.x_des))
            .unwrap_or_default();
        let d = goal_position - first;
        if d.norm() > 1e-9 {
            d.normalize()
        } else {
            Vector3::x()
        }
    };
    let tail = (1.0 / dt) as usize;
    let start = trace.len().saturating_sub(tail);
    let mut last_sign = 0.0;
    for w in trace[start..].windows(2) {
        let v = (Vector3::from(w[1].x) - Vector3::from(w[0].x)).dot(&direction);
        // Ignore creeping below 1 mm/s.
        if v.abs() * (1.0 / dt) < 1e-3 {
            continue;
        }
        let sign = v.signum();
        if last_sign != 0.0 && sign != last_sign {
            m.final_velocity_reversals += 1;
        }
        last_sign = sign;
    }
    m
}
