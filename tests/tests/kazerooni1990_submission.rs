//! The bound (14) at trajectory submission through the daemon (issue 15 §2): `armd --robot
//! ddarm --controller compliance` in fast mode on a plant at the wall path's start; the spec's
//! approach-and-slide path sent with `armctl send --json`. With `[controllers.compliance]
//! h0 = 0.0015` (default `bound = "reject"`) it is refused with the very message the core
//! validator gives offline (`compliance_bound`, the point, t, q, σmin there, the admissible
//! H0); with `bound = "warn"` it is accepted carrying that warning and the margin 0.266; with
//! h0 = 0.0003 it is accepted with the margin 1.333. Waits are hang guards.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Duration;

use armd_core::control::kazerooni1990::{BoundPolicy, SubmissionBound};
use armd_core::model::{ddarm, RobotModel};
use armd_core::scenario::kazerooni1990_run::WallSetup;
use armd_core::trajectory::{ValidationConfig, Validator, Waypoints};
use armd_tests::{bin, planar_csv, spawn_daemon, spawn_plant, unique_instance, wait_status};
use serde_json::Value;

const GUARD: Duration = Duration::from_secs(60);

fn temp_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("armd-k90-{}-{tag}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The wall path as `t,x,y,vx,vy,ax,ay` (the daemon gets the same f64s the offline check
/// uses).
fn path_csv(path: &Path, setup: &WallSetup) {
    std::fs::write(path, planar_csv(&setup.planar_waypoints(0.1))).unwrap();
}

/// What the core validator says offline about the wall path for `h0` under `policy`:
/// the rejection's text, or the accepted bound's summary.
fn offline(h0: f64, policy: BoundPolicy) -> Result<String, String> {
    let setup = WallSetup::spec(h0);
    let model = ddarm();
    let v = Validator::new(&model, *model.limits(), ValidationConfig::default());
    let traj = v
        .validate(
            1,
            &Waypoints::Planar(setup.planar_waypoints(0.1)),
            &setup.q0(&model),
        )
        .unwrap();
    let params = armd_core::control::ComplianceParams {
        bound: policy,
        ..setup.params.clone()
    };
    SubmissionBound::<2>::from_params(&params)
        .unwrap()
        .check(&model, &traj)
        .map(|b| b.summary())
        .map_err(|e| e.to_string())
}

/// Submit the wall path to a compliance daemon configured with `section`; the `send --json`
/// reply and exit code.
fn submit(tag: &str, section: &str) -> (i32, Value) {
    let instance = unique_instance(tag);
    let dir = temp_dir(tag);
    let setup = WallSetup::spec(0.0003);
    let q0 = setup.q0(&ddarm());
    let plant_cfg = dir.join("plant.toml");
    std::fs::write(
        &plant_cfg,
        format!("brake_after = 5.0\nq0 = [{}, {}]\n", q0[0], q0[1]),
    )
    .unwrap();
    let armd_cfg = dir.join("armd.toml");
    std::fs::write(
        &armd_cfg,
        format!("[loop]\nfast_sample_timeout = 5.0\n\n[controllers.compliance]\n{section}"),
    )
    .unwrap();
    let _plant = spawn_plant(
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
        ],
    );
    let s = wait_status(&instance, GUARD, |s| s["state"] == "running")
        .unwrap_or_else(|| panic!("daemon not running: {}", daemon.stderr_text()));
    assert_eq!(s["controller"], "compliance", "{s}");
    let file = dir.join("wall.csv");
    path_csv(&file, &setup);
    let out = Command::new(bin("armctl"))
        .args([
            "--instance",
            &instance,
            "send",
            file.to_str().unwrap(),
            "--json",
        ])
        .stdin(Stdio::null())
        .output()
        .expect("running armctl");
    let stdout = String::from_utf8_lossy(&out.stdout).to_string();
    let reply: Value = stdout
        .lines()
        .find_map(|l| serde_json::from_str(l).ok())
        .unwrap_or_else(|| {
            panic!(
                "no JSON reply: {stdout}\n{}",
                String::from_utf8_lossy(&out.stderr)
            )
        });
    daemon.terminate();
    let exit = daemon.wait_exit(GUARD).expect("armd did not exit");
    assert!(exit.success(), "{}", daemon.stderr_text());
    std::fs::remove_dir_all(&dir).unwrap();
    (out.status.code().unwrap_or(-1), reply)
}

#[test]
fn a_submission_violating_the_bound_is_rejected_with_the_offline_message() {
    let (code, reply) = submit("k90-reject", "h0 = 0.0015\n");
    assert_ne!(code, 0, "{reply}");
    assert_eq!(reply["accepted"], false, "{reply}");
    assert_eq!(reply["code"], "compliance_bound", "{reply}");
    assert_eq!(reply["point"], 10, "{reply}");
    let expected = offline(0.0015, BoundPolicy::Reject).unwrap_err();
    assert_eq!(reply["message"].as_str().unwrap(), expected);
    println!("rejected: {expected}");
}

#[test]
fn warn_accepts_the_violating_submission_with_the_warning_and_the_margin() {
    let (code, reply) = submit("k90-warn", "h0 = 0.0015\nbound = \"warn\"\n");
    assert_eq!(code, 0, "{reply}");
    assert_eq!(reply["accepted"], true, "{reply}");
    let margin = reply["compliance_margin"].as_f64().unwrap();
    assert!((margin - 0.2661).abs() < 1e-3, "{reply}");
    let warning = offline(0.0015, BoundPolicy::Warn).unwrap();
    assert!(warning.starts_with("warning: point 10: compliance bound (14) violated"));
    let message = reply["message"].as_str().unwrap();
    assert!(message.ends_with(&format!("; {warning}")), "{message}");
}

#[test]
fn a_satisfying_submission_is_accepted_with_its_margin() {
    let (code, reply) = submit("k90-ok", "h0 = 0.0003\n");
    assert_eq!(code, 0, "{reply}");
    let margin = reply["compliance_margin"].as_f64().unwrap();
    // inf σmin 3.992e-4 m/N over H0 = 3e-4 m/N.
    assert!((margin - 1.3307).abs() < 1e-3, "{reply}");
    let summary = offline(0.0003, BoundPolicy::Reject).unwrap();
    assert!(
        summary.starts_with("compliance bound (14) holds: margin 1.331"),
        "{summary}"
    );
    let message = reply["message"].as_str().unwrap();
    assert!(message.ends_with(&format!("; {summary}")), "{message}");
}
