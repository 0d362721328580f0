//! Tan, Xi & Wang (2004), Fig. 5: interior and wrist singularities reached together at
//! t = 8 s and left around t = 12 s. Claims: the hybrid controller goes into, stays at and
//! leaves the double singularity with torques inside the limits, no divergence and no
//! chattering; pure task-level control saturates there.

use armd_core::model::puma560;
use armd_core::scenario::{run_scenario, scenario, RunConfig, ScenarioController, ScenarioRun};

fn run(kind: ScenarioController) -> ScenarioRun {
    let m = puma560();
    let sc = scenario("tan2004-interior-wrist", &m).unwrap();
    run_scenario(&sc, kind, &m, &m, &RunConfig::default())
}

#[test]
fn hybrid_passes_through_the_double_interior_and_wrist_singularity() {
    let run = run(ScenarioController::Hybrid);
    let x = &run.metrics;
    assert!(x.completed && !x.diverged, "{:?}", x.abort_reason);
    // Both singularities were reached (|gamma| below mu_i = 0.08 and mu_w = 0.03) ...
    assert!(
        x.min_abs_gamma[1] < 0.08 && x.min_abs_gamma[2] < 0.03,
        "min |gamma| {:?}",
        x.min_abs_gamma
    );
    // ... at the same time, while the reference rests there (8 s to 11 s).
    let at_rest = run.trace.iter().find(|s| s.t >= 10.0).unwrap();
    let g = at_rest.gamma;
    assert!(
        g[1].abs() < 0.08 && g[2].abs() < 0.03,
        "gamma at t = 10 s: {g:?}"
    );
    // ... and left again: every condition outside its outer threshold at the end.
    let eps = [0.25, 0.15, 0.15];
    assert!(
        (0..3).all(|i| x.final_abs_gamma[i] > eps[i]),
        "final |gamma| {:?}",
        x.final_abs_gamma
    );
    assert!(
        x.final_position_error_m < 1e-3,
        "final error {}",
        x.final_position_error_m
    );
    // Torques inside the PUMA's limits throughout.
    assert!(!x.torque_limit_hit, "max torques {:?}", x.max_abs_torque);
    // One crossing: into joint level once and out once (the dwell band prevents chattering).
    assert_eq!(x.joint_level_switches, 2);
    let entries: Vec<f64> = run
        .trace
        .windows(2)
        .filter(|w| w[0].diagnostics.ms2 != w[1].diagnostics.ms2)
        .map(|w| w[1].t)
        .collect();
    assert!(
        entries[0] < 8.0 && entries[1] > 11.0 && entries[1] < 13.0,
        "switch times {entries:?}"
    );
}

#[test]
fn task_level_control_saturates_at_the_double_singularity() {
    let run = run(ScenarioController::Task);
    let x = &run.metrics;
    assert!(x.torque_limit_hit, "u_t stayed inside the torque limits");
    // Saturation happens while some condition is inside its outer threshold.
    let eps = [0.25, 0.15, 0.15];
    let saturated_near_singularity = run.trace.iter().any(|s| {
        let g = s.gamma;
        let saturated = (0..6).any(|i| s.tau_cmd[i].abs() > x.torque_limits[i]);
        saturated && (0..3).any(|i| g[i].abs() < eps[i])
    });
    assert!(saturated_near_singularity);
    let saturated_far = run.trace.iter().any(|s| {
        let g = s.gamma;
        let saturated = (0..6).any(|i| s.tau_cmd[i].abs() > x.torque_limits[i]);
        saturated && (0..3).all(|i| g[i].abs() > eps[i])
    });
    assert!(
        !saturated_far,
        "u_t also saturated away from every singularity"
    );
    assert!(x
        .max_abs_torque
        .iter()
        .zip(&x.torque_limits)
        .any(|(t, l)| *t > 10.0 * l));
}
