//! Realtime equals fast (issue 11 §4): a realtime run against a stepped plant in which no
//! deadline was missed and every cycle had exactly one fresh joint state computes exactly what
//! a fast run computes: the same state digest (FNV-1a over the bits of every joint state the
//! loop used) and the same cycle count. Its recording re-verifies bit-exactly
//! (`armctl replay --verify`).
//!
//! A realtime run's timing is the machine's: a run with a late sample or a missed deadline is
//! not expected to match and is retried (up to 6 runs); if none is clean the digest comparison
//! is skipped with the figures printed (the verify is asserted for every run).

use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::time::Duration;

use armd_tests::{
    bin, fresh_dir, mcap_files, run_fast, spawn_daemon, spawn_plant, unique_instance,
};
use serde_json::Value;

/// An end-effector push the controller's model does not know: the arm deflects and the
/// controller works, so the digest covers non-trivial states.
const PUSH: &str = "[environment]\nwrench = [20.0, -10.0, 5.0, 0.0, 1.0, 0.0]";
const DURATION: &str = "0.5";

fn temp_dir(tag: &str) -> PathBuf {
    fresh_dir("rtfast", tag)
}

/// One realtime run with recording: (summary, recording files).
fn realtime_run(attempt: u32) -> (Value, Vec<String>) {
    let instance = unique_instance("rtfast");
    let dir = temp_dir(&format!("rt{attempt}"));
    let plant_cfg = dir.join("plant.toml");
    // As in `run_fast`: the brake must not engage on a stall (such a run is not clean anyway).
    std::fs::write(&plant_cfg, format!("brake_after = 5.0\n{PUSH}\n")).unwrap();
    let rec = dir.join("rec");
    let _plant = spawn_plant(&instance, &["--config", plant_cfg.to_str().unwrap()]);
    let mut daemon = spawn_daemon(
        &instance,
        &[
            "--mode",
            "realtime",
            "--controller",
            "joint",
            "--duration",
            DURATION,
            "--summary",
            "--record",
            rec.to_str().unwrap(),
        ],
    );
    let status = daemon
        .wait_exit(Duration::from_secs(60))
        .expect("realtime run did not finish (hang guard)");
    assert!(status.success(), "armd failed: {}", daemon.stderr_text());
    let out = daemon.stdout_text();
    let summary: Value = serde_json::from_str(out.lines().last().expect("summary")).unwrap();
    (summary, mcap_files(&rec))
}

#[test]
fn a_realtime_run_without_late_samples_computes_what_a_fast_run_computes() {
    let fast = run_fast(
        "rtfast-f",
        DURATION.parse().unwrap(),
        PUSH,
        &[],
        &["--controller", "joint"],
    );
    let mut clean = None;
    for attempt in 0..6 {
        let (rt, files) = realtime_run(attempt);
        assert_eq!(files.len(), 1, "one recording: {files:?}");
        let out = Command::new(bin("armctl"))
            .args(["replay", "--verify", &files[0]])
            .stdin(Stdio::null())
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "replay --verify of the realtime run: {}{}",
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        );
        let late = rt["deadline_misses"].as_u64().unwrap()
            + rt["missing_samples"].as_u64().unwrap()
            + rt["skipped_samples"].as_u64().unwrap();
        println!(
            "realtime run {attempt}: {} cycles, digest {}, deadline misses {}, missing {}, skipped {} \
             (fast: {} cycles, digest {})",
            rt["cycles"], rt["state_digest"], rt["deadline_misses"], rt["missing_samples"],
            rt["skipped_samples"], fast["cycles"], fast["state_digest"]
        );
        if late == 0 {
            clean = Some(rt);
            break;
        }
    }
    let Some(rt) = clean else {
        eprintln!("skipped the digest comparison: no realtime run without a late sample in 6 (busy machine)");
        return;
    };
    assert_eq!(rt["cycles"], fast["cycles"]);
    assert_eq!(rt["state_digest"], fast["state_digest"]);
    assert_eq!(rt["q_bits"], fast["q_bits"]);
}
