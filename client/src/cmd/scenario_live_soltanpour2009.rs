//! The live plan of `soltanpour2009-circle` (`armctl scenario run soltanpour2009-circle --live
//! [--fast] [--controller LAW] [--set KEY=VALUE]...`): the offline setup
//! (`armd_core::scenario::soltanpour2009::circle_setup`), run through `armd-plant --robot
//! elbow2` and `armd --robot elbow2 --controller LAW`.
//!
//! - Plant: the true elbow2 at the scenario's start pose, integrated as offline (RK4, the
//!   scenario's substeps), with T_d as
//!   `[environment.joint_disturbance]` (the scenario's amplitudes and ω; t is the plant's time,
//!   so T_d's phase at the circle's start is the plant time then, not 0 as offline).
//! - Daemon: realtime, or fast with `--fast` (the plant stepped in simulated time), the law
//!   from its first cycle, `[controllers.backstepping]` from the scenario's parameters
//!   (including its `initial_error`, `estimated` by default as offline), recording to MCAP.
//! - What is sent: the validator requires a trajectory to start and end at rest and within
//!   2 mm of the arm, and the paper's circle starts 0.45 m away at full speed. The live
//!   trajectory therefore starts at rest where the arm is (measured just before sending), a
//!   [`LEAD_IN_S`] quintic lead-in reaches X_d(0) with the circle's velocity and acceleration,
//!   then the circle itself (exact position, velocity and acceleration knots every
//!   [`KNOT_SPACING_S`]), then a [`RAMP_DOWN_S`] stop along the circle. The task laws get it as
//!   a planar task trajectory (`t, x, y, vx, vy, ax, ay`); the joint law (25) as the joint
//!   trajectory the offline run uses (IK of the *estimated* arm, `joint_reference`), with the
//!   lead-in and stop in joint space.
//! - The window: `duration` s from the cycle where the executed reference reaches the circle's
//!   start (the recorded desired position or joint reference nearest X_d(0) / q_d(0) in the
//!   first [`LEAD_IN_S`] + 2 s of the trajectory), timed by the cycle counter. The initial
//!   error of the window is therefore the lead-in's tracking error, not the offline 0.45 m:
//!   the live run is compared with the offline run with `start_on_circle = true` (docs).
//! - Metrics: the offline `metrics` on a run rebuilt from the recorded cycles: X = fk of the
//!   recorded (true, noise-free) joint state, X_d the paper's circle at the window's time,
//!   the computed error, (31)'s difference and ‖z‖ from the recorded diagnostics (carried
//!   over stale cycles), the controller's torque.

use std::process::ExitCode;
use std::time::Duration;

use anyhow::{anyhow, bail, Context, Result};
use armd_core::control::soltanpour2009::RobustBackstepping;
use armd_core::model::{elbow2, JVec, RobotModel};
use armd_core::record::CycleRecord;
use armd_core::scenario::soltanpour2009::{circle_setup, report_of_run};
use armd_core::scenario::soltanpour2009_run::{
    circle_uncertainty, joint_reference, CircleRun, CircleSetup,
};
use armd_core::scenario::ParamSet;
use armd_core::trajectory::{JointWaypoint, PlanarWaypoint, Waypoints};
use nalgebra::Vector2;

use crate::client::Reply;
use crate::cmd::scenario::ScenarioRunArgs;
use crate::cmd::scenario_live::finish_live_report;
use crate::cmd::scenario_live_sharifi2015::window_fault;
use crate::live_run::{
    connect, cycle_window, follow_to_end, live_out_dir, start_plant_and_daemon, stop_and_load,
    Children, LiveSetup,
};

/// The scenario with this live plan.
pub const NAME: &str = "soltanpour2009-circle";

/// Lead-in from rest at the arm to the circle's start at full speed, s.
pub const LEAD_IN_S: f64 = 1.0;
/// Stop after the circle, s.
pub const RAMP_DOWN_S: f64 = 1.0;
/// Spacing of the circle's knots, s (quintic Hermite knots with exact position, velocity and
/// acceleration: the interpolation error on the 0.5 m circle is below 1e-9 m).
pub const KNOT_SPACING_S: f64 = 0.02;
/// How far into the trajectory the window's start is searched, s (the lead-in, plus an
/// approach segment the daemon may prepend if the arm moved by more than the start tolerance
/// between the measurement and the validation).
const WINDOW_SEARCH_S: f64 = LEAD_IN_S + 2.0;

/// The executor's tolerances: the sensor-free law tracks a circle scaled by the estimate
/// (0.19 m off the true one by design, docs/soltanpour2009.md); 0.5 m and 1 rad keep the
/// checks for a run that really went astray.
const EXECUTOR: &str = "[executor]\npath_tolerance = 1.0\npath_tolerance_m = 0.5\n\
                        goal_tolerance = 1.0\ngoal_tolerance_m = 0.5\n";

/// The plant's configuration: the offline run's integration (RK4, `substeps` per period)
/// and T_d.
pub fn plant_config(s: &CircleSetup) -> String {
    format!(
        "substep = {:?}\n\n[environment.joint_disturbance]\namplitude = [{:?}, {:?}]\nomega = {:?}\n",
        s.dt / s.substeps.max(1) as f64,
        s.disturbance[0],
        s.disturbance[1],
        s.disturbance_omega
    )
}

/// The daemon's `[controllers.backstepping]` (appended to the live run's config).
pub fn controller_config(s: &CircleSetup) -> Result<String> {
    let table = toml::to_string(&s.params).context("writing [controllers.backstepping]")?;
    Ok(format!("\n[controllers.backstepping]\n{table}"))
}

/// The planar trajectory of the task laws from `start` (m, at rest): see the module docs.
pub fn planar_trajectory(s: &CircleSetup, start: Vector2<f64>) -> Vec<PlanarWaypoint> {
    let knot = |t: f64, x: Vector2<f64>, v: Vector2<f64>, a: Vector2<f64>| PlanarWaypoint {
        t,
        position: [x.x, x.y],
        velocity: Some([v.x, v.y]),
        acceleration: Some([a.x, a.y]),
    };
    let zero = Vector2::zeros();
    let mut pts = vec![knot(0.0, start, zero, zero)];
    let n = (s.duration / KNOT_SPACING_S).round().max(1.0) as usize;
    for k in 0..=n {
        let t = s.duration * k as f64 / n as f64;
        let (x, v, a) = s.circle(t);
        pts.push(knot(LEAD_IN_S + t, x, v, a));
    }
    // Stop where a constant deceleration from the circle's speed would: half the ramp on.
    let (end, _, _) = s.circle(s.duration + RAMP_DOWN_S / 2.0);
    pts.push(knot(LEAD_IN_S + s.duration + RAMP_DOWN_S, end, zero, zero));
    pts
}

/// The joint trajectory of the joint law from `q_start` (rad, at rest): the offline
/// reference `path` (entry k at t = k dt) every [`KNOT_SPACING_S`], with the lead-in and the
/// stop in joint space.
pub fn joint_trajectory(
    s: &CircleSetup,
    path: &[armd_core::control::JointReference<2>],
    q_start: JVec<2>,
) -> Result<Vec<JointWaypoint>> {
    let knot = |t: f64, q: JVec<2>, qd: JVec<2>, qdd: JVec<2>| {
        let mut w = JointWaypoint::new(t, q.as_slice());
        let mut v = [0.0; armd_core::MAX_DOF];
        let mut a = [0.0; armd_core::MAX_DOF];
        v[..2].copy_from_slice(qd.as_slice());
        a[..2].copy_from_slice(qdd.as_slice());
        w.qd = Some(v);
        w.qdd = Some(a);
        w
    };
    let zero = JVec::<2>::zeros();
    let mut pts = vec![knot(0.0, q_start, zero, zero)];
    let step = (KNOT_SPACING_S / s.dt).round().max(1.0) as usize;
    let last = path
        .len()
        .checked_sub(1)
        .ok_or_else(|| anyhow!("the joint reference is empty"))?;
    let mut k = 0;
    loop {
        let r = &path[k.min(last)];
        pts.push(knot(LEAD_IN_S + k as f64 * s.dt, r.q, r.qd, r.qdd));
        if k >= last {
            break;
        }
        k = (k + step).min(last);
    }
    let end = &path[last];
    pts.push(knot(
        LEAD_IN_S + last as f64 * s.dt + RAMP_DOWN_S,
        end.q + end.qd * (RAMP_DOWN_S / 2.0),
        zero,
        zero,
    ));
    Ok(pts)
}

pub fn run(
    args: &ScenarioRunArgs,
    controller: &str,
    params: &ParamSet,
    instance: &str,
) -> Result<ExitCode> {
    let setup = circle_setup(controller, params)?;
    let law = setup.law;
    if (setup.dt - 1e-3).abs() > 1e-12 {
        bail!("scenario {NAME} runs live at the daemon's 1 kHz only");
    }
    let plant = elbow2();
    // The controller's estimate (the joint law's IK, η's bound), as the daemon builds it.
    let estimate = RobustBackstepping::new(law, &setup.params, &plant)
        .map_err(|e| anyhow!("{e}"))?
        .estimate()
        .clone();
    let mode = if args.fast { "fast" } else { "realtime" };
    let out = live_out_dir(
        args.out.as_deref(),
        &format!("out/scenario-live/{NAME}-{}", law.name()),
        instance,
    )?;
    let cycles = (setup.duration / setup.dt).round() as usize;
    let path = if law.is_task() {
        Vec::new()
    } else {
        joint_reference(&setup, &estimate, JVec::from(setup.q0), cycles)
    };
    let plant_toml = plant_config(&setup);
    let controllers_toml = controller_config(&setup)?;
    let mut children = Children::default();
    let recordings = start_plant_and_daemon(
        &mut children,
        &LiveSetup {
            instance,
            robot: "elbow2",
            mode,
            q0: &setup.q0,
            out: &out,
            controller: Some(law.name()),
            config_name: "armd-scenario.toml",
            extra_config: &controllers_toml,
            executor_config: EXECUTOR,
            plant_config: &plant_toml,
        },
    )?;
    let client = connect(instance)?;
    // Start where the arm is now (T_d and the law move it a little before the trajectory).
    let status = client.status(Duration::from_secs(2))?;
    let q_now = JVec::<2>::new(status.q[0], status.q[1]);
    let waypoints = if law.is_task() {
        let x = plant.fk(&q_now).translation.vector;
        Waypoints::Planar(planar_trajectory(&setup, Vector2::new(x.x, x.y)))
    } else {
        Waypoints::Joint(joint_trajectory(&setup, &path, q_now)?)
    };
    eprintln!(
        "sending {NAME}: {} {} waypoints ({LEAD_IN_S} s lead-in, {} s circle, {RAMP_DOWN_S} s stop), controller {}, {mode}",
        waypoints.len(),
        waypoints.space().name(),
        setup.duration,
        law.name()
    );
    let reply = client.submit(&waypoints)?;
    let id = match &reply {
        Reply::Accepted { id, .. } => *id,
        Reply::Rejected { .. } => {
            return Err(crate::cmd::scenario_live::rejected(
                "the scenario's trajectory",
                &reply,
            ))
        }
    };
    let total = LEAD_IN_S + setup.duration + RAMP_DOWN_S;
    let abort_reason = follow_to_end(&client, id, total)?;
    drop(client);
    let rec = stop_and_load(&mut children, &recordings, id)?;
    let (records, first) = (&rec.cycles, rec.first);
    let from = window_start(&setup, &path, &records[first..]) + first;
    let window = cycle_window(records, from, cycles);
    let c_end = window[0].cycle + cycles as u64;
    let dropped = cycles.saturating_sub(window.len());
    if dropped > 0 && window.last().is_some_and(|r| r.cycle + 1 >= c_end) {
        eprintln!("warning: {dropped} cycles of the window are missing from the recording (recorder drops)");
    }
    let mut run = run_from_records(&setup, window)?;
    run.abort_reason = abort_reason.or_else(|| {
        window_fault(window, cycles, setup.dt).filter(|_| {
            // Shorter only by recorder drops: the window itself was run to its end.
            window.last().is_none_or(|r| r.cycle + 1 < c_end)
                || window
                    .iter()
                    .any(|r| r.flags & CycleRecord::FLAG_FAULT_HOLD != 0)
        })
    });
    run.eta = circle_uncertainty(&setup, &plant, &estimate).ok();
    let alignment = reference_alignment(&setup, &path, window);
    eprintln!(
        "window: cycle {} on ({:.3} s after the trajectory started); executed reference within {:.2e} {} of the offline one",
        window[0].cycle,
        (window[0].cycle - records[first].cycle) as f64 * setup.dt,
        alignment,
        if law.is_task() { "m" } else { "rad" }
    );
    let report = report_of_run(&setup, &run);
    finish_live_report(&out, &report, args.json, &rec.file)
}

/// Distance of a record's executed reference from the offline reference at `t` (task laws:
/// the desired position, m; joint law: the joint reference, rad).
fn reference_distance(
    s: &CircleSetup,
    path: &[armd_core::control::JointReference<2>],
    r: &CycleRecord,
    t: f64,
) -> f64 {
    if s.law.is_task() {
        let (x, _, _) = s.circle(t);
        (Vector2::new(r.ee_position_des[0], r.ee_position_des[1]) - x).norm()
    } else {
        let k = ((t / s.dt).round() as usize).min(path.len().saturating_sub(1));
        let q = path.get(k).map_or(JVec::<2>::zeros(), |p| p.q);
        (JVec::<2>::new(r.q_des[0], r.q_des[1]) - q).amax()
    }
}

/// Index (in `records`, the cycles from the trajectory's first on) where the executed
/// reference is nearest the circle's start.
fn window_start(
    s: &CircleSetup,
    path: &[armd_core::control::JointReference<2>],
    records: &[CycleRecord],
) -> usize {
    let n = records.len().min((WINDOW_SEARCH_S / s.dt).round() as usize);
    (0..n)
        .min_by(|&a, &b| {
            let da = reference_distance(s, path, &records[a], 0.0);
            let db = reference_distance(s, path, &records[b], 0.0);
            da.total_cmp(&db)
        })
        .unwrap_or(0)
}

/// Largest distance of the executed reference from the offline one over the window.
fn reference_alignment(
    s: &CircleSetup,
    path: &[armd_core::control::JointReference<2>],
    window: &[CycleRecord],
) -> f64 {
    let c0 = window[0].cycle;
    window
        .iter()
        .map(|r| reference_distance(s, path, r, (r.cycle - c0) as f64 * s.dt))
        .fold(0.0, f64::max)
}

/// The offline runner's series rebuilt from the recorded window (see the module docs).
pub fn run_from_records(s: &CircleSetup, window: &[CycleRecord]) -> Result<CircleRun> {
    let plant = elbow2();
    let c0 = window[0].cycle;
    let mut run = CircleRun {
        torque_limits: [plant.limits().tau_max[0], plant.limits().tau_max[1]],
        ..CircleRun::default()
    };
    let mut diagnostics = window[0].diagnostics;
    for r in window {
        if r.dof != 2 {
            bail!("cycle {}: {} joints recorded, elbow2 has 2", r.cycle, r.dof);
        }
        // A stale cycle carries no diagnostics: keep the previous ones.
        if r.flags & CycleRecord::FLAG_STALE_STATE == 0 {
            diagnostics = r.diagnostics;
        }
        let t = (r.cycle - c0) as f64 * s.dt;
        let (q, qd) = r.measured::<2>();
        let (xd, _, _) = s.circle(t);
        let tip = plant.fk(&q).translation.vector;
        let x = Vector2::new(tip.x, tip.y);
        let d = &diagnostics.extra;
        run.t.push(t);
        run.x_d.push(xd);
        run.x.push(x);
        run.task_error.push((xd - x).norm());
        run.computed_error.push(d[1]);
        run.error_difference.push(d[2]);
        run.z_norm.push(d[4]);
        run.tau.push([r.tau_controller[0], r.tau_controller[1]]);
        run.qd.push([qd[0], qd[1]]);
    }
    Ok(run)
}

#[cfg(test)]
mod tests {
    use super::*;
    use armd_core::control::soltanpour2009::Law;
    use armd_core::scenario::{find_scenario, scenario_params};
    use armd_core::trajectory::{ValidationConfig, Validator};

    fn setup(controller: &str) -> CircleSetup {
        let s = find_scenario(NAME).unwrap();
        circle_setup(controller, &scenario_params(s, &[] as &[&str]).unwrap()).unwrap()
    }

    #[test]
    fn the_sent_circle_is_the_offline_circle_after_the_lead_in_and_validates() {
        let s = setup("backstepping-task");
        let model = elbow2();
        let q0 = JVec::<2>::from(s.q0);
        let x0 = model.fk(&q0).translation.vector;
        let pts = planar_trajectory(&s, Vector2::new(x0.x, x0.y));
        let v = Validator::new(&model, *model.limits(), ValidationConfig::default());
        let traj = v.validate(1, &Waypoints::Planar(pts), &q0).unwrap();
        for k in 0..=500 {
            let t = k as f64 * 0.01;
            let armd_core::control::Reference::Task(r) = traj.sample(LEAD_IN_S + t) else {
                panic!("not a task reference")
            };
            let (x, v, _) = s.circle(t);
            let p = r.pose.translation.vector;
            assert!(
                (Vector2::new(p.x, p.y) - x).norm() < 1e-9,
                "t = {t}: {p} vs {x}"
            );
            assert!(
                (Vector2::new(r.twist[0], r.twist[1]) - v).norm() < 1e-6,
                "t = {t}"
            );
        }
    }

    #[test]
    fn the_joint_law_gets_the_offline_joint_reference_and_it_validates() {
        let s = setup("backstepping-joint");
        let plant = elbow2();
        let est = RobustBackstepping::new(Law::Joint, &s.params, &plant)
            .unwrap()
            .estimate()
            .clone();
        let q0 = JVec::<2>::from(s.q0);
        let path = joint_reference(&s, &est, q0, 5000);
        let pts = joint_trajectory(&s, &path, q0).unwrap();
        let v = Validator::new(&plant, *plant.limits(), ValidationConfig::default());
        let traj = v.validate(1, &Waypoints::Joint(pts), &q0).unwrap();
        for k in (0..5000).step_by(20) {
            let q = traj.sample_joint(LEAD_IN_S + k as f64 * 1e-3).q;
            assert!((q - path[k].q).amax() < 1e-9, "k = {k}");
        }
    }

    #[test]
    fn the_plant_gets_td_and_the_daemon_the_scenarios_parameters() {
        let s = setup("backstepping-sensorless");
        assert_eq!(
            plant_config(&s),
            "substep = 0.0005\n\n[environment.joint_disturbance]\namplitude = [50.0, 10.0]\nomega = 1.0\n"
        );
        let table: toml::Table = toml::from_str(&controller_config(&s).unwrap()).unwrap();
        let b = &table["controllers"]["backstepping"];
        assert_eq!(b["alpha"].as_float(), Some(20.0));
        assert_eq!(b["initial_error"].as_str(), Some("estimated"));
    }
}
