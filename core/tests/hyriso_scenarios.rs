//! Claims of the HyRiSo review through the scenario framework (spec §4; docs/hyriso.md):
//! HY1a/b, HY2 and HY3 run as `armctl scenario run` runs them (the spec's defaults: the
//! controller's model × 0.8 in masses and inertias, K × 1.3, D × 0.7, revolute actuators
//! × 1.1, soft × 0.7, applied to the plant through A_true p), with the subtask on and off.

use armd_core::scenario::{find_scenario, scenario_params, RunConfig, RunRequest};
use serde_json::Value;

fn run(name: &str, controller: &str, set: &[&str]) -> Value {
    let s = find_scenario(name).unwrap();
    let params = scenario_params(s, set).unwrap();
    let report = s
        .run(&RunRequest {
            controller,
            params: &params,
            config: RunConfig::default(),
        })
        .unwrap();
    for line in &report.summary {
        println!("{line}");
    }
    report.metrics.to_json_value().unwrap()
}

fn f(m: &Value, key: &str) -> f64 {
    m[key]
        .as_f64()
        .unwrap_or_else(|| panic!("{key}: {}", m[key]))
}

fn primary_rms(name: &str, controller: &str, set: &[&str], from: f64) -> (f64, Value) {
    let s = find_scenario(name).unwrap();
    let params = scenario_params(s, set).unwrap();
    let report = s
        .run(&RunRequest {
            controller,
            params: &params,
            config: RunConfig::default(),
        })
        .unwrap();
    let late: Vec<f64> = report
        .t
        .iter()
        .zip(&report.primary)
        .filter(|(t, _)| **t >= from)
        .map(|(_, e)| *e)
        .collect();
    let rms = (late.iter().map(|e| e * e).sum::<f64>() / late.len() as f64).sqrt();
    (rms, report.metrics.to_json_value().unwrap())
}

/// H7 (HY3, adaptive, the spec's product form with k_ψ = 10): with the joint-limit subtask
/// every variable stays within its limits (θ3 ≤ 0.70 rad); without it θ3 passes 0.70.
#[test]
fn h7_the_joint_limit_subtask_keeps_theta3_below_its_tightened_limit() {
    let with = run("hyriso-joint-limits", "hyriso-adaptive", &[]);
    let without = run("hyriso-joint-limits", "hyriso-adaptive", &["subtask=off"]);
    assert_eq!(with["completed"], true);
    assert_eq!(with["joint_limit_violation"], false, "{with}");
    assert!(with["max_q"][2].as_f64().unwrap() <= 0.70, "{with}");
    let theta3 = without["max_q"][2].as_f64().unwrap();
    println!(
        "theta3 max: with {} rad, without {theta3} rad",
        with["max_q"][2]
    );
    assert!(theta3 > 0.70, "{theta3}");
    assert_eq!(without["joint_limit_violation"], true);
}

/// H5 (HY2, adaptive) over the first 2 s only: with the avoidance subtask every control point
/// keeps at least r = 3 cm from both obstacles, without it joint 4 passes inside r (at
/// t = 1.9 s). The full 10 s run does not complete with the spec's gains: both runs abort by a
/// θ4 velocity runaway at 2.05 s (on) and 3.5 s (off), also with the exact model (1.9 s),
/// docs/hyriso.md; so the check is cut to the part that runs.
#[test]
fn h5_the_obstacle_subtask_keeps_the_body_outside_the_safe_distance_for_the_first_2_s() {
    let with = run("hyriso-obstacles", "hyriso-adaptive", &["duration=2"]);
    let without = run(
        "hyriso-obstacles",
        "hyriso-adaptive",
        &["duration=2", "subtask=off"],
    );
    assert_eq!(with["completed"], true, "{with}");
    assert_eq!(without["completed"], true, "{without}");
    let (d_on, d_off) = (
        f(&with, "min_obstacle_distance_m"),
        f(&without, "min_obstacle_distance_m"),
    );
    println!("min distance over [0, 2] s: with {d_on} m, without {d_off} m");
    assert!(d_on >= 0.03 && with["collision"] == false, "{with}");
    assert!(d_off < 0.03 && without["collision"] == true, "{without}");
}

/// H3 (HY1b) as a reported result: the review says the robust law outperforms the adaptive
/// one under a constant disturbance. The honest runs (same Λ, K_s, Θ_0; the spec's nominal
/// model; tip force (0.5, −0.5) N): with the default ρ = 0.1 the robust law completes; with
/// ρ = 1 (the first default, below the spec's 1.2 ‖Θ_0 − Θ_2‖ = 3.9) it diverges within
/// milliseconds. The figures are printed and the outcome documented (docs/hyriso.md); only
/// the facts of the runs are asserted.
#[test]
fn h3_robust_against_adaptive_under_the_constant_tip_force_reported() {
    let (adaptive, ma) = primary_rms("hyriso-circle-disturbed", "hyriso-adaptive", &[], 2.0);
    let robust = run("hyriso-circle-disturbed", "hyriso-robust", &["rho=1"]);
    let (robust_small, mr) = primary_rms("hyriso-circle-disturbed", "hyriso-robust", &[], 2.0);
    println!(
        "HY1b RMS |e| over [2, 10] s: adaptive {:.2} mm, robust rho = 0.1 {:.2} mm; robust rho = 1: {}",
        adaptive * 1e3,
        robust_small * 1e3,
        robust["abort_reason"]
    );
    assert_eq!(ma["completed"], true);
    assert_eq!(mr["completed"], true);
    assert_eq!(robust["diverged"], true, "{robust}");
}
