//! Issue 13 §1: run-time obstacles. `armd --robot hyriso --controller hyriso-adaptive` in fast
//! mode on `armd-plant --robot hyriso`, recording: `armctl obstacles set` replaces the
//! obstacles the HyRiSo law avoids (the status shows the count, the law's own
//! `min_obstacle_distance_m` diagnostic becomes finite), bad sets are refused with the
//! obstacle and field named, a controller without an obstacle subtask refuses them,
//! `armctl obstacles clear` removes them; the recording has one `obstacles_set` event per
//! change and re-verifies bit-exactly (`armctl replay --verify` applies the events at their
//! cycles).

use std::process::{Command, Stdio};
use std::time::Duration;

use armd_tests::{
    armctl_json, bin, fresh_dir, mcap_files, spawn_daemon, spawn_plant, unique_instance,
    wait_status,
};
use serde_json::Value;

const Q0: &str = "-0.2966,0.4820,0.5247,0.6474,0.5419,0.5335";
const WAIT: Duration = Duration::from_secs(60);

fn obstacles(instance: &str, args: &[&str]) -> (i32, Value, String) {
    let mut all = vec!["--instance", instance, "--json", "obstacles"];
    all.extend(args);
    let (code, json, text) = armctl_json(&all);
    (code, json.into_iter().next().unwrap_or(Value::Null), text)
}

/// Waits until the status shows `n` obstacles and then `cycles` more cycles; the cycle count
/// it reached.
fn wait_obstacles(instance: &str, n: u64, cycles: u64) -> u64 {
    let s = wait_status(instance, WAIT, |s| s["obstacles"] == n)
        .unwrap_or_else(|| panic!("the status never showed {n} obstacles"));
    let at = s["cycles"].as_u64().unwrap();
    let s = wait_status(instance, WAIT, |s| {
        s["cycles"].as_u64().unwrap_or(0) >= at + cycles
    })
    .expect("the loop stopped");
    assert_eq!(s["obstacles"], n, "{s}");
    s["cycles"].as_u64().unwrap()
}

#[test]
fn obstacles_are_set_refused_and_cleared_at_run_time_and_the_recording_replays_bit_exactly() {
    let instance = unique_instance("hyrisoobst");
    let dir = fresh_dir("hyriso-obstacles", "rec");
    let plant_cfg = dir.join("plant.toml");
    // hyriso's hold damping for the plant's brake (the default diverges it; docs/runtime.md).
    std::fs::write(&plant_cfg, "brake_after = 5.0\nbrake_damping = [0.014]\n").unwrap();
    let armd_cfg = dir.join("armd.toml");
    std::fs::write(&armd_cfg, "[loop]\nfast_sample_timeout = 5.0\n").unwrap();
    let rec = dir.join("rec");
    let _plant = spawn_plant(
        &instance,
        &[
            "--robot",
            "hyriso",
            "--config",
            plant_cfg.to_str().unwrap(),
            &format!("--q0={Q0}"),
        ],
    );
    let mut daemon = spawn_daemon(
        &instance,
        &[
            "--robot",
            "hyriso",
            "--mode",
            "fast",
            "--controller",
            "hyriso-adaptive",
            "--config",
            armd_cfg.to_str().unwrap(),
            "--record",
            rec.to_str().unwrap(),
        ],
    );
    // None configured.
    let s = wait_status(&instance, WAIT, |s| s["state"] == "running").expect("never running");
    assert_eq!(s["obstacles"], 0, "{s}");
    let law = s["controller_index"].to_string();

    // Two obstacles (the first near the body at q0, so that the subtask acts).
    let (code, reply, text) = obstacles(
        &instance,
        &["set", "0.5,0.2,0.3,0.01", "--", "-0.1,0.45,0.1,0.02"],
    );
    assert_eq!(code, 0, "{text}");
    assert_eq!(reply["accepted"], true, "{reply}");
    assert_eq!(
        reply["message"],
        "2 obstacles set (of at most 8): (0.5, 0.2) m, R = 0.3 m, r = 0.01 m; (-0.1, 0.45) m, R = 0.1 m, r = 0.02 m"
    );
    wait_obstacles(&instance, 2, 300);

    // Refused, naming the obstacle (0-based) and the field (1-based: x, y, R, r); nothing
    // changes.
    let mut nine = vec!["set"];
    nine.extend(["0.5,0.2,0.3,0.01"; 9]);
    for (args, message, point, joint) in [
        (
            vec!["set", "0.5,0.2,0.3,0.01", "0.1,0.2,0.03,0.06"],
            "obstacle 1: R = 0.03 m must be greater than r = 0.06 m (the avoidance distance encloses the minimum safe distance: 0 < r < R)",
            Value::from(1),
            Value::from(3),
        ),
        (
            vec!["set", "0.5,nan,0.3,0.01"],
            "obstacle 0: y = NaN, must be finite",
            Value::from(0),
            Value::from(2),
        ),
        (
            vec!["set", "0.5,0.2,0.3,-0.01"],
            "obstacle 0: r = -0.01 m, the minimum safe distance must be > 0",
            Value::from(0),
            Value::from(4),
        ),
        (
            nine.clone(),
            "9 obstacles given, at most 8 can be set",
            Value::Null,
            Value::Null,
        ),
    ] {
        let (code, reply, text) = obstacles(&instance, &args);
        assert_eq!(code, 4, "{args:?}: {text}");
        assert_eq!(reply["error"], "rejected", "{reply}");
        assert_eq!(reply["code"], "invalid_obstacle", "{reply}");
        assert_eq!(reply["message"], message, "{reply}");
        assert_eq!((&reply["point"], &reply["joint"]), (&point, &joint), "{reply}");
    }
    let (code, reply, text) = obstacles(&instance, &["set", "0.5,0.2,0.3"]);
    assert_eq!(code, 3, "a malformed argument is unusable input: {text}");
    assert_eq!(reply["error"], "bad_input", "{reply}");
    assert_eq!(
        reply["message"], "obstacle 0: \"0.5,0.2,0.3\" has 3 values, expected 4: x,y,R,r (m)",
        "{text}"
    );
    wait_obstacles(&instance, 2, 50);

    // On a controller without an obstacle subtask: refused.
    let (code, _, text) = armctl_json(&["--instance", &instance, "--json", "switch", "hold"]);
    assert_eq!(code, 0, "{text}");
    wait_status(&instance, WAIT, |s| s["controller"] == "hold").expect("no switch to hold");
    let (code, reply, text) = obstacles(&instance, &["clear"]);
    assert_eq!(code, 4, "{text}");
    assert_eq!(reply["code"], "no_obstacle_subtask", "{reply}");
    assert_eq!(
        reply["message"],
        "the active controller hold has no obstacle subtask; switch to one that has: hyriso-adaptive, hyriso-robust"
    );
    let (code, _, text) = armctl_json(&[
        "--instance",
        &instance,
        "--json",
        "switch",
        "hyriso-adaptive",
    ]);
    assert_eq!(code, 0, "{text}");
    wait_status(&instance, WAIT, |s| s["controller"] == "hyriso-adaptive").expect("no switch back");

    // Cleared, then one obstacle again (three changes in the recording).
    let (code, reply, text) = obstacles(&instance, &["clear"]);
    assert_eq!(code, 0, "{text}");
    assert_eq!(reply["message"], "obstacles cleared", "{reply}");
    wait_obstacles(&instance, 0, 300);
    let (code, _, text) = obstacles(&instance, &["set", "0.5,0.2,0.3,0.01"]);
    assert_eq!(code, 0, "{text}");
    wait_obstacles(&instance, 1, 300);

    daemon.terminate();
    let status = daemon
        .wait_exit(Duration::from_secs(60))
        .expect("armd did not stop on SIGTERM");
    assert!(status.success(), "armd: {status}\n{}", daemon.stderr_text());
    let files = mcap_files(&rec);
    assert_eq!(files.len(), 1, "{files:?}");

    // One event per change, in order, with the values sent.
    let csv = dir.join("csv");
    let out = Command::new(bin("armctl"))
        .args([
            "replay",
            &files[0],
            "--export",
            "csv",
            csv.to_str().unwrap(),
        ])
        .stdin(Stdio::null())
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let events = std::fs::read_to_string(csv.join("events.csv")).unwrap();
    let set: Vec<&str> = events
        .lines()
        .filter(|l| l.contains("obstacles_set"))
        .collect();
    assert_eq!(set.len(), 3, "{events}");
    assert!(
        set[0].contains("2 obstacles (x,y,R,r m): 0.5,0.2,0.3,0.01; -0.1,0.45,0.1,0.02"),
        "{}",
        set[0]
    );
    assert!(set[1].contains("0 obstacles (cleared)"), "{}", set[1]);
    assert!(
        set[2].contains("1 obstacle (x,y,R,r m): 0.5,0.2,0.3,0.01"),
        "{}",
        set[2]
    );
    let (code, summary, text) = armctl_json(&["replay", &files[0], "--summary", "--json"]);
    assert_eq!(code, 0, "{text}");
    let changes = summary[0]["obstacle_changes"].as_array().unwrap().clone();
    assert_eq!(changes.len(), 3, "{}", summary[0]);
    assert_eq!(changes[1]["obstacles"], "0 obstacles (cleared)");
    // The law saw them: its distance diagnostic is finite exactly while obstacles are set
    // (no joint-limit subtask: none at all before the first set and after the clear).
    let table = std::fs::read_to_string(csv.join("cycles.csv")).unwrap();
    let mut lines = table.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| {
        header
            .iter()
            .position(|h| *h == name)
            .unwrap_or_else(|| panic!("no column {name}"))
    };
    let (dist, controller) = (col("min_obstacle_distance_m"), col("controller"));
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    let finite = |r: &Vec<&str>| r[dist].parse::<f64>().is_ok_and(f64::is_finite);
    let on_law = |r: &&Vec<&str>| r[controller] == law;
    assert!(!finite(rows.iter().find(on_law).unwrap()), "before any set");
    assert!(
        finite(rows.iter().rev().find(on_law).unwrap()),
        "after the last set"
    );
    assert!(rows.iter().filter(on_law).any(|r| !finite(r)) && rows.iter().any(finite));

    // The re-simulation applies each event at its cycle: bit-exact.
    let out = Command::new(bin("armctl"))
        .args(["replay", "--verify", &files[0]])
        .stdin(Stdio::null())
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(
        out.status.success(),
        "{text}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(text.contains("re-run bit-exact"), "{text}");
    println!("{text}");
}
