//! The wrench guard as processes (issue 12 §2): the plant pushes on the end effector with a
//! force ramp (`[environment] wrench_profile`: 0 N until 1 s, -60 N along base z at 2 s, held
//! to 6 s, back to 0 N at 6.5 s); the daemon (`[guard] wrench_max = { force = 40, moment =
//! 10 }`) must enter the compliant stop when the ramp crosses 40 N, show `wrench_limit` and
//! `fault_hold` in its status, refuse a resume while the force is above the release level
//! (80 % of the limit) and accept one once it is gone, and record the stop: every stop cycle
//! flagged and its torque exactly gravity compensation and damping (no stiffness), the arm
//! yielding along the push, the `fault` / `fault_cleared` events naming `wrench_limit`, and
//! `replay --verify` agreeing (the stop cycles are not stepped).

use std::process::{Command, Stdio};
use std::time::Duration;

use armctl::recording::load_recording;
use armd_core::model::{puma560, JVec, RobotModel};
use armd_core::record::CycleRecord;
use armd_tests::{bin, faults, spawn_daemon, spawn_plant, unique_instance, wait_status};

const DAMPING: [f64; 6] = [40.0, 60.0, 40.0, 4.0, 4.0, 4.0];

fn resume(instance: &str) -> (Option<i32>, String) {
    let out = Command::new(bin("armctl"))
        .args(["--instance", instance, "resume", "--json"])
        .stdin(Stdio::null())
        .output()
        .expect("running armctl resume");
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
    )
}

#[test]
fn the_daemon_stops_compliantly_when_the_force_ramp_crosses_the_limit() {
    let instance = unique_instance("wrench");
    let dir = std::env::temp_dir()
        .join("armd-tests")
        .join(format!("{instance}-wrench"));
    let rec_dir = dir.join("recordings");
    std::fs::create_dir_all(&rec_dir).unwrap();
    let plant_cfg = dir.join("plant.toml");
    std::fs::write(
        &plant_cfg,
        "brake_after = 5.0\n[environment]\nwrench_profile = [\n  [0.0, 0, 0, 0, 0, 0, 0],\n  \
         [1.0, 0, 0, 0, 0, 0, 0],\n  [2.0, 0, 0, -60, 0, 0, 0],\n  [6.0, 0, 0, -60, 0, 0, 0],\n  \
         [6.5, 0, 0, 0, 0, 0, 0],\n]\n",
    )
    .unwrap();
    let daemon_cfg = dir.join("armd.toml");
    std::fs::write(
        &daemon_cfg,
        "[loop]\nplant_lost_after = 20\n\n[guard]\nwrench_max = { force = 40.0, moment = 10.0 }\n",
    )
    .unwrap();
    let _plant = spawn_plant(&instance, &["--config", plant_cfg.to_str().unwrap()]);
    let mut daemon = spawn_daemon(
        &instance,
        &[
            "--mode",
            "realtime",
            "--config",
            daemon_cfg.to_str().unwrap(),
            "--record",
            rec_dir.to_str().unwrap(),
        ],
    );

    // The ramp crosses 40 N at 1.67 s of plant time.
    let stopped = wait_status(&instance, Duration::from_secs(30), |s| {
        faults(s).iter().any(|f| f == "wrench_limit")
    })
    .unwrap_or_else(|| {
        panic!(
            "no wrench_limit within 30 s; armd log:\n{}",
            daemon.stderr_text()
        )
    });
    assert_eq!(stopped["state"], "fault_hold", "{stopped}");
    let t_stop = stopped["t"].as_f64().unwrap();
    assert!(
        t_stop > 1.6,
        "stopped at t = {t_stop} s, before the ramp crossed 40 N"
    );

    // Resume while the force is still above 32 N (until 6.2 s): refused, the stop stays.
    let (code, reply_early) = resume(&instance);
    assert_eq!(code, Some(4), "{reply_early}");
    assert!(reply_early.contains("wrench_limit"), "{reply_early}");
    let now = armd_tests::status(&instance).unwrap();
    assert!(faults(&now).iter().any(|f| f == "wrench_limit"), "{now}");
    assert!(
        now["t"].as_f64().unwrap() < 6.2,
        "the resume came too late to test the refusal: {now}"
    );

    // After the ramp is gone (6.5 s): resume releases it.
    wait_status(&instance, Duration::from_secs(30), |s| {
        s["t"].as_f64().is_some_and(|t| t > 6.7)
    })
    .expect("the loop time never passed 6.7 s");
    let (code, reply) = resume(&instance);
    assert_eq!(code, Some(0), "{reply}");
    let released = wait_status(&instance, Duration::from_secs(5), |s| {
        !faults(s).iter().any(|f| f == "wrench_limit")
    })
    .expect("wrench_limit still raised after an accepted resume");
    assert_eq!(released["state"], "running", "{released}");
    std::thread::sleep(Duration::from_millis(300));
    daemon.terminate();
    assert!(daemon.wait_exit(Duration::from_secs(10)).is_some());
    let log = daemon.stderr_text();
    assert!(log.contains("fault raised: wrench_limit"), "{log}");

    // The recording.
    let file = std::fs::read_dir(&rec_dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .find(|p| p.extension().is_some_and(|e| e == "mcap"))
        .expect("no recording");
    let rec = load_recording(&file).unwrap();
    let stop: Vec<&CycleRecord> = rec
        .cycles
        .iter()
        .filter(|r| r.flags & CycleRecord::FLAG_WRENCH_STOP != 0)
        .collect();
    assert!(stop.len() > 100, "{} stop cycles", stop.len());
    let model = puma560();
    let d = JVec::<6>::from(DAMPING);
    let first = stop[0];
    let force =
        |r: &CycleRecord| (r.wrench[0].powi(2) + r.wrench[1].powi(2) + r.wrench[2].powi(2)).sqrt();
    assert!(force(first) > 40.0, "entered at |f| = {}", force(first));
    // The cycle before the stop was under the limit.
    let before = rec
        .cycles
        .iter()
        .rev()
        .find(|r| r.cycle < first.cycle && r.flags & CycleRecord::FLAG_STALE_STATE == 0)
        .unwrap();
    assert!(
        force(before) <= 40.0,
        "|f| = {} before the stop",
        force(before)
    );
    for r in stop
        .iter()
        .filter(|r| r.flags & CycleRecord::FLAG_STALE_STATE == 0)
    {
        let (q, qd) = r.measured::<6>();
        let expected = model.gravity(&q) - d.component_mul(&qd);
        let tau = JVec::<6>::from_column_slice(&r.tau_controller[..6]);
        assert!(
            (tau - expected).amax() < 1e-9,
            "cycle {}: stop torque {tau} is not g(q) - D qd = {expected}",
            r.cycle
        );
        assert_ne!(
            r.flags & CycleRecord::FLAG_FAULT_HOLD,
            0,
            "cycle {}",
            r.cycle
        );
    }
    // Compliant, not rigid: pushed down, the arm yields (joint 2 of the PUMA at qn moves).
    let last = stop[stop.len() - 1];
    let moved = (last.q[1] - first.q[1]).abs() + (last.q[2] - first.q[2]).abs();
    println!(
        "{} stop cycles from cycle {} (|f| = {:.1} N); joints 2, 3 moved {moved:.4} rad; reply to the early resume: {reply_early}",
        stop.len(),
        first.cycle,
        force(first)
    );
    assert!(moved > 0.01, "the arm moved only {moved} rad in the stop");
    // Events.
    let kinds: Vec<(&str, &str)> = rec
        .events
        .iter()
        .map(|e| (e.kind.as_str(), e.detail.as_str()))
        .collect();
    // One stop, one release: stale cycles inside the stop do not end it (regression: the
    // flag was set only on cycles that computed the stop torque, so every stale cycle evented
    // a release and a new stop).
    let stops: Vec<&(&str, &str)> = kinds
        .iter()
        .filter(|(_, d)| d.starts_with("wrench_limit"))
        .collect();
    assert_eq!(stops.len(), 2, "{stops:?}");
    assert!(
        stops[0].0 == "fault" && stops[0].1.starts_with("wrench_limit: compliant stop"),
        "{stops:?}"
    );
    assert!(
        stops[1].0 == "fault_cleared" && stops[1].1.starts_with("wrench_limit: released"),
        "{stops:?}"
    );
    // Every cycle from the first stop cycle to the release is flagged, stale ones included.
    let last_stop = stop[stop.len() - 1].cycle;
    assert_eq!(stop.len() as u64, last_stop - first.cycle + 1);
    // replay --verify re-runs the controllers around the stop bit for bit.
    let verify = Command::new(bin("armctl"))
        .args(["replay"])
        .arg(&file)
        .arg("--verify")
        .stdin(Stdio::null())
        .output()
        .unwrap();
    assert_eq!(
        verify.status.code(),
        Some(0),
        "{}\n{}",
        String::from_utf8_lossy(&verify.stdout),
        String::from_utf8_lossy(&verify.stderr)
    );
}
