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
    // --json: stdout holds only the summary object, on one line; the progress drawn into
    // the pipe (stderr) is plain lines (docs/cli.md).
    let lines: Vec<&str> = stdout.lines().collect();
    assert_eq!(lines.len(), 1, "{stdout}");
    let printed: serde_json::Value = serde_json::from_str(lines[0]).expect("summary JSON line");
    assert_eq!(printed["trajectory_state"], "succeeded", "{stdout}");
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(
        !stderr.contains('\r') && !stderr.contains('\x1b'),
        "escape codes in the piped progress: {stderr:?}"
    );
    assert_eq!(summary["scenario"], "tan2004-boundary");
    // Tan, Xi & Wang (2004) Fig. 4, live (issue 16): the paper's whole line, reach =
    // boundary; the hybrid reaches |gamma_b| < mu_b, switches to joint level once and stays
    // there (the demo watches 2 s after the end), with torques inside the limits.
    assert_eq!(summary["reach"], "boundary", "{summary}");
    assert_eq!(summary["x_end_m"].as_f64(), Some(0.9), "{summary}");
    let mu_b = summary["mu_b_m"].as_f64().unwrap();
    assert!(
        summary["min_abs_gamma_b_m"].as_f64().unwrap() < mu_b,
        "{summary}"
    );
    assert!(
        summary["final_abs_gamma_b_m"].as_f64().unwrap() < mu_b,
        "{summary}"
    );
    assert!(
        summary["singularity_reached_s"].as_f64().is_some(),
        "{summary}"
    );
    assert_eq!(summary["joint_level_switches"], 1, "{summary}");
    assert_eq!(summary["switches_back_to_task_level"], 0, "{summary}");
    assert_eq!(summary["torques_within_limits"], true, "{summary}");
    // The residual to the unreachable goal is its geometric minimum (0.083 m), within 1 cm.
    let residual = summary["final_residual_to_goal_m"].as_f64().unwrap();
    let best = summary["geometric_minimum_residual_m"].as_f64().unwrap();
    assert!((best - 0.083).abs() < 0.002, "{summary}");
    assert!(
        residual >= best - 1e-3 && residual < best + 0.01,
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
