//! Trajectories under the default controller, as processes (issue 9 §6): with `hold` active a
//! 0.3 rad joint move runs on the tracking controller (`joint`) and ends `succeeded`; the
//! recording carries both switches and `armctl replay --verify` re-runs it bit-exactly.
//! And the deadline-miss count of a realtime run is the same in the daemon and in
//! `replay --summary` (issue 9 §9). Waits are hang guards.

use std::path::{Path, PathBuf};
use std::time::Duration;

use armd_tests::{
    armctl_json, f64s, fresh_dir, mcap_files, spawn_daemon, spawn_plant, unique_instance,
    wait_status,
};
use serde_json::Value;

const GUARD: Duration = Duration::from_secs(60);

fn temp_dir(tag: &str) -> PathBuf {
    fresh_dir("tracking", tag)
}

/// CSV of a rest-to-rest move of joint 1 by `delta` rad over `seconds`, from `q`.
fn move_csv(path: &Path, q: &[f64], delta: f64, seconds: f64) {
    let rows = 201;
    let mut text = String::from("t,q1,q2,q3,q4,q5,q6\n");
    for i in 0..rows {
        let t = seconds * i as f64 / (rows - 1) as f64;
        let s = 0.5 * (1.0 - (std::f64::consts::PI * t / seconds).cos());
        let mut p = q.to_vec();
        p[0] += delta * s;
        let cols: Vec<String> = p.iter().map(|v| v.to_string()).collect();
        text.push_str(&format!("{t},{}\n", cols.join(",")));
    }
    std::fs::write(path, text).unwrap();
}

#[test]
fn regression_hold_default_controller_finishes_a_0_3_rad_move_and_the_recording_verifies() {
    let instance = unique_instance("track");
    let dir = temp_dir("track");
    let plant_cfg = dir.join("plant.toml");
    std::fs::write(&plant_cfg, "brake_after = 5.0\n").unwrap();
    let armd_cfg = dir.join("armd.toml");
    std::fs::write(&armd_cfg, "[loop]\nfast_sample_timeout = 5.0\n").unwrap();
    let rec = dir.join("rec");
    let _plant = spawn_plant(&instance, &["--config", plant_cfg.to_str().unwrap()]);
    // No --controller: the default, hold.
    let mut daemon = spawn_daemon(
        &instance,
        &[
            "--mode",
            "fast",
            "--config",
            armd_cfg.to_str().unwrap(),
            "--record",
            rec.to_str().unwrap(),
        ],
    );
    let s = wait_status(&instance, GUARD, |s| s["state"] == "running")
        .unwrap_or_else(|| panic!("daemon not running: {}", daemon.stderr_text()));
    assert_eq!(s["controller"], "hold", "{s}");
    let q = f64s(&s["q"]);
    let file = dir.join("move.csv");
    move_csv(&file, &q, 0.3, 2.0);
    let (code, out, all) = armctl_json(&[
        "--instance",
        &instance,
        "send",
        file.to_str().unwrap(),
        "--wait",
        "--json",
    ]);
    assert_eq!(code, 0, "{all}");
    assert_eq!(out[1]["state"], "succeeded", "{all}");
    // Back on hold, at the goal within the goal tolerance.
    let s = wait_status(&instance, GUARD, |s| s["controller"] == "hold")
        .expect("the loop did not switch back to hold");
    let end = f64s(&s["q"]);
    println!(
        "0.3 rad move under hold: ended {:.2e} rad from the goal",
        (end[0] - q[0] - 0.3).abs()
    );
    assert!((end[0] - (q[0] + 0.3)).abs() < 0.02, "ended at {end:?}");
    daemon.terminate();
    let exit = daemon.wait_exit(GUARD).expect("armd did not exit");
    assert!(exit.success(), "{}", daemon.stderr_text());

    let files = mcap_files(&rec);
    assert!(!files.is_empty());
    let mut args = vec!["replay", "--summary", "--json"];
    args.extend(files.iter().map(String::as_str));
    let (code, out, all) = armctl_json(&args);
    assert_eq!(code, 0, "{all}");
    let switches: Vec<(String, String)> = out[0]["switches"]
        .as_array()
        .unwrap()
        .iter()
        .map(|w| (w["from"].to_string(), w["to"].to_string()))
        .collect();
    assert_eq!(
        switches,
        [
            ("\"hold\"".to_string(), "\"joint\"".to_string()),
            ("\"joint\"".to_string(), "\"hold\"".to_string())
        ],
        "{all}"
    );
    let mut args = vec!["replay", "--verify", "--json"];
    args.extend(files.iter().map(String::as_str));
    let (code, out, all) = armctl_json(&args);
    assert_eq!(code, 0, "{all}");
    assert_eq!(out[0]["ok"], true, "{all}");
    println!(
        "replay --verify: {} cycles re-run, {} stale",
        out[0]["checked_cycles"], out[0]["stale_cycles_skipped"]
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn regression_deadline_misses_read_the_same_in_the_daemon_and_in_replay_summary() {
    // A realtime run at a 0.5 ms period (2 kHz), where this VM misses deadlines now and then;
    // the test asserts equality of the two counts, whatever they are.
    let instance = unique_instance("misses");
    let dir = temp_dir("misses");
    let plant_cfg = dir.join("plant.toml");
    std::fs::write(&plant_cfg, "period = 0.0005\nbrake_after = 5.0\n").unwrap();
    let armd_cfg = dir.join("armd.toml");
    std::fs::write(
        &armd_cfg,
        "[loop]\nperiod = 0.0005\nplant_lost_after = 50\n",
    )
    .unwrap();
    let rec = dir.join("rec");
    let _plant = spawn_plant(&instance, &["--config", plant_cfg.to_str().unwrap()]);
    let mut daemon = spawn_daemon(
        &instance,
        &[
            "--mode",
            "realtime",
            "--config",
            armd_cfg.to_str().unwrap(),
            "--record",
            rec.to_str().unwrap(),
            "--duration",
            "3",
            "--summary",
        ],
    );
    let exit = daemon.wait_exit(GUARD).expect("armd did not finish");
    assert!(exit.success(), "{}", daemon.stderr_text());
    let summary: Value =
        serde_json::from_str(daemon.stdout_text().lines().last().unwrap()).expect("summary JSON");
    let files = mcap_files(&rec);
    let mut args = vec!["replay", "--summary", "--json"];
    args.extend(files.iter().map(String::as_str));
    let (code, out, all) = armctl_json(&args);
    assert_eq!(code, 0, "{all}");
    let replayed = &out[0];
    println!(
        "realtime 3 s at 2 kHz: {} deadline misses in the daemon, {} in replay --summary ({} cycles)",
        summary["deadline_misses"], replayed["deadline_misses"], replayed["cycles"]
    );
    // The recording holds every cycle the daemon ran.
    assert_eq!(replayed["cycles"], summary["cycles"], "{all}");
    assert_eq!(replayed["drops"]["missing_cycles"], 0, "{all}");
    assert_eq!(
        replayed["deadline_misses"], summary["deadline_misses"],
        "{all}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
