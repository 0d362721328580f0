//! `armctl scenario run sharifi2015-rest --live` and `sharifi2015-noise --live`: the Sharifi
//! 2015 scenarios through armd-plant (the patient wrench, the force sensor's noise) and armd
//! (sharifi2015 from its first cycle), their metrics computed from the daemon's recording with
//! the offline runner's code, held to the offline claims with the realtime tolerances of
//! docs/sharifi2015.md ("Live"):
//! - SF1: completed, no divergence, every joint velocity under its limit, ‖z̄‖ < 1 rad/s;
//! - SF2 (the friction fallback): ‖z̄‖ ≤ 2 φ over the second half (the recorded norm bounds
//!   max |z̄_i|);
//! - SF4: ‖e(2 s) − G_d⁻¹ Jᵀ w‖ ≤ 10 % of it + 2e-3 rad (offline: + 1e-3), overshoot of joints
//!   2 and 3 at most 10 %;
//! - SF5: no torque beyond its limit;
//! - SF3 (noise): k_d ‖M_d‖ as offline (within 1 %: it depends on the arm's pose only), and the
//!   noise adds at most that bound to max ‖w‖ over the offline noise-free run's.
//! - exercise (SF1, SF4's deflection at the path's end, SF5, SF7's region sequence through the
//!   double singularity and back): the same tolerances.
//!
//! The runs are sequential (one test): two realtime pairs at once would share 2 cores.

use std::path::Path;
use std::process::{Command, Stdio};

use armd_core::model::{puma560, RobotModel};
use armd_tests::{bin, run_live_scenario, unique_instance};
use serde_json::Value;

fn live(name: &str, tag: &str) -> (Value, std::path::PathBuf) {
    let instance = unique_instance(tag);
    let out = std::env::temp_dir()
        .join("armd-tests")
        .join(format!("{instance}-{name}"));
    let metrics = run_live_scenario(&instance, name, &[], &out);
    let left = Command::new("pgrep")
        .args(["-f", &format!("instance {instance}")])
        .output()
        .unwrap();
    assert!(
        left.stdout.is_empty(),
        "processes left behind: {}",
        String::from_utf8_lossy(&left.stdout)
    );
    (metrics, out)
}

fn offline(name: &str) -> Value {
    let run = Command::new(bin("armctl"))
        .args(["scenario", "run", name, "--json"])
        .stdin(Stdio::null())
        .output()
        .expect("running armctl scenario run");
    assert_eq!(run.status.code(), Some(0));
    serde_json::from_slice(&run.stdout).unwrap()
}

fn f64s(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

fn num(m: &Value, key: &str) -> f64 {
    m[key].as_f64().unwrap_or_else(|| panic!("{key}: {m}"))
}

/// The claims both scenarios share (SF1, SF2 fallback, SF4, SF5).
fn rest_claims(m: &Value, out: &Path) {
    assert_eq!(m["controller"], "sharifi2015");
    assert_eq!(m["completed"], true, "{m}");
    assert_eq!(m["diverged"], false, "{m}");
    assert_eq!(num(m, "simulated_s"), 2.0, "{m}");
    let qd_max = puma560().limits().qd_max;
    for (i, v) in f64s(&m["max_abs_joint_velocity"]).iter().enumerate() {
        assert!(*v < qd_max[i], "joint {}: {v}: {m}", i + 1);
    }
    let phi = 0.03;
    assert!(num(m, "max_abs_z_bar") <= 2.0 * phi, "{m}");
    let e = f64s(&m["deflection_rad"]);
    let p = f64s(&m["predicted_deflection_rad"]);
    let err = e
        .iter()
        .zip(&p)
        .map(|(a, b)| (a - b).powi(2))
        .sum::<f64>()
        .sqrt();
    let norm = p.iter().map(|v| v * v).sum::<f64>().sqrt();
    assert!(norm > 0.07, "{m}");
    assert!(err <= 0.1 * norm + 2e-3, "‖e − e_pred‖ = {err}: {m}");
    let over = f64s(&m["overshoot"]);
    assert!(over[1] <= 0.10 && over[2] <= 0.10, "{m}");
    assert_eq!(m["torque_limit_hit"], false, "{m}");
    assert_eq!(m["region_sequence"], serde_json::json!(["Omega0"]), "{m}");
    let on_disk: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("metrics.json")).unwrap()).unwrap();
    assert_eq!(&on_disk, m);
    assert!(
        std::fs::metadata(out.join("sharifi2015.png")).is_ok_and(|f| f.len() > 10_000),
        "no plot"
    );
}

#[test]
fn the_rest_and_noise_scenarios_pass_their_claims_live() {
    let (rest, out) = live("sharifi2015-rest", "shrest");
    rest_claims(&rest, &out);
    // No noise configured: no bound.
    assert_eq!(num(&rest, "impedance_error_bound"), 0.0);

    let (noisy, out) = live("sharifi2015-noise", "shnoise");
    rest_claims(&noisy, &out);
    assert!(
        std::fs::read_to_string(out.join("armd-plant.toml"))
            .unwrap()
            .contains("noise_force = 0.5"),
        "the plant was not given the sensor noise"
    );
    let offline_noisy = offline("sharifi2015-noise");
    let bound = num(&noisy, "impedance_error_bound");
    let offline_bound = num(&offline_noisy, "impedance_error_bound");
    assert!(
        (bound - offline_bound).abs() <= 0.01 * offline_bound,
        "k_d |M_d| live {bound}, offline {offline_bound}"
    );
    let noise_free = offline("sharifi2015-rest");
    let max0 = num(&noise_free, "impedance_error_max");
    let max1 = num(&noisy, "impedance_error_max");
    assert!(max1 <= max0 + bound, "{max1} > {max0} + {bound}");

    let (ex, _) = live("sharifi2015-exercise", "shex");
    assert_eq!(ex["completed"], true, "{ex}");
    assert_eq!(num(&ex, "simulated_s"), 15.0, "{ex}");
    assert_eq!(ex["torque_limit_hit"], false, "{ex}");
    assert!(num(&ex, "max_abs_z_bar") < 1.0, "{ex}");
    assert_eq!(
        ex["region_sequence"],
        serde_json::json!(["Omega0", "Omega1", "Omega2", "Omega1", "Omega0"]),
        "{ex}"
    );
    let e = f64s(&ex["deflection_rad"]);
    let p = f64s(&ex["predicted_deflection_rad"]);
    let err = e
        .iter()
        .zip(&p)
        .map(|(a, b)| (a - b).powi(2))
        .sum::<f64>()
        .sqrt();
    let norm = p.iter().map(|v| v * v).sum::<f64>().sqrt();
    assert!(err <= 0.1 * norm + 2e-3, "‖e − e_pred‖ = {err}: {ex}");
}
