//! Claims of the HyRiSo review through the scenario framework (spec §4; docs/hyriso.md):
//! HY1a/b, HY2 and HY3 run as `armctl scenario run` runs them (the spec's defaults: the
//! controller's model × 0.8 in masses and inertias, K × 1.3, D × 0.7, revolute actuators
//! × 1.1, soft × 0.7, applied to the plant through A_true p), with the subtask on and off.
//! H5 over HY2's whole run and the sampled loop's limit are in `hyriso_sampled_loop.rs`.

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

/// H3 (HY1b) as a reported result: the review says the robust law outperforms the adaptive
/// one under a constant disturbance. The honest runs (same Λ, K_s, Θ_0; the spec's nominal
/// model; tip force (0.5, −0.5) N; the damping in its backward-Euler form, the default), with
/// the default ρ = 0.1 and with ρ = 1 (with the published damping as sampled ρ = 1 diverged
/// within milliseconds, docs/hyriso.md, and it still does: asserted). The figures are printed
/// and the outcome documented; only the facts of the runs are asserted, never the claim
/// (H3 is not tuned).
#[test]
fn h3_robust_against_adaptive_under_the_constant_tip_force_reported() {
    let (adaptive, ma) = primary_rms("hyriso-circle-disturbed", "hyriso-adaptive", &[], 2.0);
    let (robust_small, mr) = primary_rms("hyriso-circle-disturbed", "hyriso-robust", &[], 2.0);
    let robust_one = run("hyriso-circle-disturbed", "hyriso-robust", &["rho=1"]);
    let robust_one_explicit = run(
        "hyriso-circle-disturbed",
        "hyriso-robust",
        &["rho=1", "damping=explicit"],
    );
    println!(
        "HY1b RMS |e| over [2, 10] s: adaptive {:.2} mm, robust rho = 0.1 {:.2} mm; robust rho = 1: completed {}, rms after 2 s {} m; explicit rho = 1: {}",
        adaptive * 1e3,
        robust_small * 1e3,
        robust_one["completed"],
        robust_one["rms_error_after_2s_m"],
        robust_one_explicit["abort_reason"]
    );
    assert_eq!(ma["completed"], true);
    assert_eq!(mr["completed"], true);
    assert_eq!(
        robust_one_explicit["diverged"], true,
        "{robust_one_explicit}"
    );
}
