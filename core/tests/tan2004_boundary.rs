//! Tan, Xi & Wang (2004), Fig. 4: the line along x into the stretched arm. Claims:
//! the hybrid controller reaches and stays at the boundary singularity with torques inside
//! the limits; pure task-level control saturates / runs away there; damped least squares
//! alone does not reach the singular configuration.

use armd_core::model::{puma560, JVec, RobotModel, SerialChain};
use armd_core::scenario::{run_scenario, scenario, RunConfig, ScenarioController, ScenarioRun};

fn run(kind: ScenarioController) -> (SerialChain<6>, ScenarioRun) {
    let m = puma560();
    let sc = scenario("tan2004-boundary", &m).unwrap();
    let run = run_scenario(&sc, kind, &m, &m, &RunConfig::default());
    (m, run)
}

/// Distance from the path's end point to the closest point the wrist centre can reach: the
/// smallest residual any controller can achieve (the end point is beyond full stretch).
fn geometric_residual(m: &SerialChain<6>) -> f64 {
    let sc = scenario("tan2004-boundary", m).unwrap();
    let goal = sc
        .path
        .task_reference(m, sc.path.end_time())
        .pose
        .translation
        .vector;
    let stretched = JVec::<6>::from([0.0, 0.0, -(0.4318f64).atan2(0.0203), 0.0, 0.0, 0.0]);
    assert!(m.singular_conditions(&stretched).values[0].abs() < 1e-12);
    armd_core::scenario::tan2004::boundary_geometric_minimum(m, &goal)
}

#[test]
fn hybrid_reaches_and_stays_at_the_boundary_singularity_within_torque_limits() {
    let (m, run) = run(ScenarioController::Hybrid);
    let x = &run.metrics;
    assert!(x.completed && !x.diverged, "{:?}", x.abort_reason);
    assert!(x.reached_singular, "never got below mu_b");
    // Reaches: ends with the elbow within ~0.7 degrees of straight (|gamma_b| = d4 sin(angle)).
    assert!(
        x.final_abs_gamma[0] < 0.005,
        "final |gamma_b| = {}",
        x.final_abs_gamma[0]
    );
    // Stays: one switch into joint level and none back out.
    assert_eq!(x.joint_level_switches, 1);
    let last = run.trace.last().unwrap();
    assert_eq!(last.diagnostics.ms2, 1.0);
    assert!(!x.torque_limit_hit, "max torques {:?}", x.max_abs_torque);
    for i in 0..6 {
        assert!(
            x.max_abs_torque[i] < x.torque_limits[i],
            "joint {}: {}",
            i + 1,
            x.max_abs_torque[i]
        );
    }
    // The residual is the geometric one: the arm points at the unreachable end point.
    let best = geometric_residual(&m);
    assert!(
        (x.final_position_error_m - best).abs() < 0.005,
        "residual {} vs geometric {best}",
        x.final_position_error_m
    );
}

#[test]
fn task_level_control_saturates_near_the_boundary_singularity() {
    let (_, run) = run(ScenarioController::Task);
    let x = &run.metrics;
    assert!(x.torque_limit_hit, "u_t stayed inside the torque limits");
    let t_hit = x.torque_limit_hit_at_s.unwrap();
    let at_hit = run.trace.iter().find(|s| s.t >= t_hit).unwrap();
    // The saturation happens near the singularity (inside the outer threshold eps_b) ...
    assert!(
        at_hit.gamma[0].abs() < 0.25,
        "gamma_b at first saturation {:?}",
        at_hit.gamma
    );
    // ... with torque demands orders of magnitude above the limits, and the arm is lost.
    assert!(x
        .max_abs_torque
        .iter()
        .zip(&x.torque_limits)
        .any(|(t, l)| *t > 100.0 * l));
    assert!(
        x.diverged || x.max_position_error_m > 0.2,
        "max error {}",
        x.max_position_error_m
    );
}

#[test]
fn damped_least_squares_alone_does_not_reach_the_stretched_arm() {
    let (_, hybrid) = run(ScenarioController::Hybrid);
    let (_, dls) = run(ScenarioController::Dls);
    let x = &dls.metrics;
    assert!(x.completed && !x.torque_limit_hit);
    let g_dls = x.final_abs_gamma[0];
    let g_hybrid = hybrid.metrics.final_abs_gamma[0];
    assert!(
        g_dls > 0.02 && g_dls > 2.5 * g_hybrid,
        "dls |gamma_b| {g_dls} vs hybrid {g_hybrid}"
    );
    // The approach has stalled (it creeps, it does not converge): over the last 2 s |gamma_b|
    // moved by less than 0.002 while still 0.02 away.
    let n = dls.trace.len();
    let two_s_ago = dls.trace[n - 2000].gamma[0].abs();
    assert!((two_s_ago - g_dls).abs() < 0.002, "{two_s_ago} -> {g_dls}");
    // Its residual task error is larger than the hybrid's.
    assert!(x.final_position_error_m > hybrid.metrics.final_position_error_m);
}
