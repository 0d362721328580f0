//! Issue 15 §3 through the processes: `armd-plant --robot ddarm` with the spec's stiff wall
//! (k_w = 1e6 N/m, no damping, 4 RK4 substeps split at contact events) and
//! `armd --robot ddarm --controller compliance` with H0 = 0.0015 m/N (bound (14) violated,
//! `bound = "warn"` to run it), fast mode, recording. The spec's approach-and-slide path is
//! followed to its end while the arm loses and regains contact many times per second (the
//! paper's Fig. 8; offline 11.4 losses/s): the plant does not fault or exit, the daemon
//! reports no fault, the status carries the online margin (0.27) with the `contact_margin`
//! warning, and the recording reads whole with every cycle. Waits are hang guards.

use std::process::{Command, Stdio};
use std::time::Duration;

use armctl::cmd::scenario_live_kazerooni1990::plant_config;
use armctl::recording::load_recording;
use armd_core::model::ddarm;
use armd_core::scenario::kazerooni1990_run::WallSetup;
use armd_tests::{
    bin, faults, fresh_dir, mcap_files, planar_csv, spawn_daemon, spawn_plant, unique_instance,
    wait_status,
};

const GUARD: Duration = Duration::from_secs(120);

#[test]
fn a_bouncing_contact_many_times_a_second_does_not_fault_the_plant_and_records_whole() {
    let instance = unique_instance("k90bounce");
    let dir = fresh_dir("k90bounce", "run");
    let setup = WallSetup::spec(0.0015);
    let q0 = setup.q0(&ddarm());
    // The live plan's plant configuration (the scenario's integration step and wall).
    let plant_cfg = dir.join("plant.toml");
    std::fs::write(
        &plant_cfg,
        format!(
            "brake_after = 5.0\nq0 = [{}, {}]\n{}",
            q0[0],
            q0[1],
            plant_config(&setup)
        ),
    )
    .unwrap();
    // The path ends `depth` = 10 mm beyond the wall and the arm stops at the wall: a contact
    // goal is not a position goal, so the goal tolerance covers the depth and the
    // compliance's give (the default would end the run `aborted (goal_tolerance)`).
    let armd_cfg = dir.join("armd.toml");
    std::fs::write(
        &armd_cfg,
        "[loop]\nfast_sample_timeout = 5.0\n\n[executor]\ngoal_tolerance_m = 0.05\n\n\
         [controllers.compliance]\nh0 = 0.0015\nbound = \"warn\"\n",
    )
    .unwrap();
    let records = dir.join("rec");
    let mut plant = spawn_plant(
        &instance,
        &["--robot", "ddarm", "--config", plant_cfg.to_str().unwrap()],
    );
    let mut daemon = spawn_daemon(
        &instance,
        &[
            "--robot",
            "ddarm",
            "--controller",
            "compliance",
            "--mode",
            "fast",
            "--config",
            armd_cfg.to_str().unwrap(),
            "--record",
            records.to_str().unwrap(),
        ],
    );
    wait_status(&instance, GUARD, |s| s["state"] == "running")
        .unwrap_or_else(|| panic!("daemon not running: {}", daemon.stderr_text()));
    let file = dir.join("wall.csv");
    std::fs::write(&file, planar_csv(&setup.planar_waypoints(0.1))).unwrap();
    let out = Command::new(bin("armctl"))
        .args([
            "--instance",
            &instance,
            "send",
            file.to_str().unwrap(),
            "--wait",
            "--json",
        ])
        .stdin(Stdio::null())
        .output()
        .expect("running armctl");
    let all = format!(
        "{}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(out.status.code(), Some(0), "{all}");
    assert!(all.contains("\"state\":\"succeeded\""), "{all}");
    let s = wait_status(&instance, GUARD, |s| s["state"] == "running").unwrap();
    assert!(faults(&s).is_empty(), "faults: {s}");
    // The online margin (running inf σmin at the measured q over H0) in the status, and the
    // contact_margin warning: H0 = 0.0015 is outside the bound (offline margin_min 0.274).
    let margin = s["contact_margin"].as_f64().unwrap_or(f64::NAN);
    assert!((margin - 0.274).abs() < 0.01, "margin {margin}: {s}");
    assert_eq!(s["warnings"], serde_json::json!(["contact_margin"]), "{s}");
    assert!(plant.alive(), "the plant exited: {}", plant.stderr_text());
    daemon.terminate();
    let exit = daemon.wait_exit(GUARD).expect("armd did not exit");
    assert!(exit.success(), "{}", daemon.stderr_text());
    // The recording: whole, every cycle, and the contact bouncing in it.
    let files = mcap_files(&records);
    assert_eq!(files.len(), 1, "{files:?}");
    let rec = load_recording(std::path::Path::new(&files[0])).unwrap();
    assert!(rec.report.first_decode_error.is_none(), "{:?}", rec.report);
    let n = rec.cycles.len();
    assert!(n > 5000, "{n} cycles");
    for (k, w) in rec.cycles.windows(2).enumerate() {
        assert_eq!(
            w[1].cycle,
            w[0].cycle + 1,
            "a cycle is missing after record {k}"
        );
    }
    // Contact: the wall pushes along −x (normal); lost when the force returns to zero. Time
    // from the trajectory's first cycle (the recording starts with the daemon, a variable
    // while before the trajectory is sent).
    let t0 = rec
        .cycles
        .iter()
        .find(|c| c.trajectory_id != 0)
        .expect("no cycle of the trajectory recorded")
        .t_ns;
    let (mut losses, mut in_contact, mut span) = (0usize, false, (f64::NAN, 0.0));
    for c in rec.cycles.iter().filter(|c| c.t_ns >= t0) {
        let t = (c.t_ns - t0) as f64 * 1e-9;
        if !(1.5..=5.0).contains(&t) {
            continue;
        }
        if span.0.is_nan() {
            span.0 = t;
        }
        span.1 = t;
        let contact = c.wrench[0] < 0.0;
        losses += usize::from(in_contact && !contact);
        in_contact = contact;
    }
    let rate = losses as f64 / (span.1 - span.0);
    println!("contact losses over [1.5, 5] s: {losses} ({rate:.1}/s), {n} cycles recorded");
    assert!(rate > 5.0, "the contact did not bounce: {rate}/s");
    let _ = std::fs::remove_dir_all(&dir);
}
