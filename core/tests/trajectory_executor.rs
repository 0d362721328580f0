//! The executor's behaviour in closed loop: PUMA 560 plant (RK4, armature and friction) under
//! the joint computed-torque controller with the Tan 2004 gains, 1 kHz, as in the daemon.
//!
//! Torque steps are measured on the full command torque. (Until the controllers ramped their
//! Coulomb feedforward through zero velocity, `control::friction_at_reference`, these tests
//! had to subtract it: it flipped by `2 Tc`, 24.7 N m on PUMA joint 1, whenever the desired
//! velocity changed sign.)
//!
//! Bounds stated here (and in docs/protocol.md):
//! - preemption: the largest change of any joint torque between
//!   consecutive cycles around the preemption stays below 1 N m (without the blend, the same
//!   preemption steps it by tens of N m, shown by the naive run);
//! - cancel and hold: the reference decelerates within `stop_limit_fraction` of the
//!   acceleration limits and stops on the path.

use armd_core::control::{ControlInput, Controller, JointComputedTorque, JointGains, Reference};
use armd_core::model::{puma560, JVec, RobotModel, SerialChain};
use armd_core::sim::{integrate_period, FreeSpace, PlantState};
use armd_core::trajectory::{AbortReason, Executor, ExecutorConfig, Trajectory, TrajectoryState};
use nalgebra::Vector6;

const Q0: [f64; 6] = [0.0, 0.7, -2.0, 0.0, 0.6, 0.0];
const DT: f64 = 1e-3;

fn q0() -> JVec<6> {
    JVec::from_column_slice(&Q0)
}

fn moved(d: [f64; 6]) -> JVec<6> {
    q0() + JVec::from_column_slice(&d)
}

/// Closed loop: the plant, the controller and the executor, one cycle at a time.
struct Rig {
    model: SerialChain<6>,
    plant: PlantState<6>,
    controller: JointComputedTorque<6>,
    exec: Executor<6>,
    t: f64,
    last_tau: Option<JVec<6>>,
    max_step: f64,
}

impl Rig {
    fn new() -> Self {
        let model = puma560();
        let mut controller = JointComputedTorque::new(JointGains::tan2004_puma560());
        controller.reset(&model, &q0(), &JVec::zeros());
        let exec = Executor::new(ExecutorConfig::default(), model.limits().qdd_max, q0());
        Self {
            model,
            plant: PlantState::at_rest(q0()),
            controller,
            exec,
            t: 0.0,
            last_tau: None,
            max_step: 0.0,
        }
    }

    /// One cycle; returns the reference used and the torque.
    fn cycle(&mut self) -> (Reference<6>, JVec<6>) {
        let (out, finished) =
            self.exec
                .reference(&self.model, self.t, &self.plant.q, &self.plant.qd);
        drop(finished);
        let input = ControlInput {
            t: self.t,
            dt: DT,
            q: self.plant.q,
            qd: self.plant.qd,
            tau_measured: JVec::zeros(),
            wrench: Vector6::zeros(),
            reference: out.reference,
            goal: out.goal,
        };
        let tau_command = self.controller.step(&self.model, &input).tau;
        let tau = tau_command;
        if let Some(prev) = self.last_tau {
            self.max_step = self.max_step.max((tau - prev).amax());
        }
        self.last_tau = Some(tau);
        integrate_period(
            &self.model,
            &FreeSpace,
            &mut self.plant,
            &tau_command,
            DT,
            4,
        );
        self.t += DT;
        (out.reference, tau)
    }

    fn run_for(&mut self, seconds: f64) -> Vec<(Reference<6>, JVec<6>)> {
        let n = (seconds / DT).round() as usize;
        (0..n).map(|_| self.cycle()).collect()
    }
}

fn joint(r: &Reference<6>) -> armd_core::control::JointReference<6> {
    match r {
        Reference::Joint(j) => *j,
        Reference::Task(_) => panic!("joint reference expected"),
    }
}

fn traj(id: u64, points: &[(f64, JVec<6>)]) -> Box<Trajectory<6>> {
    Box::new(Trajectory::from_joint_points(id, points).unwrap())
}

#[test]
fn a_trajectory_executes_and_succeeds() {
    let mut rig = Rig::new();
    rig.exec.start(
        &rig.model,
        traj(
            1,
            &[(0.0, q0()), (1.5, moved([0.4, -0.2, 0.3, 0.0, 0.0, 0.0]))],
        ),
        0.0,
    );
    rig.run_for(2.0);
    let p = rig.exec.progress();
    assert_eq!(
        (p.id, p.state, p.fraction),
        (1, TrajectoryState::Succeeded, 1.0)
    );
    assert!((rig.plant.q - moved([0.4, -0.2, 0.3, 0.0, 0.0, 0.0])).amax() < 0.02);
}

fn largest_step_around(samples: &[(Reference<6>, JVec<6>)], from: usize, to: usize) -> f64 {
    samples[from..to]
        .windows(2)
        .map(|w| (w[1].1 - w[0].1).amax())
        .fold(0.0, f64::max)
}

#[test]
fn preemption_starts_from_the_current_desired_state_without_a_torque_jump() {
    let a_goal = moved([0.6, 0.3, 0.0, 0.0, 0.0, 0.0]);
    // Blended preemption at t = 1 s, mid-motion (joint 1 at its peak speed, ~0.56 rad/s).
    let mut rig = Rig::new();
    rig.exec
        .start(&rig.model, traj(1, &[(0.0, q0()), (2.0, a_goal)]), 0.0);
    let before = rig.run_for(1.0);
    let desired = joint(&before.last().unwrap().0);
    let b = traj(2, &[(0.0, desired.q), (2.0, q0())]);
    let old = rig.exec.start(&rig.model, b, rig.t);
    assert_eq!(old.map(|t| t.id()), Some(1));
    let after = rig.run_for(3.0);
    assert_eq!(rig.exec.progress().state, TrajectoryState::Succeeded);
    assert_eq!(rig.exec.progress().id, 2);
    // Reference continuity across the switch: position, velocity and acceleration.
    let (r0, r1) = (desired, joint(&after[0].0));
    assert!(
        (r1.q - r0.q).amax() < 1e-3,
        "position jump {}",
        (r1.q - r0.q).amax()
    );
    assert!(
        (r1.qd - r0.qd).amax() < 0.02,
        "velocity jump {}",
        (r1.qd - r0.qd).amax()
    );
    assert!(
        (r1.qdd - r0.qdd).amax() < 0.5,
        "acceleration jump {}",
        (r1.qdd - r0.qdd).amax()
    );
    let mut all = before.clone();
    all.extend(after.iter().copied());
    let blended = largest_step_around(&all, 990, 1100);

    // The same preemption without the blend (a fresh executor: nothing to continue from).
    let mut naive = Rig::new();
    naive
        .exec
        .start(&naive.model, traj(1, &[(0.0, q0()), (2.0, a_goal)]), 0.0);
    let n_before = naive.run_for(1.0);
    let mut fresh = Executor::new(
        ExecutorConfig::default(),
        naive.model.limits().qdd_max,
        desired.q,
    );
    fresh.start(
        &naive.model,
        traj(2, &[(0.0, desired.q), (2.0, q0())]),
        naive.t,
    );
    naive.exec = fresh;
    let n_after = naive.run_for(0.2);
    let mut n_all = n_before;
    n_all.extend(n_after);
    let jump = largest_step_around(&n_all, 990, 1100);
    let own = largest_step_around(&before, 10, before.len());
    println!(
        "largest torque step per cycle around the preemption: blended {blended:.3} N m, naive {jump:.3} N m \
         (the unpreempted motion itself: {own:.3} N m)"
    );
    assert!(
        blended < 1.0,
        "blended preemption steps the torque by {blended} N m"
    );
    assert!(
        jump > 10.0 * blended,
        "the naive switch should jump ({jump} N m)"
    );
}

#[test]
fn cancel_decelerates_along_the_path_and_holds() {
    let mut rig = Rig::new();
    let goal = moved([0.8, 0.0, 0.0, 0.0, 0.0, 0.0]);
    rig.exec
        .start(&rig.model, traj(3, &[(0.0, q0()), (2.0, goal)]), 0.0);
    rig.run_for(1.0);
    rig.exec.cancel(rig.t);
    let stop = rig.run_for(2.0);
    let p = rig.exec.progress();
    assert_eq!(p.state, TrajectoryState::Cancelled);
    assert!(
        p.fraction > 0.5 && p.fraction < 0.95,
        "stopped at {}",
        p.fraction
    );
    let limit = ExecutorConfig::default().stop_limit_fraction * rig.model.limits().qdd_max[0];
    let peak_decel = stop
        .iter()
        .map(|(r, _)| joint(r).qdd[0].abs())
        .fold(0.0, f64::max);
    assert!(
        peak_decel <= limit * 1.05,
        "deceleration {peak_decel} beyond {limit}"
    );
    // It stops on the path (joints 2..6 never left it) and stays there.
    let last = joint(&stop.last().unwrap().0);
    assert_eq!(last.qd, JVec::<6>::zeros());
    assert!((last.q.fixed_rows::<5>(1) - q0().fixed_rows::<5>(1)).amax() < 1e-12);
    assert!(rig.max_step < 5.0, "torque step {}", rig.max_step);
}

#[test]
fn hold_pauses_and_resume_continues_to_success() {
    let mut rig = Rig::new();
    let goal = moved([0.5, 0.0, 0.0, 0.0, 0.0, 0.0]);
    rig.exec
        .start(&rig.model, traj(4, &[(0.0, q0()), (2.0, goal)]), 0.0);
    rig.run_for(0.8);
    rig.exec.hold(rig.t);
    rig.run_for(1.0);
    let paused = rig.exec.progress();
    assert!(paused.held && paused.state == TrajectoryState::Executing);
    rig.run_for(1.0);
    assert_eq!(
        rig.exec.progress().fraction,
        paused.fraction,
        "a held trajectory does not advance"
    );
    rig.exec.resume(rig.t);
    rig.run_for(2.5);
    assert_eq!(rig.exec.progress().state, TrajectoryState::Succeeded);
    assert!(rig.max_step < 5.0, "torque step {}", rig.max_step);
}

#[test]
fn path_and_goal_tolerances_abort_with_the_reason() {
    let model = puma560();
    let goal = moved([0.5, 0.0, 0.0, 0.0, 0.0, 0.0]);
    // Path: the robot does not move at all while the reference leaves.
    let mut exec = Executor::new(ExecutorConfig::default(), model.limits().qdd_max, q0());
    exec.start(&model, traj(5, &[(0.0, q0()), (1.0, goal)]), 0.0);
    let mut t = 0.0;
    while exec.active_id().is_some() && t < 2.0 {
        exec.reference(&model, t, &q0(), &JVec::zeros());
        t += DT;
    }
    let p = exec.progress();
    assert_eq!(
        (p.state, p.abort_reason),
        (TrajectoryState::Aborted, AbortReason::PathTolerance)
    );
    // Goal: the robot follows within the path tolerance but stops 0.1 rad short.
    let config = ExecutorConfig::default();
    let mut exec = Executor::new(config, model.limits().qdd_max, q0());
    let tr = traj(6, &[(0.0, q0()), (1.0, goal)]);
    let copy = (*tr).clone();
    exec.start(&model, tr, 0.0);
    let mut t = 0.0;
    while exec.active_id().is_some() && t < 10.0 {
        let mut q = copy.sample_joint(t).q;
        q[0] = q[0].min(goal[0] - 0.1);
        exec.reference(&model, t, &q, &JVec::zeros());
        t += DT;
    }
    let p = exec.progress();
    assert_eq!(
        (p.state, p.abort_reason),
        (TrajectoryState::Aborted, AbortReason::GoalTolerance)
    );
    assert!(
        (t - (1.0 + config.goal_time)).abs() < 0.01,
        "aborted at {t}"
    );
}

#[test]
fn reanchor_restarts_the_reference_at_the_measured_state() {
    let model = puma560();
    let mut exec = Executor::new(ExecutorConfig::default(), model.limits().qdd_max, q0());
    exec.start(
        &model,
        traj(
            7,
            &[(0.0, q0()), (2.0, moved([0.5, 0.0, 0.0, 0.0, 0.0, 0.0]))],
        ),
        0.0,
    );
    exec.reference(&model, 0.0, &q0(), &JVec::zeros());
    let measured = moved([0.01, -0.02, 0.0, 0.0, 0.0, 0.0]);
    let qd = JVec::<6>::from_column_slice(&[0.1, 0.0, 0.0, 0.0, 0.0, 0.0]);
    exec.reanchor(&model, 0.5, &measured, &qd);
    let (out, _) = exec.reference(&model, 0.5, &measured, &qd);
    let r = joint(&out.reference);
    assert!((r.q - measured).amax() < 1e-12);
    assert!((r.qd - qd).amax() < 1e-12);
    // ... and is back on the trajectory once the blend is over.
    let (out, _) = exec.reference(
        &model,
        0.5 + ExecutorConfig::default().blend_time + 0.01,
        &measured,
        &qd,
    );
    let on_path = Trajectory::<6>::from_joint_points(
        0,
        &[(0.0, q0()), (2.0, moved([0.5, 0.0, 0.0, 0.0, 0.0, 0.0]))],
    )
    .unwrap()
    .sample_joint(0.5 + ExecutorConfig::default().blend_time + 0.01);
    assert!((joint(&out.reference).q - on_path.q).amax() < 1e-12);
}

/// Issue 9 §1: with `path_tolerance = nan` the path check compared `error > NaN` (always
/// false) and was off; a 1 rad step of the reference then ran to `succeeded` at 3.78 rad/s.
/// The check is now written so that NaN trips it, and the daemon refuses the setting
/// (`ExecutorConfig::validate`).
#[test]
fn regression_nan_path_tolerance_a_1_rad_step_can_no_longer_succeed() {
    let step = moved([1.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
    let run = |path_tolerance: f64| {
        let mut rig = Rig::new();
        rig.exec.set_config(ExecutorConfig {
            path_tolerance,
            ..ExecutorConfig::default()
        });
        // A trajectory standing at a point 1 rad away: the reference steps by 1 rad at once.
        rig.exec
            .start(&rig.model, Box::new(Trajectory::hold(9, step)), 0.0);
        let mut peak_speed: f64 = 0.0;
        for _ in 0..5000 {
            rig.cycle();
            peak_speed = peak_speed.max(rig.plant.qd[0].abs());
            if rig.exec.active_id().is_none() {
                break;
            }
        }
        (rig.exec.progress(), peak_speed, rig.t)
    };
    // What the NaN used to do: the same as no path check at all (an infinite tolerance,
    // which the settings validation refuses too) lets the step run to success (26.5 rad/s
    // peak here: this rig has no torque guard; the daemon's clamp gave 3.78 rad/s).
    let (unchecked, speed, _) = run(f64::INFINITY);
    assert_eq!(unchecked.state, TrajectoryState::Succeeded);
    println!("1 rad step without a path check: succeeded, peak joint 1 speed {speed:.2} rad/s");
    assert!(speed > 1.0, "the step is a violent motion ({speed} rad/s)");

    for tolerance in [f64::NAN, ExecutorConfig::default().path_tolerance] {
        let (p, speed, t) = run(tolerance);
        assert_eq!(
            (p.state, p.abort_reason),
            (TrajectoryState::Aborted, AbortReason::PathTolerance),
            "path_tolerance {tolerance}"
        );
        assert!(t <= 2.0 * DT, "aborted at the first cycle, not at {t} s");
        // The aborting cycle already holds: the step never reaches the controller.
        assert!(speed < 0.1, "stopped before moving ({speed} rad/s)");
    }
    let nan = ExecutorConfig {
        path_tolerance: f64::NAN,
        ..ExecutorConfig::default()
    };
    assert_eq!(
        nan.validate(DT).unwrap_err().to_string(),
        "executor.path_tolerance: must be in (0, 1] rad, got NaN"
    );
}
