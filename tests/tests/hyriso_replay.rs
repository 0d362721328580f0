//! Issue 13: `armd --robot hyriso --controller hyriso-adaptive` in fast mode on
//! `armd-plant --robot hyriso`, the controller on a perturbed nominal model (the spec's mass,
//! stiffness and damping factors in `[controllers.hyriso.uncertainty]`) so that its adaptive
//! estimate moves, from the spec's bent q0; the recording re-verifies bit-exactly
//! (`armctl replay --verify`): the estimate is controller state that the replay rebuilds from
//! the recorded configuration and inputs, cycle for cycle, and its norm is in the recording.

use std::process::{Command, Stdio};
use std::time::Duration;

use armd_tests::{bin, fresh_dir, mcap_files, spawn_daemon, spawn_plant, unique_instance};

const Q0: &str = "-0.2966,0.4820,0.5247,0.6474,0.5419,0.5335";

#[test]
fn a_hyriso_adaptive_recording_replays_bit_exactly_with_its_estimate() {
    let instance = unique_instance("hyrisoreplay");
    let dir = fresh_dir("hyriso-replay", "rec");
    let plant_cfg = dir.join("plant.toml");
    // The default brake (200 N m s/rad) diverges hyriso once the daemon has stopped
    // (docs/runtime.md): hyriso's hold damping instead.
    std::fs::write(&plant_cfg, "brake_after = 5.0\nbrake_damping = [0.014]\n").unwrap();
    let armd_cfg = dir.join("armd.toml");
    std::fs::write(
        &armd_cfg,
        "[loop]\nfast_sample_timeout = 5.0\n[controllers.hyriso.uncertainty]\nmass = 0.8\ninertia = 0.8\nstiffness = 1.3\ndamping = 0.7\n",
    )
    .unwrap();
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
            "--duration",
            "2",
        ],
    );
    let status = daemon
        .wait_exit(Duration::from_secs(120))
        .expect("fast run did not finish (hang guard)");
    assert!(status.success(), "armd: {status}\n{}", daemon.stderr_text());
    let files = mcap_files(&rec);
    assert_eq!(files.len(), 1, "{files:?}");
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
    assert!(text.contains("2001 cycles re-run bit-exact"), "{text}");
    // The estimate moved (so the replay reproduced a changing state, not a constant).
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
    assert!(out.status.success());
    let table = std::fs::read_to_string(csv.join("cycles.csv")).unwrap();
    let mut lines = table.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = header
        .iter()
        .position(|h| *h == "parameter_estimate_norm")
        .expect("the estimate's norm is recorded");
    let norms: Vec<f64> = lines
        .map(|l| l.split(',').nth(col).unwrap().parse().unwrap())
        .collect();
    let (first, last) = (norms[0], *norms.last().unwrap());
    println!("estimate norm: {first} at the start (sqrt(96) = 1 per entry), {last} after 2 s");
    assert!((first - 96f64.sqrt()).abs() < 1e-12);
    assert!(
        (first - last).abs() > 1e-3,
        "the estimate did not move: {first} -> {last}"
    );
}
