//! `armctl scenario run tan2004-interior-wrist --live --controller hybrid --json`: the
//! scenario through armd-plant and armd (child processes started by armctl, realtime), its
//! metrics computed from the daemon's MCAP recording with the offline runner's code.
//!
//! Behaviour asserted (issue 4 §5/§6, live): the run completes, the arm reaches the double
//! interior + wrist singularity (some |γ| below its μ), and the hybrid controller stays inside
//! the torque limits. The metrics JSON and the plots are written into --out, and the children
//! are gone afterwards.

use std::process::Command;

use armd_tests::{run_live_scenario, unique_instance};

#[test]
fn the_interior_wrist_scenario_runs_live_under_the_hybrid_controller() {
    let instance = unique_instance("sclive");
    let out = std::env::temp_dir()
        .join("armd-tests")
        .join(format!("{instance}-scenario-live"));
    let metrics = run_live_scenario(
        &instance,
        "tan2004-interior-wrist",
        &["--controller", "hybrid"],
        &out,
    );

    // The keys issue 4 requires, with their types.
    for key in [
        "diverged",
        "reached_singular",
        "torque_limit_hit",
        "completed",
    ] {
        assert!(metrics[key].is_boolean(), "{key}: {metrics}");
    }
    for key in ["max_position_error_m", "final_position_error_m"] {
        assert!(
            metrics[key].as_f64().is_some_and(f64::is_finite),
            "{key}: {metrics}"
        );
    }
    assert_eq!(metrics["max_abs_torque"].as_array().map(Vec::len), Some(6));
    assert!(metrics["switches"].is_u64(), "{metrics}");
    for region in ["omega0", "omega1", "omega2"] {
        assert!(metrics["time_in_region_s"][region].is_f64(), "{metrics}");
    }
    assert_eq!(metrics["scenario"], "tan2004-interior-wrist");
    assert_eq!(metrics["controller"], "hybrid");

    // Behaviour: completed without divergence, the double singularity reached (the interior
    // and wrist conditions both pass through zero on this path), the hybrid's torques inside
    // the limits, and time spent in Omega_2 (joint-level control).
    assert_eq!(metrics["completed"], true, "{metrics}");
    assert_eq!(metrics["diverged"], false, "{metrics}");
    assert_eq!(metrics["reached_singular"], true, "{metrics}");
    assert_eq!(metrics["torque_limit_hit"], false, "{metrics}");
    let min_gamma = metrics["min_abs_gamma"].as_array().unwrap();
    assert!(min_gamma[1].as_f64().unwrap() < 0.08, "gamma_i: {metrics}");
    assert!(min_gamma[2].as_f64().unwrap() < 0.03, "gamma_w: {metrics}");
    assert!(
        metrics["time_in_region_s"]["omega2"].as_f64().unwrap() > 0.0,
        "{metrics}"
    );
    // The run ends at rest on the path's end point (the reference rests there from 13.6 s).
    assert!(
        metrics["final_goal_error_m"].as_f64().unwrap() < 0.01,
        "{metrics}"
    );

    // The same metrics on disk, and the plots.
    let on_disk: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("metrics.json")).unwrap()).unwrap();
    assert_eq!(on_disk, metrics);
    for png in [
        "tracking.png",
        "error.png",
        "singular.png",
        "modes.png",
        "torques.png",
    ] {
        assert!(
            std::fs::metadata(out.join(png))
                .map(|m| m.len() > 10_000)
                .unwrap_or(false),
            "no plot {png}"
        );
    }
    // Everything armctl started has exited.
    let left = Command::new("pgrep")
        .args(["-f", &format!("instance {instance}")])
        .output()
        .unwrap();
    assert!(
        left.stdout.is_empty(),
        "processes left behind: {}",
        String::from_utf8_lossy(&left.stdout)
    );
}
