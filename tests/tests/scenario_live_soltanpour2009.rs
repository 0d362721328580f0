//! Soltanpour & Shafiei 2009 live (issue 14 §4), as processes: `armd-plant --robot elbow2` (T_d
//! in the plant) and `armd --robot elbow2 --controller backstepping-*` in fast mode.
//! - The live circle (`armctl scenario run soltanpour2009-circle --live --fast`) with
//!   backstepping-task converges as offline (S3): the error over the last second and at the
//!   end within the tolerances of docs/soltanpour2009.md ("Live") of the offline run that
//!   starts on the circle, every torque within the limits, no divergence.
//! - A planar CSV (`t,x,y`) sent with `armctl send --wait` is followed to its end; an
//!   unreachable planar point is refused with the exact message, and a 3-D task CSV too.
//! - Switching to each backstepping law at rest keeps the arm still: ≤ 5 mm over 1 s and at
//!   rest (|q̇| < 0.01 rad/s) after it, T_d = 0. Not zero: the laws hold the 0.9 estimate's
//!   gravity (10 % short of the true 130 N m) with no integral action, so the arm settles a
//!   little lower (1.5 mm measured for the joint law).
//!
//! The runs are sequential within each test (two fast pairs at once would share 2 cores).

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Duration;

use armd_core::model::{elbow2, JVec, RobotModel};
use armd_tests::{
    armctl_json, bin, f64s, fresh_dir, run_live_scenario, spawn_daemon, spawn_plant,
    unique_instance, wait_status,
};
use serde_json::Value;

const GUARD: Duration = Duration::from_secs(120);

fn temp_dir(tag: &str) -> PathBuf {
    fresh_dir("soltanpour", tag)
}

fn num(m: &Value, key: &str) -> f64 {
    m[key].as_f64().unwrap_or_else(|| panic!("{key}: {m}"))
}

fn offline(extra: &[&str]) -> Value {
    let run = Command::new(bin("armctl"))
        .args(["scenario", "run", "soltanpour2009-circle", "--json"])
        .args(extra)
        .stdin(Stdio::null())
        .output()
        .expect("running armctl scenario run");
    assert_eq!(run.status.code(), Some(0));
    serde_json::from_slice(&run.stdout).unwrap()
}

/// The end-effector position of a status, m.
fn tip(s: &Value) -> [f64; 2] {
    let q = f64s(&s["q"]);
    let x = elbow2().fk(&JVec::<2>::new(q[0], q[1])).translation.vector;
    [x.x, x.y]
}

struct Pair {
    instance: String,
    dir: PathBuf,
    _plant: armd_tests::Proc,
    daemon: armd_tests::Proc,
}

/// The circle's start pose (0, π/2): end effector at (1, 1) m (elbow2's default pose is the
/// stretched arm, where the task laws' Ĵ is singular).
const Q0: &str = "0,1.5707963267948966";

/// elbow2 plant (at [`Q0`]) and a fast daemon running `controller`.
fn start(tag: &str, controller: &str) -> Pair {
    let instance = unique_instance(tag);
    let dir = temp_dir(tag);
    let plant_cfg = dir.join("plant.toml");
    std::fs::write(&plant_cfg, "brake_after = 5.0\n").unwrap();
    let armd_cfg = dir.join("armd.toml");
    std::fs::write(&armd_cfg, "[loop]\nfast_sample_timeout = 5.0\n").unwrap();
    let plant = spawn_plant(
        &instance,
        &[
            "--robot",
            "elbow2",
            "--q0",
            Q0,
            "--config",
            plant_cfg.to_str().unwrap(),
        ],
    );
    let daemon = spawn_daemon(
        &instance,
        &[
            "--robot",
            "elbow2",
            "--mode",
            "fast",
            "--controller",
            controller,
            "--config",
            armd_cfg.to_str().unwrap(),
        ],
    );
    wait_status(&instance, GUARD, |s| s["state"] == "running")
        .unwrap_or_else(|| panic!("daemon not running: {}", daemon.stderr_text()));
    Pair {
        instance,
        dir,
        _plant: plant,
        daemon,
    }
}

impl Pair {
    fn stop(mut self) {
        self.daemon.terminate();
        let exit = self.daemon.wait_exit(GUARD).expect("armd did not exit");
        assert!(exit.success(), "{}", self.daemon.stderr_text());
        let _ = std::fs::remove_dir_all(&self.dir);
    }

    /// The status once the loop time has advanced by `seconds` from `from`.
    fn after(&self, from: &Value, seconds: f64) -> Value {
        let t0 = from["t"].as_f64().unwrap();
        wait_status(&self.instance, GUARD, |s| {
            s["t"].as_f64().unwrap_or(0.0) >= t0 + seconds
        })
        .expect("the loop time did not advance")
    }
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// The live circle in fast mode with `law` (metrics, output directory) and the offline run
/// that starts on the circle (the nearest offline setup, docs "Live").
fn live_and_reference(tag: &str, law: &str) -> (Value, PathBuf, Value) {
    let instance = unique_instance(tag);
    let out = std::env::temp_dir()
        .join("armd-tests")
        .join(format!("{instance}-soltanpour2009"));
    let live = run_live_scenario(
        &instance,
        "soltanpour2009-circle",
        &["--fast", "--controller", law],
        &out,
    );
    let reference = offline(&["--controller", law, "--set", "start_on_circle=true"]);
    (live, out, reference)
}

#[test]
fn the_live_circle_in_fast_mode_converges_as_offline_with_backstepping_task() {
    let (live, out, reference) = live_and_reference("soltlive", "backstepping-task");
    let paper = offline(&["--controller", "backstepping-task"]);
    for key in [
        "max_task_error_m",
        "rms_task_error_m",
        "max_task_error_last_second_m",
        "final_task_error_m",
    ] {
        println!(
            "{key}: live {:.4}, offline on the circle {:.4}, offline from (1, 1) {:.4}",
            num(&live, key),
            num(&reference, key),
            num(&paper, key)
        );
    }
    println!(
        "max |tau| after 0.5 s: live {:?}, offline on the circle {:?}",
        live["max_abs_torque"], reference["max_abs_torque"]
    );
    assert_eq!(live["controller"], "backstepping-task", "{live}");
    assert_eq!(live["completed"], true, "{live}");
    assert_eq!(live["diverged"], false, "{live}");
    assert_eq!(live["torque_limit_hit"], false, "{live}");
    assert_eq!(num(&live, "simulated_s"), 5.0, "{live}");
    // S3 live: converged over the last second within the offline run's error + 5 mm.
    let last = num(&live, "max_task_error_last_second_m");
    let tol = num(&reference, "max_task_error_last_second_m") + 5e-3;
    assert!(last <= tol, "last second {last} > {tol}");
    assert!(
        num(&live, "final_task_error_m") <= num(&reference, "final_task_error_m") + 5e-3,
        "{live}"
    );
    // Torques: within 25 % of the offline run's peaks after the start (T_d's phase differs).
    let lt = f64s(&live["max_abs_torque"]);
    let rt = f64s(&reference["max_abs_torque"]);
    for i in 0..2 {
        assert!(
            lt[i] <= 1.25 * rt[i] + 5.0,
            "joint {}: {} vs {}",
            i + 1,
            lt[i],
            rt[i]
        );
    }
    let on_disk: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("metrics.json")).unwrap()).unwrap();
    assert_eq!(on_disk, live);
    assert!(
        std::fs::metadata(out.join("soltanpour2009.png")).is_ok_and(|f| f.len() > 10_000),
        "no plot"
    );
    assert!(
        std::fs::read_to_string(out.join("armd-plant.toml"))
            .unwrap()
            .contains("amplitude = [50.0, 10.0]"),
        "the plant was not given T_d"
    );
}

/// Regression: the sensor-free law (30) live commanded 2.6e5 N m (the arm driven through the
/// stretched elbow, see core's
/// `regression_the_sensor_free_law_ran_away_at_the_estimates_workspace_boundary`). With the
/// damped inverse every commanded torque is within the limits, and over the last second the
/// error is the offline run's (the law's steady 0.19 m: the estimate's kinematics are 10 %
/// short) within 10 mm. The maximum over [1 s, end] is only bounded (S10: < 0.5 m): at the
/// stretched elbow the arm may pass to the elbow-down branch and follow the circle there (2
/// of 13 runs measured: 0.237 and 0.286 m during the passage), as T_d's phase decides.
#[test]
fn regression_the_sensor_free_law_ran_away_live() {
    let (live, _, reference) = live_and_reference("soltsensorless", "backstepping-sensorless");
    println!(
        "max error: live {:.4}, offline {:.4}; last second: live {:.4}, offline {:.4}; \
         max |tau|: live {:?}, offline {:?}",
        num(&live, "max_task_error_m"),
        num(&reference, "max_task_error_m"),
        num(&live, "max_task_error_last_second_m"),
        num(&reference, "max_task_error_last_second_m"),
        live["max_abs_torque"],
        reference["max_abs_torque"]
    );
    assert_eq!(live["completed"], true, "{live}");
    assert_eq!(live["diverged"], false, "{live}");
    assert_eq!(live["torque_limit_hit"], false, "{live}");
    let lt = f64s(&live["max_abs_torque"]);
    let lim = f64s(&live["torque_limits"]);
    for i in 0..2 {
        assert!(lt[i] <= lim[i], "joint {}: {} > {}", i + 1, lt[i], lim[i]);
    }
    let e = num(&live, "max_task_error_last_second_m");
    let e_ref = num(&reference, "max_task_error_last_second_m");
    assert!((e - e_ref).abs() <= 0.01, "live {e} vs offline {e_ref}");
    assert!(num(&live, "max_task_error_m") < 0.5, "{live}");
}

#[test]
fn a_planar_csv_is_followed_and_unreachable_or_3d_points_are_refused() {
    let pair = start("soltsend", "backstepping-task");
    let s0 = wait_status(&pair.instance, GUARD, |s| s["state"] == "running").unwrap();
    let [x0, y0] = tip(&s0);
    // A rest-to-rest line of 0.2 m in 2 s from where the arm is.
    let mut csv = String::from("t,x,y\n");
    for i in 0..=40 {
        let t = 2.0 * i as f64 / 40.0;
        let s = 0.5 * (1.0 - (std::f64::consts::PI * t / 2.0).cos());
        csv.push_str(&format!("{t},{},{}\n", x0 + 0.2 * s, y0 - 0.1 * s));
    }
    let file = write(&pair.dir, "line.csv", &csv);
    let (code, out, all) = armctl_json(&[
        "--instance",
        &pair.instance,
        "send",
        file.to_str().unwrap(),
        "--wait",
        "--json",
    ]);
    assert_eq!(code, 0, "{all}");
    assert_eq!(out[0]["accepted"], true, "{all}");
    assert_eq!(out[1]["state"], "succeeded", "{all}");
    let end = pair.after(&s0, 0.0);
    let [x, y] = tip(&end);
    println!(
        "planar line: ended {:.2e} m from its goal",
        (x - x0 - 0.2).hypot(y - y0 + 0.1)
    );
    assert!(
        (x - x0 - 0.2).hypot(y - y0 + 0.1) < 0.01,
        "ended at ({x}, {y})"
    );

    let far = write(
        &pair.dir,
        "far.csv",
        &format!("t,x,y\n0,{x},{y}\n1,1.5,1.2\n2,1.5,1.4\n3,1.0,1.0\n"),
    );
    let (code, out, all) = armctl_json(&[
        "--instance",
        &pair.instance,
        "send",
        far.to_str().unwrap(),
        "--json",
    ]);
    assert_ne!(code, 0, "{all}");
    assert_eq!(out[0]["accepted"], false, "{all}");
    assert_eq!(out[0]["code"], "unreachable", "{all}");
    assert_eq!(
        out[0]["message"],
        "point 2: pose unreachable: (x, y) = (1.500, 1.400) m at t = 2.000 s is 2.052 m from \
         joint 1's axis at (0.000, 0.000) m, farther than the outer radius 2.000 m of elbow2's \
         workspace (0.000 m <= r <= 2.000 m)",
        "{all}"
    );

    let spatial = write(
        &pair.dir,
        "spatial.csv",
        &format!("t,x,y,z,qw,qx,qy,qz\n0,{x},{y},0,1,0,0,0\n1,1.1,1.0,0,1,0,0,0\n"),
    );
    let (code, out, all) = armctl_json(&[
        "--instance",
        &pair.instance,
        "send",
        spatial.to_str().unwrap(),
        "--json",
    ]);
    assert_ne!(code, 0, "{all}");
    assert_eq!(out[0]["code"], "unsupported_space", "{all}");
    assert_eq!(
        out[0]["message"],
        "a 3-D task trajectory (x, y, z, orientation) was sent to elbow2, whose task space is \
         the x-y plane: send a planar trajectory (CSV t,x,y or JSON \"space\": \"planar\") or a \
         joint one",
        "{all}"
    );
    // The daemon is still running and the arm still where the line ended.
    let after = pair.after(&end, 0.5);
    assert_eq!(after["state"], "running");
    let [xa, ya] = tip(&after);
    assert!((xa - x).hypot(ya - y) < 1e-3, "moved to ({xa}, {ya})");
    pair.stop();
}

#[test]
fn switching_to_each_backstepping_law_at_rest_keeps_the_arm_still() {
    let pair = start("soltswitch", "hold");
    let s0 = pair.after(
        &wait_status(&pair.instance, GUARD, |s| s["state"] == "running").unwrap(),
        0.2,
    );
    println!("start: {:?}", tip(&s0));
    let mut worst: f64 = 0.0;
    for law in [
        "backstepping-joint",
        "backstepping-task",
        "backstepping-task-jhat",
        "backstepping-sensorless",
        "hold",
    ] {
        let before = wait_status(&pair.instance, GUARD, |_| true).unwrap();
        let (code, _, all) = armctl_json(&["--instance", &pair.instance, "switch", law, "--json"]);
        assert_eq!(code, 0, "{all}");
        // Regression: the status carried 16 bytes of the name, so both task laws read
        // "backstepping-tas"; since protocol 3 the whole name (32 bytes).
        let from = wait_status(&pair.instance, GUARD, |s| {
            s["controller"] == law && s["controller_index"] != before["controller_index"]
        })
        .unwrap_or_else(|| panic!("no switch to {law} seen"));
        let s = pair.after(&from, 1.0);
        let [x, y] = tip(&s);
        let [xb, yb] = tip(&before);
        let moved = (x - xb).hypot(y - yb);
        println!("{law}: 1 s after the switch the end effector is {moved:.2e} m from where it was");
        worst = worst.max(moved);
        assert!(moved <= 5e-3, "{law}: moved {moved} m");
        assert!(f64s(&s["qd"]).iter().all(|v| v.abs() < 1e-2), "{law}: {s}");
    }
    println!("worst: {worst:.2e} m");
    pair.stop();
}
