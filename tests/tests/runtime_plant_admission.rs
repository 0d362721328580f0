//! Which plant a daemon controls, as processes: a second plant on a running instance refuses
//! to start (issue 9 §2), and a plant and a daemon for different robots refuse each other with
//! both robots named, whichever comes second (issue 9 §9). Waits are hang guards.

use std::time::Duration;

use armd_tests::{f64s, faults, spawn_daemon, spawn_plant, unique_instance, wait_status};

const GUARD: Duration = Duration::from_secs(30);

fn running(s: &serde_json::Value) -> bool {
    s["state"] == "running" && s["cycles"].as_u64().unwrap_or(0) > 200
}

/// The lines of `text` that are not tracing's info lines (what a user sees as the error).
fn error_lines(text: &str) -> Vec<&str> {
    text.lines().filter(|l| !l.contains(" INFO ")).collect()
}

#[test]
fn regression_a_second_plant_with_another_start_pose_refuses_to_start() {
    let instance = unique_instance("plant2");
    let first = spawn_plant(&instance, &["--q0", "0.3,0.5,-2.6,0.4,0.7,-0.5"]);
    let mut daemon = spawn_daemon(&instance, &["--mode", "realtime"]);
    let before = wait_status(&instance, GUARD, running).expect("daemon never ran");
    // The second plant: another start pose, 0.5 rad away on joint 1.
    let mut second = spawn_plant(&instance, &["--q0", "0.8,0.5,-2.6,0.4,0.7,-0.5"]);
    let status = second
        .wait_exit(GUARD)
        .expect("the second plant did not exit");
    assert_eq!(status.code(), Some(1), "{}", second.stderr_text());
    let err = second.stderr_text();
    assert_eq!(
        error_lines(&err),
        [format!(
            "armd-plant: another armd-plant is already running as instance \"{instance}\" (pid {})",
            first.pid()
        )],
        "{err}"
    );
    // The loop never saw it: still running on the first plant, no fault, pose held.
    let after = wait_status(&instance, GUARD, |s| {
        running(s) && s["cycles"].as_u64() > Some(before["cycles"].as_u64().unwrap() + 500)
    })
    .expect("daemon stopped running");
    assert!(faults(&after).is_empty(), "{after}");
    let (q0, q1) = (f64s(&before["q"]), f64s(&after["q"]));
    let moved = q0
        .iter()
        .zip(&q1)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    armd_tests::figure(
        "a second plant",
        &format!("refused with one line naming the first (pid); the loop never saw it: no fault, |q change| {moved:.1e} rad over 500 cycles"),
    );
    assert!(
        moved < 1e-3,
        "the arm moved {moved} rad: {before} -> {after}"
    );
    assert!(daemon.alive());
}

#[test]
fn a_daemon_for_another_robot_than_the_plant_refuses_naming_both() {
    let instance = unique_instance("robotd");
    let mut plant = spawn_plant(&instance, &["--robot", "elbow2"]);
    // The plant comes first and creates the services for elbow2.
    std::thread::sleep(Duration::from_millis(300));
    let mut daemon = spawn_daemon(&instance, &["--mode", "realtime", "--robot", "puma560"]);
    let status = daemon.wait_exit(GUARD).expect("armd did not exit");
    assert_eq!(status.code(), Some(1), "{}", daemon.stderr_text());
    let err = daemon.stderr_text();
    assert!(
        err.lines().any(|l| l
            == format!(
                "armd: instance \"{instance}\" is running robot \"elbow2\" (2 joints) but this \
                 armd controls \"puma560\" (6 joints): start armd and armd-plant with the same \
                 --robot"
            )),
        "{err}"
    );
    assert!(plant.alive(), "the plant must keep running");
}

#[test]
fn a_plant_for_another_robot_than_the_daemon_refuses_naming_both() {
    let instance = unique_instance("robotp");
    let _plant = spawn_plant(&instance, &[]);
    let mut daemon = spawn_daemon(&instance, &["--mode", "realtime"]);
    wait_status(&instance, GUARD, running).expect("daemon never ran");
    // The plant restarted with the wrong robot: the daemon's services name puma560.
    let mut wrong = spawn_plant(&instance, &["--robot", "elbow2"]);
    let status = wrong.wait_exit(GUARD).expect("the plant did not exit");
    assert_eq!(status.code(), Some(1), "{}", wrong.stderr_text());
    let err = wrong.stderr_text();
    // It is also the second plant of the instance; the live-node check answers first.
    assert!(
        err.contains("another armd-plant is already running"),
        "{err}"
    );
    drop(wrong);

    // Without the first plant: the services still belong to the daemon's puma560.
    let instance = unique_instance("robotp2");
    let mut daemon2 = spawn_daemon(&instance, &["--mode", "realtime"]);
    // Wait until the loop has opened the plant link's services: its first status (the robot
    // named) comes after that. A fixed 300 ms was too short on a loaded machine: the wrong
    // plant then created the services itself and ran on.
    wait_status(&instance, GUARD, |s| s["robot"] == "puma560").expect("daemon never started");
    let mut wrong = spawn_plant(&instance, &["--robot", "elbow2"]);
    let status = wrong.wait_exit(GUARD).expect("the plant did not exit");
    assert_eq!(status.code(), Some(1), "{}", wrong.stderr_text());
    let err = wrong.stderr_text();
    assert_eq!(
        error_lines(&err),
        [format!(
            "armd-plant: instance \"{instance}\" is running robot \"puma560\" (6 joints) but this \
             armd-plant simulates \"elbow2\" (2 joints): start armd and armd-plant with the same \
             --robot"
        )],
        "{err}"
    );
    assert!(daemon.alive() && daemon2.alive());
    armd_tests::figure(
        "a wrong-robot plant",
        "refused with one line naming both robots and joint counts; both daemons kept running",
    );
}
