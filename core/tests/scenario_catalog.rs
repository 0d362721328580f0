//! The scenario catalogue: every scenario's declarations hold (unique keys, defaults that
//! round-trip, the metrics it declares are exactly the keys it emits, in order; a primary
//! series of one value per sample), parameters reach the run, and the Tan 2004 scenarios'
//! defaults are the historical ones bit for bit.

use armd_core::model::puma560;
use armd_core::scenario::tan2004::build;
use armd_core::scenario::{
    describe, find_scenario, run_scenario, scenario, scenario_params, RunConfig, RunRequest,
    ScenarioController, ScenarioError, SCENARIOS,
};

fn short() -> RunConfig {
    RunConfig {
        duration: Some(0.3),
        ..RunConfig::default()
    }
}

#[test]
fn every_scenario_declares_what_it_emits() {
    for s in SCENARIOS {
        let info = s.info();
        let table = s.parameters();
        table
            .check()
            .unwrap_or_else(|e| panic!("{}: {e}", info.name));
        assert!(!info.controllers.is_empty(), "{}", info.name);
        assert!(
            table.spec("duration").is_some(),
            "{}: no duration",
            info.name
        );
        let params = table.defaults();
        for controller in info.controllers {
            let report = s
                .run(&RunRequest {
                    controller,
                    params: &params,
                    config: short(),
                })
                .unwrap_or_else(|e| panic!("{} {controller}: {e}", info.name));
            let json = report.metrics.to_json_value().unwrap();
            let emitted: Vec<&str> = json
                .as_object()
                .unwrap()
                .keys()
                .map(String::as_str)
                .collect();
            let mut declared: Vec<&str> = info.metrics.iter().map(|m| m.key).collect();
            declared.sort_unstable();
            assert_eq!(emitted, declared, "{} {controller}", info.name);
            // Field order of the text form is the declaration order.
            let text = report.metrics.to_json_text(false).unwrap();
            let mut at = 0;
            for m in info.metrics {
                let pos = text[at..]
                    .find(&format!("\"{}\":", m.key))
                    .unwrap_or_else(|| panic!("{}: {} out of order", info.name, m.key));
                at += pos;
            }
            assert_eq!(report.t.len(), report.primary.len());
            assert_eq!(report.t.len(), 300);
            assert_eq!(report.controller, *controller);
            assert!(!report.summary.is_empty() && !report.figures.is_empty());
            for f in &report.figures {
                for p in &f.panels {
                    for series in &p.series {
                        assert_eq!(series.values.len(), report.t.len(), "{}", f.file);
                    }
                }
            }
        }
        let shown = describe(*s);
        assert_eq!(shown["name"], info.name);
        assert_eq!(shown["default_controller"], info.controllers[0]);
        assert_eq!(
            shown["parameters"].as_array().unwrap().len(),
            table.specs().len()
        );
    }
}

#[test]
fn tan_defaults_are_the_historical_scenarios() {
    let m = puma560();
    for name in ["tan2004-boundary", "tan2004-interior-wrist"] {
        let s = find_scenario(name).unwrap();
        let built = build(name, &m, &s.parameters().defaults()).unwrap();
        let old = scenario(name, &m).unwrap();
        assert_eq!(built.q0, old.q0);
        assert_eq!(built.path, old.path);
        assert_eq!(built.params, old.params);
        assert_eq!(built.duration, old.duration);
    }
}

/// Pinned numbers of the default boundary run (hybrid), exact: the generic closed loop and the
/// parameter tables must not change the Tan scenarios' results. If a deliberate change to the
/// Tan controllers moves them, update the values and say why in the commit.
#[test]
fn regression_tan2004_boundary_hybrid_numbers_are_unchanged() {
    let m = puma560();
    let sc = scenario("tan2004-boundary", &m).unwrap();
    let run = run_scenario(
        &sc,
        ScenarioController::Hybrid,
        &m,
        &m,
        &RunConfig::default(),
    );
    let x = &run.metrics;
    assert_eq!(run.trace.len(), 7000);
    assert_eq!(x.switches, 2);
    assert_eq!(x.joint_level_switches, 1);
    assert_eq!(
        x.final_position_error_m.to_bits(),
        PINNED_FINAL_POSITION_ERROR.to_bits(),
        "{}",
        x.final_position_error_m
    );
    assert_eq!(
        x.max_abs_torque[1].to_bits(),
        PINNED_MAX_TORQUE_2.to_bits(),
        "{}",
        x.max_abs_torque[1]
    );
}

// From `armctl scenario run tan2004-boundary --json` before the catalogue existed.
const PINNED_FINAL_POSITION_ERROR: f64 = 0.08252732235628676;
const PINNED_MAX_TORQUE_2: f64 = 50.81187733439525;

#[test]
fn parameters_reach_the_run() {
    let s = find_scenario("tan2004-boundary").unwrap();
    // A line that stays inside the workspace never reaches the boundary singularity.
    let params = scenario_params(s, &["x_end=0.78", "duration=5"]).unwrap();
    let report = s
        .run(&RunRequest {
            controller: "hybrid",
            params: &params,
            config: RunConfig::default(),
        })
        .unwrap();
    let m = report.metrics.to_json_value().unwrap();
    assert_eq!(m["reached_singular"], false, "{m}");
    assert_eq!(m["duration_s"], 5.0);
    assert_eq!(report.t.len(), 5000);
    // Gains reach the controller: a joint run with softer KPq tracks worse.
    let stiff = scenario_params(s, &["duration=2"]).unwrap();
    let soft = scenario_params(s, &["duration=2", "kp_q=50", "kv_q=14"]).unwrap();
    let err = |p| {
        let r = s
            .run(&RunRequest {
                controller: "joint",
                params: p,
                config: RunConfig::default(),
            })
            .unwrap();
        r.metrics.to_json_value().unwrap()["max_position_error_m"]
            .as_f64()
            .unwrap()
    };
    assert!(
        err(&soft) > 2.0 * err(&stiff),
        "{} vs {}",
        err(&soft),
        err(&stiff)
    );
}

#[test]
fn inconsistent_and_unknown_parameters_are_named() {
    let s = find_scenario("tan2004-interior-wrist").unwrap();
    let e = scenario_params(s, &["kp_q=1,2"]).unwrap_err();
    assert_eq!(
        e.to_string(),
        "scenario tan2004-interior-wrist: parameter kp_q = \"1,2\": expected 6 comma-separated \
         numbers (one per joint) or one for all, each >= 0 (1/s^2)"
    );
    let p = scenario_params(s, &["t_leave=14"]).unwrap();
    let e = build("tan2004-interior-wrist", &puma560(), &p).unwrap_err();
    assert_eq!(
        e.to_string(),
        "scenario tan2004-interior-wrist: t_leave (14) must be before t_out (13.6)"
    );
    let p = scenario_params(s, &["delta=0.2,0.04,0.04"]).unwrap();
    let e = build("tan2004-interior-wrist", &puma560(), &p).unwrap_err();
    assert!(matches!(e, ScenarioError::Tan2004 { .. }), "{e}");
    assert!(e
        .to_string()
        .starts_with("scenario tan2004-interior-wrist: tan2004 thresholds"));
    let e = s
        .run(&RunRequest {
            controller: "pid",
            params: &s.parameters().defaults(),
            config: short(),
        })
        .unwrap_err();
    assert_eq!(
        e.to_string(),
        "unknown controller \"pid\" (known: hybrid, task, dls, joint)"
    );
    let e = find_scenario("nope").err().unwrap();
    assert_eq!(
        e.to_string(),
        "unknown scenario \"nope\" (known: tan2004-boundary, tan2004-interior-wrist, \
         sharifi2015-rest, sharifi2015-exercise, sharifi2015-noise, soltanpour2009-circle, \
         kazerooni1990-wall, hyriso-circle, hyriso-circle-disturbed, hyriso-obstacles, \
         hyriso-joint-limits)"
    );
}
