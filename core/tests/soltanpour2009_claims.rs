//! The claims of Soltanpour & Shafiei (2009) on the circle (spec §4, S1–S10), offline. The
//! project configuration unless stated: vertical plane, T_d = [50, 10] sin(t) N m, estimate
//! 0.9 × the true elbow (lengths included), R2 (unit vector, φ = 0.02), α = 20, λ = k = 1,
//! 1 ms, 5 s. The paper's absolute figures (10 mm, 1.5 mm, < 40 N m) are not asserted: see
//! docs/soltanpour2009.md (spec §3.3).

use armd_core::control::soltanpour2009::{BacksteppingParams, Law};
use armd_core::scenario::soltanpour2009::{circle_setup, metrics, CircleMetrics, CIRCLE};
use armd_core::scenario::soltanpour2009_run::{run_circle, CircleRun, CircleSetup};
use armd_core::scenario::ScenarioDefinition;

fn run(setup: &CircleSetup) -> (CircleRun, CircleMetrics) {
    let r = run_circle(setup).unwrap();
    let m = metrics(setup, &r);
    assert!(m.completed, "{}: {:?}", m.controller, m.abort_reason);
    (r, m)
}

fn paper(law: Law) -> (CircleRun, CircleMetrics) {
    run(&CircleSetup::paper(law))
}

/// Max of the task error over `[from, to)` s.
fn window_max(r: &CircleRun, from: f64, to: f64) -> f64 {
    r.t.iter()
        .zip(&r.task_error)
        .filter(|(t, _)| **t >= from && **t < to)
        .map(|(_, e)| *e)
        .fold(0.0, f64::max)
}

/// S1: joint-space control (25) with q_d from the estimated inverse kinematics is clearly
/// worse in task space than the task-space law (28): over [4, 5] s at least 5× and ≥ 5 mm.
#[test]
fn s1_joint_space_control_is_clearly_worse_in_task_space_under_uncertain_kinematics() {
    let (joint, mj) = paper(Law::Joint);
    let (task, mt) = paper(Law::Task);
    let (ej, et) = (window_max(&joint, 4.0, 5.0), window_max(&task, 4.0, 5.0));
    assert!(ej >= 5.0 * et && ej >= 0.005, "joint {ej} m, task {et} m");
    // S2 (report): the paper's Fig. 3 shows 10 mm; the 0.9-scaled lengths map to 94–200 mm.
    eprintln!(
        "S2 joint max [1, 5] s {:.4} m (paper 0.010 m); task {:.4} m",
        mj.max_task_error_m, mt.max_task_error_m
    );
}

/// S3: the task-space law converges: for t in [1, 5] s the error stays under the designed
/// envelope 1.5 ‖e(0)‖ e^{−λt} + 1.5 φ η̄/(αλ) (η̄ = 6 m/s², spec §3.3.5), and the maxima
/// over successive 0.5 s windows after 1 s do not grow (5 % tolerance). R1 is reported (its
/// residual is ≈ η/22: it cannot converge under a 50 N m disturbance).
#[test]
fn s3_task_space_law_converges_inside_the_designed_envelope() {
    let s = CircleSetup::paper(Law::Task);
    let (r, m) = run(&s);
    let p = &s.params;
    let e0 = m.initial_task_error_m;
    for (t, e) in r.t.iter().zip(&r.task_error) {
        if *t >= 1.0 {
            let bound = 1.5 * e0 * (-p.lambda * t).exp() + 1.5 * p.phi * 6.0 / (p.alpha * p.lambda);
            assert!(*e <= bound, "t = {t}: {e} m > envelope {bound} m");
        }
    }
    let maxima: Vec<f64> = (0..8)
        .map(|i| window_max(&r, 1.0 + 0.5 * i as f64, 1.5 + 0.5 * i as f64))
        .collect();
    for w in maxima.windows(2) {
        assert!(w[1] <= 1.05 * w[0], "window maxima {maxima:?}");
    }
    let mut r1 = CircleSetup::paper(Law::Task);
    r1.params.robust = "linear".into();
    let (_, m1) = run(&r1);
    // The variant starting on the circle (no initial error) shows the claim directly.
    let table = CIRCLE.parameters();
    let on = circle_setup(
        "backstepping-task",
        &table.apply(&["start_on_circle=true"]).unwrap(),
    )
    .unwrap();
    let (_, mo) = run(&on);
    eprintln!(
        "S3 R2 final {:.4} m, last second {:.4} m; R1 last second {:.4} m (spec: ≈ 0.17 m); \
         R2 from the circle: max [1, 5] s {:.4} m",
        m.final_task_error_m,
        m.max_task_error_last_second_m,
        m1.max_task_error_last_second_m,
        mo.max_task_error_m
    );
}

/// S4: the command stays within the configured limits [400, 150] N m after 0.5 s (the
/// paper's "under 40 N m" cannot hold with gravity and T_d1 = 50 N m; reported).
#[test]
fn s4_task_space_torques_stay_within_the_limits_after_the_start() {
    let (_, m) = paper(Law::Task);
    assert!(!m.torque_limit_hit, "{:?}", m.torque_limit_hit_at_s);
    // The calculator's η along the circle (reported: worst-direction disturbance bound).
    eprintln!(
        "eta along the circle: joint {:.3} rad/s^2, task {:.3} m/s^2 (spec estimate 5-6 m/s^2)",
        m.eta_bound_joint_rad_s2, m.eta_bound_task_m_s2
    );
    eprintln!(
        "S4 max |tau| after 0.5 s {:.1?} N m (paper: under 40)",
        m.max_abs_torque
    );
}

/// S6: the modified law (30): increasing (α, β) along Fig. 8's pairs (20, 40), (60, 75),
/// (100, 100) reduces the max error over [4, 5] s. Asserted under R1 (residual ∝ 1/gain by
/// construction) with exact kinematics in the controller (Ĵ = J, dynamics 0.9): non-increasing
/// with 2 % tolerance and strictly lower at (100, 100). With the scaled Ĵ the gain-independent
/// kinematic floor dominates, and under R2 the trend is not structural: both reported.
#[test]
fn s6_sensorless_error_falls_as_alpha_and_beta_grow_with_exact_kinematics() {
    let pairs = [(20.0, 40.0), (60.0, 75.0), (100.0, 100.0)];
    let sweep = |robust: &str, kinematic: f64| -> Vec<f64> {
        pairs
            .iter()
            .map(|&(a, b)| {
                let mut s = CircleSetup::paper(Law::Sensorless);
                s.params.robust = robust.into();
                s.params.alpha = a;
                s.params.beta = b;
                s.params.kinematic_scale = Some(kinematic);
                window_max(&run(&s).0, 4.0, 5.0)
            })
            .collect()
    };
    let e = sweep("linear", 1.0);
    assert!(e[1] <= 1.02 * e[0] && e[2] <= 1.02 * e[1], "{e:?}");
    assert!(e[2] < e[0], "{e:?}");
    eprintln!(
        "S6 R1 exact kinematics {e:?}; R1 scaled {:?}; R2 scaled {:?} m",
        sweep("linear", 0.9),
        sweep("unit_vector", 0.9)
    );
}

/// S7: (29) is only u.u.b. because of the Jacobian error and no better than (28); both
/// bounded by 0.25 m after 2 s.
#[test]
fn s7_estimated_jacobian_law_is_no_better_than_measured_velocity_law() {
    let (jhat, _) = paper(Law::TaskJhat);
    let (task, _) = paper(Law::Task);
    let (ej, et) = (window_max(&jhat, 4.0, 5.0), window_max(&task, 4.0, 5.0));
    assert!(ej >= et, "(29) {ej} m < (28) {et} m");
    assert!(window_max(&jhat, 2.0, 5.01) < 0.25 && window_max(&task, 2.0, 5.01) < 0.25);
    eprintln!("S7 [4, 5] s: (29) {ej:.4} m, (28) {et:.4} m (spec: ≈ 0.042 vs ≤ 0.014)");
}

/// S10: every law, in both readings, stays bounded: no NaN, ‖e‖ < 0.5 m after 1 s,
/// |q̇_i| ≤ 6 rad/s (the joint limits).
#[test]
fn s10_every_law_is_bounded() {
    for robust in ["unit_vector", "linear"] {
        for law in Law::ALL {
            let mut s = CircleSetup::paper(law);
            s.params.robust = robust.into();
            let (r, m) = run(&s);
            assert!(r.task_error.iter().all(|e| e.is_finite()), "{}", law.name());
            assert!(
                m.max_task_error_m < 0.5,
                "{} {robust}: {}",
                law.name(),
                m.max_task_error_m
            );
            for v in m.max_abs_joint_velocity {
                assert!(v <= 6.0, "{} {robust}: |qd| {v}", law.name());
            }
            eprintln!(
                "S10 {} {robust}: max [1,5] {:.4} m, [4,5] {:.4} m, final {:.4} m, max tau {:.1?}",
                law.name(),
                m.max_task_error_m,
                m.max_task_error_last_second_m,
                m.final_task_error_m,
                m.max_abs_torque
            );
        }
    }
}

/// Regression: live, the sensor-free law (30) commanded 2.6e5 N m. The paper's circle reaches
/// 1.84 m from the base, outside the 0.9 estimate's 1.8 m reach (and its image |X_d|/0.9
/// outside the true arm's 2 m), so (30), which makes the *estimated* end effector follow X_d,
/// stretches the arm through q2 = 0, where Ĵ is singular. Offline the 5 s run passes the far
/// side only while still converging from (1, 1); 7 s reach it again, tracking. With the
/// plain inverse (singular_damping = 0) that run commands > 1e4 N m; with the damped inverse
/// (the default σε = 0.25 m) every torque stays within the limits.
#[test]
fn regression_the_sensor_free_law_ran_away_at_the_estimates_workspace_boundary() {
    let mut s = CircleSetup::paper(Law::Sensorless);
    s.params.initial_error = "estimated".into();
    s.duration = 7.0;
    s.params.singular_damping = 0.0;
    let (_, plain) = run(&s);
    assert!(plain.max_abs_torque[0] > 1e4, "{:?}", plain.max_abs_torque);
    s.params.singular_damping = BacksteppingParams::default().singular_damping;
    let (_, damped) = run(&s);
    for (i, (t, lim)) in damped
        .max_abs_torque
        .iter()
        .zip(&damped.torque_limits)
        .enumerate()
    {
        assert!(t <= lim, "joint {}: |tau| {t} > {lim}", i + 1);
    }
    // The damping acts only near the stretched arm: the error is the plain inverse's.
    assert!(
        (damped.max_task_error_m - plain.max_task_error_m).abs() < 2e-3,
        "{} vs {}",
        damped.max_task_error_m,
        plain.max_task_error_m
    );
}
