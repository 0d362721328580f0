//! The optional singular-value form of the variable damping (Chiaverini 1997, as quoted by
//! Tan, Xi & Wang 2004): λ(σ) = −(λ_max/σ_min) σ + λ_max. The hybrid controller with it still
//! reaches and stays at the boundary singularity within the torque limits.

use armd_core::control::tan2004::{DampingSource, HybridController};
use armd_core::model::puma560;
use armd_core::scenario::{run_with, scenario, RunConfig, ScenarioController};

#[test]
fn hybrid_with_singular_value_damping_reaches_the_boundary_singularity() {
    let m = puma560();
    let mut sc = scenario("tan2004-boundary", &m).unwrap();
    sc.params.damping_source = DampingSource::SingularValue;
    let mut c = HybridController::<6>::new(&sc.params);
    let mut max_lambda: f64 = 0.0;
    let run = run_with(
        &sc,
        &mut c,
        ScenarioController::Hybrid,
        &m,
        &m,
        &RunConfig::default(),
        |_, s| {
            max_lambda = max_lambda.max(s.diagnostics.lambda);
        },
    );
    let x = &run.metrics;
    assert!(x.completed && !x.torque_limit_hit, "{x:?}");
    assert!(x.final_abs_gamma[0] < 0.005, "{:?}", x.final_abs_gamma);
    assert_eq!(x.joint_level_switches, 1);
    // The damping was active (σ fell below σ_min before the switch to joint level) and
    // bounded by λ_max = 1.
    assert!(
        max_lambda > 0.0 && max_lambda <= 1.0,
        "max lambda {max_lambda}"
    );
}
