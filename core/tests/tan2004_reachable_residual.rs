//! Issue 16 §3: the residual at rest at a reachable goal in Ω1 (the live demo's former
//! 12 mm at the end of the line cut at x = 0.808 m, 3.5 mm short of full stretch).
//! Measured offline with the same controller, plant model and line as the live run.

use armd_core::model::{puma560, ChainPerturbation, JVec, SerialChain};
use armd_core::scenario::tan2004::build;
use armd_core::scenario::{
    find_scenario, run_scenario, scenario_params, RunConfig, ScenarioController, ScenarioMetrics,
};

fn run(plant: &SerialChain<6>, kind: ScenarioController, sets: &[&str]) -> ScenarioMetrics {
    let s = find_scenario("tan2004-boundary").unwrap();
    let params = scenario_params(s, sets).unwrap();
    let sc = build("tan2004-boundary", plant, &params).unwrap();
    run_scenario(&sc, kind, plant, plant, &RunConfig::default()).metrics
}

fn frictionless() -> SerialChain<6> {
    puma560()
        .perturbed(&ChainPerturbation {
            friction: JVec::<6>::repeat(1e-9),
            ..ChainPerturbation::default()
        })
        .unwrap()
}

/// The live demo's 12.2 mm (the line cut at x = 0.808 m) is reproduced offline: 11.8 mm, the
/// arm at rest in Ω1 (|γ_b| = 0.159) and never in Ω2, identically under `hybrid` and `dls`.
/// With the plant's and the model's friction scaled to 1e-9 the same run ends at 0.0 mm
/// (hybrid, entering Ω2) and 2.2 mm (dls, still creeping): the residual is Coulomb friction
/// at rest against the damped task-space stiffness `D J# KPx` (the friction feed-forward is
/// evaluated at the desired joint velocity, 0 at rest, so nothing cancels the static friction;
/// near the boundary the damping shrinks J#'s gain along the near-singular direction), not the
/// plant's integration and not the damping schedule alone.
#[test]
fn regression_the_residual_at_a_reachable_goal_in_omega1_is_coulomb_friction_at_rest() {
    let m = puma560();
    let cut = &["x_end=0.808"][..];
    let eps_b = 0.25;
    for kind in [ScenarioController::Hybrid, ScenarioController::Dls] {
        let with = run(&m, kind, cut);
        assert!(with.completed && !with.diverged);
        assert!(
            with.final_goal_error_m > 0.010 && with.final_goal_error_m < 0.014,
            "{}: {}",
            kind.name(),
            with.final_goal_error_m
        );
        assert!(with.final_abs_gamma[0] > 0.1 && with.final_abs_gamma[0] < eps_b);
        assert_eq!(with.time_in_region_s.omega2, 0.0);
    }
    let hybrid = run(&frictionless(), ScenarioController::Hybrid, cut);
    assert!(
        hybrid.final_goal_error_m < 1e-4,
        "{}",
        hybrid.final_goal_error_m
    );
    let dls = run(&frictionless(), ScenarioController::Dls, cut);
    assert!(dls.final_goal_error_m < 0.004, "{}", dls.final_goal_error_m);
}
