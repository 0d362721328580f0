//! `armctl scenario show/list --json`, `run --set`, and `sweep`: keys, units, defaults, the
//! parameters reaching the run, the one-line errors, the sweep's JSON lines and plot.

mod support;
use support::armctl;

fn temp(name: &str) -> std::path::PathBuf {
    std::env::temp_dir().join(format!("armctl-{name}-{}", std::process::id()))
}

#[test]
fn show_lists_keys_units_defaults_and_docs() {
    let (code, out, err) = armctl(&["scenario", "show", "tan2004-boundary", "--json"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["robot"], "puma560");
    assert_eq!(v["default_controller"], "hybrid");
    assert_eq!(v["primary_series"]["key"], "position_error");
    let params = v["parameters"].as_array().unwrap();
    let get = |k: &str| params.iter().find(|p| p["key"] == k).unwrap().clone();
    let d = get("duration");
    assert_eq!(
        (d["unit"].as_str(), d["default"].as_f64()),
        (Some("s"), Some(7.0))
    );
    assert_eq!(d["kind"], "number");
    assert!(!d["doc"].as_str().unwrap().is_empty());
    let kp = get("kp_q");
    assert_eq!(kp["kind"], "per_joint");
    assert_eq!(kp["length"], 6);
    assert_eq!(kp["default"][0], 2400.0);
    assert_eq!(get("damping")["choices"][1], "singular_value");
    assert!(v["metrics"]
        .as_array()
        .unwrap()
        .iter()
        .any(|m| m["key"] == "max_position_error_m" && m["unit"] == "m"));
    let (code, out, _) = armctl(&["scenario", "show", "tan2004-interior-wrist"]);
    assert_eq!(code, 0);
    assert!(out.contains("t_arrive = 8 s"), "{out}");
}

#[test]
fn list_json_names_every_scenario() {
    let (code, out, _) = armctl(&["scenario", "list", "--json"]);
    assert_eq!(code, 0);
    // One object per line.
    let rows: Vec<serde_json::Value> = out
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    let names: Vec<&str> = rows.iter().map(|s| s["name"].as_str().unwrap()).collect();
    assert_eq!(
        names,
        [
            "tan2004-boundary",
            "tan2004-interior-wrist",
            "sharifi2015-rest",
            "sharifi2015-exercise",
            "sharifi2015-noise",
            "soltanpour2009-circle",
            "kazerooni1990-wall",
            "hyriso-circle",
            "hyriso-circle-disturbed",
            "hyriso-obstacles",
            "hyriso-joint-limits"
        ]
    );
    assert_eq!(rows[1]["duration_s"], 15.0);
}

#[test]
fn set_values_reach_the_run() {
    let (code, out, err) = armctl(&[
        "scenario",
        "run",
        "tan2004-boundary",
        "--set",
        "x_end=0.78",
        "--set",
        "duration=4",
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let m: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(m["duration_s"], 4.0);
    assert_eq!(m["reached_singular"], false);
}

#[test]
fn bad_assignments_are_one_line_errors_with_exit_1() {
    let cases: [(&[&str], &str); 5] = [
        (
            &["scenario", "run", "tan2004-boundary", "--set", "x_end"],
            "armctl: scenario tan2004-boundary: --set \"x_end\": expected KEY=VALUE\n",
        ),
        (
            &["scenario", "run", "tan2004-boundary", "--set", "duration=-2"],
            "armctl: scenario tan2004-boundary: parameter duration = \"-2\": expected a number > 0 (s)\n",
        ),
        (
            &["scenario", "run", "tan2004-boundary", "--set", "eps=1,2"],
            "armctl: scenario tan2004-boundary: parameter eps = \"1,2\": expected 3 comma-separated numbers, each > 0 (m, m, 1)\n",
        ),
        (
            &["scenario", "run", "tan2004-boundary", "--set", "damping=svd"],
            "armctl: scenario tan2004-boundary: parameter damping = \"svd\": expected one of singular_condition, singular_value\n",
        ),
        (
            &["scenario", "show", "nope"],
            "armctl: unknown scenario \"nope\" (known: tan2004-boundary, tan2004-interior-wrist, \
             sharifi2015-rest, sharifi2015-exercise, sharifi2015-noise, soltanpour2009-circle, \
             kazerooni1990-wall, hyriso-circle, hyriso-circle-disturbed, hyriso-obstacles, \
             hyriso-joint-limits)\n",
        ),
    ];
    for (args, message) in cases {
        let (code, out, err) = armctl(args);
        assert_eq!(code, 1, "{args:?}");
        assert_eq!(err, message, "{args:?}");
        assert!(out.is_empty(), "{args:?}: {out}");
    }
    let (code, _, err) = armctl(&[
        "scenario",
        "run",
        "tan2004-boundary",
        "--set",
        "speed=1",
        "--live",
    ]);
    assert_eq!(code, 1);
    assert!(
        err.contains("unknown parameter \"speed\" (known: duration, x_start"),
        "{err}"
    );
}

#[test]
fn sweep_runs_every_combination_and_draws_one_comparison() {
    let dir = temp("sweep");
    let out = dir.to_str().unwrap();
    let (code, stdout, stderr) = armctl(&[
        "scenario",
        "sweep",
        "tan2004-boundary",
        "--set",
        "x_end=0.78,0.9",
        "--set",
        "duration=3,4",
        "--json",
        "--out",
        out,
    ]);
    assert_eq!(code, 0, "{stderr}");
    let lines: Vec<serde_json::Value> = stdout
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), 4);
    assert_eq!(lines[1]["label"], "x_end=0.78, duration=4");
    assert_eq!(lines[1]["parameters"]["duration"], 4.0);
    assert_eq!(lines[1]["metrics"]["duration_s"], 4.0);
    assert_eq!(lines[0]["metrics"]["reached_singular"], false);
    assert_eq!(lines[3]["metrics"]["reached_singular"], true);
    let file = std::fs::read_to_string(dir.join("sweep.jsonl")).unwrap();
    assert_eq!(file, stdout);
    let png = std::fs::read(dir.join("position_error.png")).unwrap();
    assert_eq!(&png[1..4], b"PNG");
    assert!(dir.join("run-04/metrics.json").exists());
    std::fs::remove_dir_all(&dir).unwrap();

    // Element-wise: two runs; mismatched lists are refused before any run.
    let dir = temp("zip");
    let out = dir.to_str().unwrap();
    let (code, stdout, _) = armctl(&[
        "scenario",
        "sweep",
        "tan2004-boundary",
        "--zip",
        "--set",
        "x_end=0.78,0.9",
        "--set",
        "duration=3,4",
        "--json",
        "--out",
        out,
    ]);
    assert_eq!(code, 0);
    assert_eq!(stdout.lines().count(), 2);
    let (code, _, err) = armctl(&[
        "scenario",
        "sweep",
        "tan2004-boundary",
        "--zip",
        "--set",
        "x_end=0.78,0.9",
        "--set",
        "duration=3,4,5",
        "--out",
        out,
    ]);
    assert_eq!(code, 1);
    assert_eq!(
        err,
        "armctl: scenario tan2004-boundary: --zip: x_end has 2 values but duration has 3\n"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
