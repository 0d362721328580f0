//! Stopped and killed peers with recording on (issue 17 §4), realtime mode: SIGSTOP + SIGCONT
//! of the plant and of the daemon, and SIGKILL of the daemon followed by a restart on the same
//! instance. Assertions are on states, cycle counts, positions and files, never on wall-clock
//! time (waits are hang guards); the figures are printed for `scripts/faults.sh`.

use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

use armd_tests::{
    bin, f64s, faults, figure, fresh_dir, mcap_files, spawn_daemon, spawn_plant, status,
    unique_instance, wait_log, wait_status, Proc,
};
use serde_json::Value;

const GUARD: Duration = Duration::from_secs(20);
/// How long a peer stays stopped: ten times the plant's brake delay and the daemon's
/// plant-lost delay (20 periods each).
const STOPPED: Duration = Duration::from_millis(200);

fn running(s: &Value) -> bool {
    s["state"] == "running" && s["cycles"].as_u64().unwrap_or(0) > 200
}

fn signal(p: &Proc, sig: libc::c_int) {
    // SAFETY: kill(2) on our own child's pid.
    unsafe { libc::kill(p.pid() as libc::pid_t, sig) };
}

fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// `armctl replay FILE --json`: the summary of a recording (finished or not).
fn replay_summary(file: &str) -> Value {
    let out = Command::new(bin("armctl"))
        .args(["replay", file, "--json"])
        .output()
        .expect("armctl replay");
    assert!(
        out.status.success(),
        "armctl replay {file}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("replay summary JSON")
}

/// SIGTERM the (still running) daemon: it exits 0 and its recording is finished and reads
/// without a decode error.
fn stop_and_check_the_recording(daemon: &mut Proc, dir: &Path) {
    assert!(daemon.alive(), "armd died:\n{}", daemon.stderr_text());
    daemon.terminate();
    assert!(daemon.wait_exit(GUARD).expect("armd exit").success());
    let summary = replay_summary(&mcap_files(dir)[0]);
    assert_eq!(summary["files"][0]["finished"], true, "{summary}");
    assert_eq!(summary["files"][0]["decode_errors"], 0, "{summary}");
}

fn start(tag: &str, record: &Path) -> (String, Proc, Proc) {
    let instance = unique_instance(tag);
    let plant = spawn_plant(&instance, &[]);
    let daemon = spawn_daemon(
        &instance,
        &["--mode", "realtime", "--record", record.to_str().unwrap()],
    );
    wait_status(&instance, GUARD, running).expect("daemon never ran with the plant");
    (instance, plant, daemon)
}

#[test]
fn a_stopped_plant_raises_plant_lost_and_is_reanchored_bumplessly_when_continued() {
    let dir = fresh_dir("faults", "plantstop");
    let (instance, plant, mut daemon) = start("pstop", &dir);
    let before = status(&instance).expect("status");
    signal(&plant, libc::SIGSTOP);
    let lost = wait_status(&instance, GUARD, |s| {
        faults(s).iter().any(|f| f == "plant_lost")
    })
    .expect("plant_lost never reported while the plant was stopped");
    std::thread::sleep(STOPPED);
    signal(&plant, libc::SIGCONT);
    let back = wait_status(&instance, GUARD, |s| {
        s["reanchors"].as_u64().unwrap_or(0) >= 1 && faults(s).is_empty() && s["state"] == "running"
    })
    .expect("the continued plant was never re-anchored");
    let mut worst_step = back["torque_step_max"].as_f64().unwrap();
    for _ in 0..10 {
        let s = status(&instance).expect("status");
        worst_step = worst_step.max(s["torque_step_max"].as_f64().unwrap());
        std::thread::sleep(Duration::from_millis(25));
    }
    let after = status(&instance).expect("status");
    let moved = max_abs_diff(&f64s(&before["q"]), &f64s(&after["q"]));
    let lost_after =
        lost["plant_lost_cycle"].as_u64().unwrap() - lost["last_state_cycle"].as_u64().unwrap();
    figure(
        "plant SIGSTOP+SIGCONT",
        &format!(
            "plant_lost {lost_after} cycles after the last sample; re-anchored, largest torque step after {worst_step:.2e} N m, |q change| {moved:.2e} rad"
        ),
    );
    assert!(worst_step < 1.0, "torque jump of {worst_step} N m");
    assert!(moved < 1e-2, "the arm moved {moved} rad");
    stop_and_check_the_recording(&mut daemon, &dir);
}

#[test]
fn a_stopped_daemon_makes_the_plant_brake_and_both_continue_where_they_were() {
    let dir = fresh_dir("faults", "daemonstop");
    let (instance, plant, mut daemon) = start("dstop", &dir);
    let before = status(&instance).expect("status");
    let stopped_at = Instant::now();
    signal(&daemon, libc::SIGSTOP);
    let line = wait_log(&plant, "braking: no command for", GUARD);
    std::thread::sleep(STOPPED);
    signal(&daemon, libc::SIGCONT);
    let stopped_s = stopped_at.elapsed().as_secs_f64();
    let line = line.expect("the plant never braked while the daemon was stopped");
    let released = wait_log(&plant, "brake released", GUARD);
    let resumed = wait_status(&instance, GUARD, |s| {
        s["cycles"].as_u64().unwrap_or(0) > before["cycles"].as_u64().unwrap() + 50
    })
    .expect("the continued daemon's loop did not go on");
    let after = wait_status(&instance, GUARD, |s| {
        s["cycles"].as_u64().unwrap_or(0) > resumed["cycles"].as_u64().unwrap() + 500
    })
    .expect("the continued daemon's loop did not go on");
    // The simulator's brake is viscous (`brake_damping`, 200 N m s/rad): under gravity the arm
    // sags at about |g|/b while braked, so it moves during the stop, by at most
    // |tau_hold|/b * (time stopped), doubled for the wake-up of a loaded machine.
    let sag = max_abs_diff(&f64s(&before["q"]), &f64s(&resumed["q"]));
    let drift_after = max_abs_diff(&f64s(&resumed["q"]), &f64s(&after["q"]));
    let g_max = f64s(&before["tau"])
        .iter()
        .fold(0.0f64, |m, t| m.max(t.abs()));
    let sag_bound = 2.0 * g_max / 200.0 * stopped_s + 1e-3;
    let misses = after["timing"]["deadline_misses"].as_u64().unwrap()
        - before["timing"]["deadline_misses"].as_u64().unwrap();
    figure(
        "daemon SIGSTOP+SIGCONT",
        &format!(
            "plant: \"{}\"; brake released: {}; daemon state after: {}, faults {:?}; deadline misses over the stop {misses}; sag while braked {sag:.2e} rad (bound {sag_bound:.2e}), motion after the return {drift_after:.2e} rad",
            line.split("braking: ").nth(1).unwrap_or(&line),
            released.is_some(),
            after["state"],
            faults(&after)
        ),
    );
    assert!(released.is_some(), "the plant never released the brake");
    assert!(
        sag <= sag_bound,
        "the arm moved {sag} rad while braked (bound {sag_bound})"
    );
    assert!(
        drift_after < 1e-3,
        "the arm moved {drift_after} rad after the daemon came back"
    );
    stop_and_check_the_recording(&mut daemon, &dir);
}

#[test]
fn a_killed_recording_daemon_leaves_a_readable_file_and_restarts_on_the_same_instance() {
    let dir = fresh_dir("faults", "daemonkill");
    let (instance, plant, mut daemon) = start("dkill", &dir);
    std::thread::sleep(Duration::from_millis(500));
    let last = status(&instance).expect("status");
    daemon.kill9();
    let killed_at = Instant::now();
    wait_log(&plant, "braking: no command for", GUARD).expect("the plant never braked");

    let dir2 = fresh_dir("faults", "daemonkill2");
    let mut daemon2 = spawn_daemon(
        &instance,
        &["--mode", "realtime", "--record", dir2.to_str().unwrap()],
    );
    let s = wait_status(&instance, GUARD, running).expect("the restarted daemon never ran");
    let restart_ms = killed_at.elapsed().as_secs_f64() * 1e3;
    wait_log(&plant, "brake released", GUARD).expect("the plant never released the brake");
    assert!(faults(&s).is_empty(), "{s}");

    // The killed daemon's file: never finished, every complete chunk readable.
    let files = mcap_files(&dir);
    assert_eq!(files.len(), 1, "{files:?}");
    let summary = replay_summary(&files[0]);
    let f = &summary["files"][0];
    assert_eq!(f["finished"], false, "{summary}");
    assert_eq!(f["decode_errors"], 0, "{summary}");
    let recorded = summary["last_cycle"].as_u64().unwrap();
    let ran = last["cycles"].as_u64().unwrap();
    assert!(recorded > 0, "{summary}");
    figure(
        "daemon SIGKILL (recording) + restart",
        &format!(
            "killed file readable unfinished: last recorded cycle {recorded}, the status saw cycle {ran} shortly before the kill; new daemon on the same instance running {restart_ms:.0} ms after the kill (wall clock, with start-up)"
        ),
    );
    daemon2.terminate();
    assert!(daemon2.wait_exit(GUARD).expect("armd exit").success());
    let summary2 = replay_summary(&mcap_files(&dir2)[0]);
    assert_eq!(summary2["files"][0]["finished"], true, "{summary2}");
}
