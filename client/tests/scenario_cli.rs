//! `armctl scenario`: exit codes, JSON keys, output files and error messages.

mod support;
use support::armctl;

#[test]
fn run_writes_metrics_and_plots_and_prints_the_metrics_as_json() {
    let dir = std::env::temp_dir().join(format!("armctl-scenario-cli-{}", std::process::id()));
    let out = dir.to_str().unwrap();
    let (code, stdout, stderr) = armctl(&[
        "scenario",
        "run",
        "tan2004-boundary",
        "--out",
        out,
        "--json",
    ]);
    assert_eq!(code, 0, "{stderr}");
    let m: serde_json::Value = serde_json::from_str(&stdout).expect("JSON on stdout");
    for key in [
        "diverged",
        "reached_singular",
        "torque_limit_hit",
        "max_abs_torque",
        "max_position_error_m",
        "final_position_error_m",
        "switches",
        "time_in_region_s",
    ] {
        assert!(m.get(key).is_some(), "missing {key} in {stdout}");
    }
    assert_eq!(m["controller"], "hybrid");
    assert_eq!(m["diverged"], false);
    assert_eq!(m["reached_singular"], true);
    assert_eq!(m["max_abs_torque"].as_array().unwrap().len(), 6);
    for k in ["omega0", "omega1", "omega2"] {
        assert!(m["time_in_region_s"][k].as_f64().unwrap() > 0.0);
    }
    let file: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("metrics.json")).unwrap()).unwrap();
    assert_eq!(file, m);
    for png in [
        "tracking.png",
        "error.png",
        "singular.png",
        "modes.png",
        "torques.png",
    ] {
        let bytes = std::fs::read(dir.join(png)).unwrap_or_else(|e| panic!("{png}: {e}"));
        assert_eq!(&bytes[1..4], b"PNG", "{png}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bad_names_and_live_are_errors_with_exit_code_1() {
    let (code, _, stderr) = armctl(&["scenario", "run", "nope"]);
    assert_eq!(code, 1);
    assert!(
        stderr.contains(
            "unknown scenario \"nope\" (known: tan2004-boundary, tan2004-interior-wrist, \
             sharifi2015-rest, sharifi2015-exercise, sharifi2015-noise, soltanpour2009-circle, \
             kazerooni1990-wall, hyriso-circle, hyriso-circle-disturbed, hyriso-obstacles, \
             hyriso-joint-limits)"
        ),
        "{stderr}"
    );
    let (code, _, stderr) = armctl(&["scenario", "run", "tan2004-boundary", "--controller", "pid"]);
    assert_eq!(code, 1);
    assert!(
        stderr.contains(
            "unknown controller \"pid\" for --controller (known: hybrid, task, dls, joint)"
        ),
        "{stderr}"
    );
    // --live checks its arguments before starting any process (the live run itself is the
    // process test tests/tests/scenario_live.rs).
    let (code, _, stderr) = armctl(&["scenario", "run", "nope", "--live"]);
    assert_eq!(code, 1);
    assert!(stderr.contains("unknown scenario \"nope\""), "{stderr}");
}

#[test]
fn list_names_both_scenarios() {
    let (code, stdout, _) = armctl(&["scenario", "list"]);
    assert_eq!(code, 0);
    assert!(stdout.contains("tan2004-boundary") && stdout.contains("tan2004-interior-wrist"));
}
