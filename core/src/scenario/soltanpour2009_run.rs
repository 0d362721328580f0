//! The offline closed loop of the Soltanpour & Shafiei (2009) circle (spec §3.1): the true
//! elbow2 plant (Table 1, friction) under the disturbance T_d, one of the four backstepping
//! laws holding its estimated model, and the series the claims are checked on.
//!
//! The loop passes the plant's model to the controller as its measurement (the end-effector
//! sensor of (28)/(29), and the true error of the diagnostics); the controller's estimate is
//! its own. The task error of every run is computed here from the plant state:
//! `‖X_d(t) − fk_true(q)‖`. The joint law (25) gets `q_d = IK_estimated(X_d)` (damped
//! Newton on the estimated arm, warm-started, so unreachable points of the circle end on the
//! stretched arm), `q̇_d`, `q̈_d` by central differences of that sequence.

use crate::control::soltanpour2009::{
    BacksteppingError, BacksteppingParams, Law, RobustBackstepping,
};
use crate::control::{ControlInput, JointReference, Reference, TaskReference};
use crate::model::{
    elbow2, lumped_uncertainty_bound, BoundsError, Elbow2Disturbance, JVec, LumpedUncertaintyBound,
    RobotModel, SerialChain, UncertaintySample,
};
use crate::scenario::closed_loop::{
    run_closed_loop, velocity_divergence, Cycle, LoopHooks, LoopSettings,
};
use crate::sim::PlantState;
use nalgebra::{Isometry3, Matrix2, Translation3, Vector2, Vector6};

/// What to run.
#[derive(Clone, Debug, PartialEq)]
pub struct CircleSetup {
    pub law: Law,
    pub params: BacksteppingParams,
    /// Circle radius, m, and centre (x, y), m.
    pub radius: f64,
    pub center: [f64; 2],
    /// Period of one revolution, s (counter-clockwise, start angle 0: chosen).
    pub period: f64,
    pub duration: f64,
    /// T_d amplitudes, N m, and angular frequency, rad/s (`T_d = a sin(ω t)`: chosen).
    pub disturbance: [f64; 2],
    pub disturbance_omega: f64,
    /// Start at rest, rad (the paper: end effector at (1, 1), elbow up: (0, π/2)).
    pub q0: [f64; 2],
    pub dt: f64,
    pub substeps: usize,
}

impl CircleSetup {
    /// The paper's experiment (with the spec's choices) for `law`.
    pub fn paper(law: Law) -> Self {
        Self {
            law,
            params: BacksteppingParams::default(),
            radius: 0.5,
            center: [0.95, 0.95],
            period: 5.0,
            duration: 5.0,
            disturbance: Elbow2Disturbance::TABLE1.amplitude,
            disturbance_omega: Elbow2Disturbance::TABLE1.omega,
            q0: [0.0, std::f64::consts::FRAC_PI_2],
            dt: 1e-3,
            substeps: 2,
        }
    }

    /// Desired position, velocity, acceleration at `t`, m, m/s, m/s².
    pub fn circle(&self, t: f64) -> (Vector2<f64>, Vector2<f64>, Vector2<f64>) {
        let w = 2.0 * std::f64::consts::PI / self.period;
        let (s, c) = (w * t).sin_cos();
        let r = self.radius;
        (
            Vector2::new(self.center[0] + r * c, self.center[1] + r * s),
            Vector2::new(-r * w * s, r * w * c),
            Vector2::new(-r * w * w * c, -r * w * w * s),
        )
    }
}

/// The recorded series (one entry per control cycle).
#[derive(Clone, Debug, Default)]
pub struct CircleRun {
    pub t: Vec<f64>,
    /// Desired and true end-effector positions, m.
    pub x_d: Vec<Vector2<f64>>,
    pub x: Vec<Vector2<f64>>,
    /// ‖X_d − X‖ from the plant state, m.
    pub task_error: Vec<f64>,
    /// The controller's computed error norm (`computed_error_m` / `computed_task_error_m`).
    pub computed_error: Vec<f64>,
    /// ‖true − computed‖ error ((31)'s ẽ), m.
    pub error_difference: Vec<f64>,
    /// Commanded torque, N m.
    pub tau: Vec<[f64; 2]>,
    pub qd: Vec<[f64; 2]>,
    pub z_norm: Vec<f64>,
    pub abort_reason: Option<String>,
    pub torque_limits: [f64; 2],
    /// The lumped uncertainty η along the desired circle (true arm, v = q̈_d, ‖T_d‖ the
    /// amplitudes' norm), sampled every 10 ms.
    pub eta: Option<LumpedUncertaintyBound>,
}

/// Position of `model`'s end effector, m.
fn tip(model: &dyn RobotModel<2>, q: &JVec<2>) -> Vector2<f64> {
    let t = model.fk(q).translation.vector;
    Vector2::new(t.x, t.y)
}

/// Damped Newton IK of the planar position on `model` from `q` (warm start): the closest
/// the arm gets (the stretched arm for an unreachable point). Joint 2 is kept ≥ 0 (the
/// elbow branch q2 > 0 of the spec), so leaving the stretched arm never flips the branch.
pub fn planar_ik(model: &dyn RobotModel<2>, target: &Vector2<f64>, mut q: JVec<2>) -> JVec<2> {
    const MU2: f64 = 1e-4;
    for _ in 0..50 {
        let dx = target - tip(model, &q);
        if dx.norm() < 1e-12 {
            break;
        }
        let j = model.jacobian(&q);
        let jp = Matrix2::new(j[(0, 0)], j[(0, 1)], j[(1, 0)], j[(1, 1)]);
        let a = jp * jp.transpose() + Matrix2::identity() * MU2;
        let Some(inv) = a.try_inverse() else { break };
        q += jp.transpose() * (inv * dx);
        q[1] = q[1].max(0.0);
    }
    q
}

struct Hooks<'a> {
    setup: &'a CircleSetup,
    plant: &'a SerialChain<2>,
    /// Joint reference of the joint law (one per cycle).
    joint_path: Vec<JointReference<2>>,
    run: CircleRun,
}

impl LoopHooks<2, RobustBackstepping<2>> for Hooks<'_> {
    fn input(&mut self, input: &mut ControlInput<2>, _: &PlantState<2>) {
        let k = (input.t / self.setup.dt).round() as usize;
        let r = if self.setup.law.is_task() {
            let (x, v, a) = self.setup.circle(input.t);
            Reference::Task(TaskReference {
                pose: Isometry3::from_parts(Translation3::new(x.x, x.y, 0.0), Default::default()),
                twist: Vector6::new(v.x, v.y, 0.0, 0.0, 0.0, 0.0),
                accel: Vector6::new(a.x, a.y, 0.0, 0.0, 0.0, 0.0),
            })
        } else {
            Reference::Joint(self.joint_path[k.min(self.joint_path.len() - 1)])
        };
        input.reference = r;
        input.goal = r;
    }

    fn record(&mut self, _: &RobustBackstepping<2>, c: &Cycle<2>) {
        let (xd, _, _) = self.setup.circle(c.t);
        let x = tip(self.plant, &c.state.q);
        let run = &mut self.run;
        run.t.push(c.t);
        run.x_d.push(xd);
        run.x.push(x);
        run.task_error.push((xd - x).norm());
        let d = &c.output.diagnostics.extra;
        run.computed_error.push(d[1]);
        run.error_difference.push(d[2]);
        run.z_norm.push(d[4]);
        run.tau.push([c.output.tau[0], c.output.tau[1]]);
        run.qd.push([c.state.qd[0], c.state.qd[1]]);
    }

    fn check(&mut self, c: &Cycle<2>) -> Option<String> {
        velocity_divergence(c.state, self.plant.limits(), 4.0, c.t)
    }
}

/// Run the circle for `setup`.
pub fn run_circle(setup: &CircleSetup) -> Result<CircleRun, BacksteppingError> {
    let plant = elbow2();
    let mut controller = RobustBackstepping::new(setup.law, &setup.params, &plant)?;
    let cycles = (setup.duration / setup.dt).round() as usize;
    let q0 = JVec::<2>::from(setup.q0);
    let joint_path = if setup.law.is_task() {
        Vec::new()
    } else {
        joint_reference(setup, controller.estimate(), q0, cycles)
    };
    let env = Elbow2Disturbance {
        amplitude: setup.disturbance,
        omega: setup.disturbance_omega,
    };
    let mut hooks = Hooks {
        setup,
        plant: &plant,
        joint_path,
        run: CircleRun {
            torque_limits: [plant.limits().tau_max[0], plant.limits().tau_max[1]],
            ..CircleRun::default()
        },
    };
    let settings = LoopSettings {
        dt: setup.dt,
        cycles,
        substeps: setup.substeps.max(1),
    };
    let end = run_closed_loop(
        &plant,
        &plant,
        &env,
        &mut controller,
        &mut hooks,
        q0,
        &settings,
    );
    hooks.run.abort_reason = end.abort_reason;
    hooks.run.eta = circle_uncertainty(setup, &plant, controller.estimate()).ok();
    Ok(hooks.run)
}

/// Fraction of the estimated reach where the joint law's target radius starts to saturate.
pub const REACH_SOFT_START: f64 = 0.95;
/// Fraction of the estimated reach the saturated radius approaches.
pub const REACH_SOFT_LIMIT: f64 = 0.99;

/// The lumped uncertainty η (9) along the desired circle of `setup`: the true arm's motion
/// (IK of `truth`, the circle inside its reach), v = q̈_d (u ≈ 0 on the path), ‖T_d‖ = the
/// amplitudes' norm, sampled every 10 ms; safety factor 1.
pub fn circle_uncertainty(
    setup: &CircleSetup,
    truth: &SerialChain<2>,
    estimate: &SerialChain<2>,
) -> Result<LumpedUncertaintyBound, BoundsError> {
    let cycles = (setup.duration / setup.dt).round() as usize;
    let samples: Vec<UncertaintySample<2>> =
        joint_reference(setup, truth, JVec::from(setup.q0), cycles)
            .iter()
            .step_by(10)
            .map(|r| UncertaintySample {
                q: r.q,
                qd: r.qd,
                v: r.qdd,
            })
            .collect();
    let d = Vector2::from(setup.disturbance).norm();
    lumped_uncertainty_bound(truth, estimate, &samples, d, 1.0)
}

/// `q_d = IK_estimated(X_d)` at every cycle (entry `k` at t = k dt, `cycles` entries), with
/// central-difference velocities and accelerations: the joint law's reference, offline and
/// (sampled every 20 ms) live.
pub fn joint_reference(
    setup: &CircleSetup,
    estimate: &SerialChain<2>,
    q0: JVec<2>,
    cycles: usize,
) -> Vec<JointReference<2>> {
    let dt = setup.dt;
    // The estimated arm is shorter than the true one (reach 1.8 m for 0.9-scaled links) and
    // cannot reach the far arc of the circle: the target radius is saturated smoothly (C2)
    // between 0.95 and 0.99 of the estimated reach, so that q_d stays off the stretched-arm
    // singularity, where q̇2 = ṙ / (dr/dq2) grows without bound.
    let reach = tip(estimate, &JVec::zeros()).norm();
    let (r0, rc) = (REACH_SOFT_START * reach, REACH_SOFT_LIMIT * reach);
    let saturate = |x: Vector2<f64>| {
        let r = x.norm();
        if r <= r0 {
            x
        } else {
            x * ((r0 + (rc - r0) * ((r - r0) / (rc - r0)).tanh()) / r)
        }
    };
    let mut q = q0;
    let mut qs = Vec::with_capacity(cycles + 3);
    // One sample before t = 0 for the differences at the start.
    for k in -1..=(cycles as i64 + 1) {
        let (x, _, _) = setup.circle(k as f64 * dt);
        q = planar_ik(estimate, &saturate(x), q);
        qs.push(q);
    }
    (1..=cycles)
        .map(|i| JointReference {
            q: qs[i],
            qd: (qs[i + 1] - qs[i - 1]) / (2.0 * dt),
            qdd: (qs[i + 1] - qs[i] * 2.0 + qs[i - 1]) / (dt * dt),
        })
        .collect()
}
