//! Recording as processes: `armd --record DIR` in fast mode then `armctl replay --summary` and
//! `--verify`; SIGKILL of a recording realtime daemon, then replay of what survived.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;

use armctl::recording::load_recording;
use armd_tests::{bin, run_fast, spawn_daemon, spawn_plant, unique_instance, wait_status};
use serde_json::Value;

const Q0_ARG: &str = "0.3,0.5,-2.6,0.4,0.7,-0.5";

fn temp_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("armd-record-e2e-{}-{tag}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn mcap_files(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .map(|rd| {
            rd.filter_map(|e| e.ok())
                .map(|e| e.path())
                .filter(|p| p.extension().is_some_and(|x| x == "mcap"))
                .map(|p| p.to_string_lossy().into_owned())
                .collect()
        })
        .unwrap_or_default();
    v.sort();
    v
}

fn replay(args: &[&str], files: &[String]) -> (i32, Value, String) {
    let out = Command::new(bin("armctl"))
        .arg("replay")
        .args(args)
        .args(files)
        .output()
        .expect("running armctl");
    let stdout = String::from_utf8_lossy(&out.stdout).to_string();
    let all = format!("{stdout}\n{}", String::from_utf8_lossy(&out.stderr));
    let json = serde_json::from_str(stdout.lines().next().unwrap_or("")).unwrap_or(Value::Null);
    (out.status.code().unwrap_or(-1), json, all)
}

fn unix_now_ns() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap()
        .as_nanos() as u64
}

#[test]
fn fast_mode_recording_has_every_cycle_and_verifies_bit_exactly() {
    let dir = temp_dir("fast");
    let d = dir.to_string_lossy().into_owned();
    let before_unix_ns = unix_now_ns();
    // A push on the end effector that the controller's model does not know: the arm moves.
    let s = run_fast(
        "recfast",
        2.0,
        "[environment]\nwrench = [20.0, -10.0, 5.0, 0.0, 0.5, 0.0]",
        &["--q0", Q0_ARG],
        &["--controller", "joint", "--record", d.as_str()],
    );
    let cycles = s["cycles"].as_u64().unwrap();
    let files = mcap_files(&dir);
    assert_eq!(files.len(), 1, "{files:?}");

    let (code, sum, all) = replay(&["--summary", "--json"], &files);
    assert_eq!(code, 0, "{all}");
    assert_eq!(sum["cycles"].as_u64(), Some(cycles), "{all}");
    assert_eq!(sum["first_cycle"], 0, "{all}");
    assert_eq!(sum["drops"]["missing_cycles"], 0, "{all}");
    assert_eq!(sum["drops"]["recorder_drops_reported"], 0, "{all}");
    assert_eq!(sum["timing_mode"], "fast", "{all}");
    assert_eq!(sum["files"][0]["finished"], true, "{all}");

    // Stamps on the system clock: the daemon's simulated time 0 is put at the Unix time of
    // its first cycle, inside this run; every message is stamped epoch + loop time.
    let rec = load_recording(Path::new(&files[0])).unwrap();
    let epoch = rec.metadata.unwrap().loop_epoch_unix_ns.expect("an epoch");
    assert!(
        (before_unix_ns..=unix_now_ns()).contains(&epoch),
        "{epoch} {before_unix_ns}"
    );
    let bytes = std::fs::read(&files[0]).unwrap();
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    let stats = summary.stats.unwrap();
    assert_eq!(stats.message_start_time, epoch, "cycle 0 at loop time 0");
    assert_eq!(
        stats.message_end_time,
        epoch + rec.cycles.last().unwrap().t_ns,
        "the last cycle (or the final status/event at its time)"
    );
    // The daemon's file carries the viewer topics (docs/recording.md): the URDF and the static
    // frames once, /tf every 10th cycle (100 Hz at 1 kHz) - and still verifies below.
    let per_topic = |topic: &str| {
        let id = summary
            .channels
            .values()
            .find(|c| c.topic == topic)
            .unwrap_or_else(|| panic!("no {topic} channel"))
            .id;
        stats.channel_message_counts.get(&id).copied().unwrap_or(0)
    };
    assert_eq!(per_topic("/robot_description"), 1);
    assert_eq!(per_topic("/tf_static"), 1);
    assert_eq!(per_topic("/tf"), cycles.div_ceil(10));

    let (code, v, all) = replay(&["--verify", "--json"], &files);
    assert_eq!(code, 0, "{all}");
    assert_eq!(v["ok"], true, "{all}");
    let checked = v["checked_cycles"].as_u64().unwrap();
    let stale = v["stale_cycles_skipped"].as_u64().unwrap();
    assert_eq!(checked + stale, cycles, "{all}");
    assert!(checked > cycles / 2, "{all}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn fast_mode_hybrid_recording_verifies_bit_exactly_and_carries_goal_and_reset_flag() {
    let dir = temp_dir("hybrid");
    let d = dir.to_string_lossy().into_owned();
    // The hybrid controller holds against an unmodelled push on the end effector. (Idle, the
    // daemon's reference is the joint hold; task-space trajectories through the daemon's
    // loop are verified in client/tests/record_verify.rs.)
    let s = run_fast(
        "rechybrid",
        2.0,
        "[environment]\nwrench = [20.0, -10.0, 5.0, 0.0, 0.5, 0.0]",
        &["--q0", Q0_ARG],
        &["--controller", "hybrid", "--record", d.as_str()],
    );
    let cycles = s["cycles"].as_u64().unwrap();
    let files = mcap_files(&dir);
    assert_eq!(files.len(), 1, "{files:?}");

    let (code, v, all) = replay(&["--verify", "--json"], &files);
    assert_eq!(code, 0, "{all}");
    assert_eq!(v["ok"], true, "{all}");
    let checked = v["checked_cycles"].as_u64().unwrap();
    let stale = v["stale_cycles_skipped"].as_u64().unwrap();
    assert_eq!(checked + stale, cycles, "{all}");
    assert!(checked > cycles / 2, "{all}");

    // The recorded goal (the hold point: a joint goal) and the reset flag of the first cycle
    // (bit 5), where the loop reset the controller at the plant's first sample.
    let csv_dir = dir.join("csv");
    let (code, _, all) = replay(&["--export", "csv", csv_dir.to_str().unwrap()], &files);
    assert_eq!(code, 0, "{all}");
    let csv = std::fs::read_to_string(csv_dir.join("cycles.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (flags, q_des1, goal_q1, twist1, goal_kind) = (
        col("flags"),
        col("q_des1"),
        col("goal_q1"),
        col("task_twist_des1"),
        col("goal_kind"),
    );
    let first: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(first[0], "0", "{first:?}");
    assert_ne!(
        first[flags].parse::<u32>().unwrap() & (1 << 5),
        0,
        "{first:?}"
    );
    let row: Vec<&str> = lines.nth(100).unwrap().split(',').collect();
    assert_eq!(row[flags].parse::<u32>().unwrap() & (1 << 5), 0, "{row:?}");
    assert_eq!(row[goal_kind], "1", "{row:?}");
    assert_eq!(row[goal_q1], row[q_des1], "{row:?}");
    assert_eq!(row[twist1], "NaN", "{row:?}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn sigkill_mid_recording_leaves_a_readable_file_up_to_the_last_chunk() {
    let dir = temp_dir("kill");
    let d = dir.to_string_lossy().into_owned();
    let instance = unique_instance("reckill");
    let _plant = spawn_plant(&instance, &["--q0", Q0_ARG]);
    let mut daemon = spawn_daemon(&instance, &["--controller", "hold", "--record", d.as_str()]);
    let s = wait_status(&instance, Duration::from_secs(60), |s| {
        s["cycles"].as_u64().unwrap_or(0) > 2500
    });
    assert!(
        s.is_some(),
        "the daemon did not run 2500 cycles: {}",
        daemon.stderr_text()
    );
    daemon.kill9();
    let files = mcap_files(&dir);
    assert_eq!(files.len(), 1, "{files:?}");

    let (code, sum, all) = replay(&["--summary", "--json"], &files);
    assert_eq!(
        code, 0,
        "a truncated file is a warning, not an error: {all}"
    );
    assert_eq!(sum["files"][0]["finished"], false, "{all}");
    assert!(
        sum["files"][0]["warning"]
            .as_str()
            .unwrap_or("")
            .contains("last complete chunk"),
        "{all}"
    );
    assert!(all.contains("armctl: warning: "), "{all}");
    // Chunks close every 500 ms: of > 2.5 s recorded at most about one chunk interval is lost.
    let cycles = sum["cycles"].as_u64().unwrap();
    assert!(cycles >= 1500, "only {cycles} cycles survived: {all}");
    assert_eq!(sum["first_cycle"], 0, "{all}");
    assert_eq!(
        sum["last_cycle"].as_u64(),
        Some(cycles - 1),
        "cycles contiguous: {all}"
    );
    assert_eq!(sum["drops"]["missing_cycles"], 0, "{all}");
    std::fs::remove_dir_all(&dir).unwrap();
}
