//! Issue 16 §4: the damped-least-squares failure the paper cites (Tan, Xi & Wang 2004,
//! Section 1, after Kirćanski et al.): a task path that demands motion along the direction
//! lost at the singularity. On the interior + wrist path (`tan2004-interior-wrist`) DLS
//! passes, because that path approaches the singular configuration along directions in the
//! range of J; here the wrist centre moves straight along the direction the interior
//! singularity loses (horizontal, along its offset from the joint-1 axis: at γ_i = 0 the wrist
//! centre is at its smallest distance |d3| from that axis, so no joint rate moves it that way)
//! into the singular configuration, and stays there.
//!
//! Claims (docs/tan2004.md, "The DLS case along the lost direction"): the hybrid controller
//! reaches γ_i ≈ 0 (joint level once, no switch back) with a residual at the goal well under a
//! millimetre and torques inside the limits; DLS alone does not reach the configuration (it
//! creeps: |γ_i| stays well above μ_i's share, several millimetres of residual) and does not
//! settle there either.

use armd_core::control::tan2004::Tan2004Params;
use armd_core::model::{puma560, JVec, RobotModel, SerialChain};
use armd_core::scenario::{
    run_scenario, RunConfig, Scenario, ScenarioController, ScenarioPath, ScenarioRun, Segment,
    INTERIOR_Q2,
};
use armd_core::trajectory::{solve_ik, IkConfig};
use nalgebra::{Isometry3, Matrix3x6, Translation3, Vector3};

/// The interior-singular configuration: wrist centre above the shoulder (γ_i = 0), wrist well
/// away from its singularity (s5 = sin(-0.8)), elbow away from the stretch.
fn q_star() -> JVec<6> {
    JVec::<6>::from([0.0, INTERIOR_Q2, -0.6, 0.0, -0.8, 0.0])
}

/// Distance the line runs along the lost direction, m.
const APPROACH: f64 = 0.12;

/// The unit direction the position Jacobian loses at `q` (left singular vector of the
/// smallest singular value), pointing away from the joint-1 axis.
fn lost_direction(m: &SerialChain<6>, q: &JVec<6>) -> (Vector3<f64>, f64) {
    let j = m.jacobian(q);
    let jp: Matrix3x6<f64> = j.fixed_rows::<3>(0).into_owned();
    let svd = (jp * jp.transpose()).symmetric_eigen();
    let k = svd.eigenvalues.imin();
    let mut u: Vector3<f64> = svd.eigenvectors.column(k).into_owned();
    let p = m.fk(q).translation.vector;
    if u.x * p.x + u.y * p.y < 0.0 {
        u = -u;
    }
    (u, svd.eigenvalues[k].max(0.0).sqrt())
}

fn lost_direction_scenario(m: &SerialChain<6>) -> Scenario {
    let goal = m.fk(&q_star());
    let (u, _) = lost_direction(m, &q_star());
    let start = Isometry3::from_parts(
        Translation3::from(goal.translation.vector + u * APPROACH),
        goal.rotation,
    );
    // Start on the same arm branch as q*, away from every singularity.
    let mut seed = q_star();
    seed[1] -= 0.3;
    let q0 = solve_ik(m, &start, &seed, &IkConfig::default()).expect("start reachable");
    Scenario {
        name: "tan2004-interior-lost-direction",
        description: "wrist centre along the direction lost at the interior singularity, into it",
        duration: 7.0,
        q0,
        path: ScenarioPath::new(&[Segment::Line {
            start,
            end: goal,
            t0: 0.5,
            t1: 4.5,
        }]),
        params: Tan2004Params::default(),
    }
}

fn run(m: &SerialChain<6>, kind: ScenarioController) -> ScenarioRun {
    run_scenario(
        &lost_direction_scenario(m),
        kind,
        m,
        m,
        &RunConfig::default(),
    )
}

#[test]
fn the_path_runs_along_the_lost_direction_into_the_interior_singularity() {
    let m = puma560();
    let q = q_star();
    let g = m.singular_conditions(&q).values;
    assert!(
        g[0].abs() > 0.25 && g[1].abs() < 1e-9 && g[2].abs() > 0.7,
        "{g:?}"
    );
    // Rank 2 in position at q*: the lost direction is horizontal, along the wrist centre's
    // offset from the joint-1 axis (|d3| = 0.15 m from it).
    let (u, sigma) = lost_direction(&m, &q);
    assert!(sigma < 1e-7, "smallest singular value {sigma}");
    let p = m.fk(&q).translation.vector;
    let radial = Vector3::new(p.x, p.y, 0.0).normalize();
    assert!(
        u.dot(&radial) > 0.999,
        "lost direction {u:?}, radial {radial:?}"
    );
    assert!((p.x.hypot(p.y) - 0.15005).abs() < 1e-4, "{p:?}");
    // The start is in Omega0 for all three conditions.
    let sc = lost_direction_scenario(&m);
    let g0 = m.singular_conditions(&sc.q0).values;
    let eps = sc.params.eps;
    assert!((0..3).all(|i| g0[i].abs() > eps[i]), "{g0:?}");
}

#[test]
fn hybrid_reaches_and_stays_where_dls_alone_cannot() {
    let m = puma560();
    let hybrid = run(&m, ScenarioController::Hybrid).metrics;
    let dls = run(&m, ScenarioController::Dls).metrics;
    let mu_i = Tan2004Params::default().mu[1];
    // Hybrid: reaches gamma_i ~ 0, one switch into joint level and none back, residual
    // under a millimetre, torques inside the limits.
    assert!(
        hybrid.completed && !hybrid.diverged,
        "{:?}",
        hybrid.abort_reason
    );
    assert!(
        hybrid.final_abs_gamma[1] < 0.005,
        "{:?}",
        hybrid.final_abs_gamma
    );
    assert_eq!(hybrid.joint_level_switches, 1);
    assert!(
        hybrid.final_goal_error_m < 1e-3,
        "{}",
        hybrid.final_goal_error_m
    );
    assert!(!hybrid.torque_limit_hit, "{:?}", hybrid.max_abs_torque);
    // DLS alone: never reaches the singular configuration, stays short of it by millimetres.
    assert!(dls.completed && !dls.diverged, "{:?}", dls.abort_reason);
    assert!(
        dls.min_abs_gamma[1] > 0.5 * mu_i,
        "DLS got to gamma_i = {}",
        dls.min_abs_gamma[1]
    );
    assert!(
        dls.final_goal_error_m > 5.0 * hybrid.final_goal_error_m.max(1e-4),
        "DLS residual {} vs hybrid {}",
        dls.final_goal_error_m,
        hybrid.final_goal_error_m
    );
}
