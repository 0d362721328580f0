//! Peer loss as processes, realtime mode: SIGKILL of the plant, a new plant, SIGKILL of the
//! daemon. Assertions are on cycle counts and states, never on wall-clock time (the waits
//! are hang guards).

use std::time::Duration;

use armd_tests::{
    f64s, faults, figure, spawn_daemon, spawn_plant, status, unique_instance, wait_log, wait_status,
};

const GUARD: Duration = Duration::from_secs(20);

fn running(s: &serde_json::Value) -> bool {
    s["state"] == "running" && s["cycles"].as_u64().unwrap_or(0) > 200
}

#[test]
fn plant_sigkill_raises_plant_lost_then_a_new_plant_is_reanchored_without_a_torque_jump() {
    let instance = unique_instance("loss");
    let mut plant = spawn_plant(&instance, &[]);
    let mut daemon = spawn_daemon(&instance, &["--mode", "realtime"]);
    let before = wait_status(&instance, GUARD, running).expect("daemon never ran with the plant");
    assert!(faults(&before).is_empty(), "{before}");
    let tau_before = f64s(&before["tau"]);

    plant.kill9();
    let lost = wait_status(&instance, GUARD, |s| {
        faults(s).iter().any(|f| f == "plant_lost")
    })
    .expect("plant_lost never reported");
    let last = lost["last_state_cycle"].as_u64().unwrap();
    let at = lost["plant_lost_cycle"].as_u64().unwrap();
    figure(
        "plant SIGKILL",
        &format!(
            "plant_lost raised {} cycles after the last sample",
            at - last
        ),
    );
    assert!(
        // The default loop.plant_lost_after is 20 cycles; a few more for the status's sampling.
        at > last && at - last <= 25,
        "plant_lost after {} cycles (last sample at cycle {last}, fault at {at})",
        at - last
    );
    assert_eq!(lost["state"], "fault_hold");
    // The daemon keeps cycling without a plant.
    let later = wait_status(&instance, GUARD, |s| {
        s["cycles"].as_u64().unwrap() > lost["cycles"].as_u64().unwrap() + 100
    })
    .expect("loop stopped");
    assert!(daemon.alive());
    assert!(faults(&later).iter().any(|f| f == "plant_lost"));

    // A new plant at the position where the old one was lost.
    let q: Vec<String> = f64s(&lost["q"]).iter().map(|v| format!("{v}")).collect();
    let q_arg = q.join(",");
    let _plant2 = spawn_plant(&instance, &["--q0", &q_arg]);
    let back = wait_status(&instance, GUARD, |s| {
        // >= 1: on a loaded machine the normal-priority plant can be late five times in a row
        // and be "lost" and re-anchored again; every re-anchor must be bumpless.
        s["reanchors"].as_u64().unwrap_or(0) >= 1 && faults(s).is_empty() && s["state"] == "running"
    })
    .expect("never re-anchored");
    assert!(daemon.alive());
    // No torque jump: every per-cycle torque change in the status windows after the return is
    // small, and the hold torque matches the one before the loss (same pose, gravity).
    let mut worst_step = back["torque_step_max"].as_f64().unwrap();
    for _ in 0..10 {
        let s = status(&instance).expect("status");
        worst_step = worst_step.max(s["torque_step_max"].as_f64().unwrap());
        std::thread::sleep(Duration::from_millis(25));
    }
    let after = status(&instance).unwrap();
    let tau_after = f64s(&after["tau"]);
    let diff = tau_before
        .iter()
        .zip(&tau_after)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    figure(
        "plant restart (re-anchor)",
        &format!("largest per-cycle torque step after re-anchoring {worst_step:.3e} N m, |tau_after - tau_before| {diff:.3e} N m"),
    );
    assert!(
        worst_step < 1.0,
        "torque jump of {worst_step} N m after re-anchoring"
    );
    assert!(
        diff < 1.0,
        "hold torque changed by {diff} N m: {tau_before:?} -> {tau_after:?}"
    );
    assert_eq!(
        after["timing"]["rate_limited_cycles"], 0,
        "the guard had to rate-limit: {after}"
    );
}

#[test]
fn daemon_sigkill_makes_the_plant_brake() {
    let instance = unique_instance("brake");
    let mut plant = spawn_plant(&instance, &[]);
    let mut daemon = spawn_daemon(&instance, &["--mode", "realtime"]);
    wait_status(&instance, GUARD, running).expect("daemon never ran with the plant");
    daemon.kill9();
    let line = wait_log(&plant, "braking: no command for", GUARD).expect("the plant never braked");
    // "braking: no command for 20 periods (20.0 ms), last command seq N"
    let periods: u32 = line
        .split("no command for ")
        .nth(1)
        .and_then(|r| r.split_whitespace().next())
        .and_then(|n| n.parse().ok())
        .expect("period count in the log line");
    figure(
        "plant brake after daemon SIGKILL",
        line.split("braking: ").nth(1).unwrap_or(&line),
    );
    assert!(
        periods <= 25,
        "braked after {periods} periods (> 25 ms at 1 kHz)"
    );
    assert!(plant.alive(), "the plant must keep running while braking");

    // A new daemon takes over; the plant releases the brake.
    let _daemon2 = spawn_daemon(&instance, &["--mode", "realtime"]);
    wait_status(&instance, GUARD, running).expect("a restarted daemon never ran");
    wait_log(&plant, "brake released", GUARD).expect("the plant never released the brake");
}

#[test]
fn sigterm_holds_and_exits_zero() {
    let instance = unique_instance("term");
    let _plant = spawn_plant(&instance, &[]);
    let mut daemon = spawn_daemon(&instance, &["--mode", "realtime"]);
    wait_status(&instance, GUARD, running).expect("daemon never ran");
    daemon.terminate();
    let status = daemon
        .wait_exit(GUARD)
        .expect("armd did not exit after SIGTERM");
    assert!(status.success(), "exit status {status}");
    assert!(daemon
        .stderr_text()
        .contains("termination requested: holding and stopping"));
}

#[test]
fn a_second_daemon_on_the_same_instance_refuses_to_start() {
    let instance = unique_instance("twice");
    let _plant = spawn_plant(&instance, &[]);
    let mut first = spawn_daemon(&instance, &["--mode", "realtime"]);
    wait_status(&instance, GUARD, running).expect("first daemon never ran");
    let mut second = spawn_daemon(&instance, &["--mode", "realtime"]);
    let status = second
        .wait_exit(GUARD)
        .expect("the second daemon did not exit");
    assert_eq!(status.code(), Some(1));
    let err = second.stderr_text();
    assert!(
        err.contains(&format!(
            "armd: another armd is already running as instance \"{instance}\" (pid {})",
            first.pid()
        )),
        "{err}"
    );
    assert!(first.alive());
    let s = wait_status(&instance, GUARD, running).expect("first daemon stopped running");
    assert!(faults(&s).is_empty(), "{s}");
}
