//! `armctl demo` as the README runs it (realtime mode, child processes started by armctl),
//! on its own instance: the trajectory succeeds, the summary and the plot are written, and
//! the children are gone afterwards.

use std::process::{Command, Stdio};

use armd_tests::{bin, unique_instance};

#[test]
fn the_demo_runs_end_to_end_and_cleans_up() {
    let instance = unique_instance("demo");
    let out = std::env::temp_dir()
        .join("armd-tests")
        .join(format!("{instance}-demo"));
    let run = Command::new(bin("armctl"))
        .args(["--instance", &instance, "demo", "--json", "--out"])
        .arg(&out)
        .stdin(Stdio::null())
        .output()
        .expect("running armctl demo");
    let stdout = String::from_utf8_lossy(&run.stdout);
    let summary: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(out.join("summary.json")).unwrap_or_else(|e| {
            panic!(
                "no summary ({e}); stdout:\n{stdout}\nstderr:\n{}",
                String::from_utf8_lossy(&run.stderr)
            )
        }),
    )
    .unwrap();
    assert_eq!(run.status.code(), Some(0), "{summary}");
    assert_eq!(summary["trajectory_state"], "succeeded", "{summary}");
    assert_eq!(summary["scenario"], "tan2004-boundary");
    // The arm was driven toward the boundary singularity: |gamma_b| fell from 0.36 m at the
    // start into the hybrid controller's Omega_1 (eps_b = 0.25 m).
    assert!(
        summary["min_abs_gamma_b_m"].as_f64().unwrap() < 0.25,
        "{summary}"
    );
    assert!(
        summary["boundary_region_switches"].as_u64().unwrap() >= 1,
        "{summary}"
    );
    assert!(
        std::fs::metadata(out.join("demo.png"))
            .map(|m| m.len() > 10_000)
            .unwrap_or(false),
        "no plot"
    );
    // Everything the demo started has exited.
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
