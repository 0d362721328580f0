//! The claims of Kazerooni (1990) as tests (spec §4, K1-K9) on the project's `ddarm` (the
//! stiff wall's energy test is `wall_contact_energy.rs`). The reproduction's numbers (wall, gains, path) are the spec's
//! chosen ones (§3.2); docs/kazerooni1990.md has the figures and every interpretation.

use armd_core::control::kazerooni1990::{Compliance, ComplianceParams};
use armd_core::control::{ControlInput, Controller, Reference, TaskReference};
use armd_core::model::{
    cartesian_compliance, compliance_rows, ddarm, path_compliance_bound, sigma_max_q_first_order,
    GainInverse, JMat, JVec, RobotModel,
};
use armd_core::scenario::kazerooni1990::{contact_stability, metrics, WallMetrics};
use armd_core::scenario::kazerooni1990_run::{commanded_path_bound, run_wall, WallRun, WallSetup};
use nalgebra::{Complex, Isometry3, Translation3, Vector3, Vector6};

fn run(h0: f64) -> (WallSetup, WallRun, WallMetrics) {
    let s = WallSetup::spec(h0);
    let r = run_wall(&s).expect("the spec's setup builds");
    let m = metrics(&s, &r);
    (s, r, m)
}

/// A deterministic stream of numbers in [0, 1) (no dependency on a random crate).
fn lcg(seed: &mut u64) -> f64 {
    *seed = seed
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    (*seed >> 11) as f64 / (1u64 << 53) as f64
}

#[test]
fn k1_sigma_max_of_the_first_order_compliance_is_its_dc_gain() {
    for h0 in [0.0003, 0.0005, 0.0015, 0.02] {
        let t = 0.05;
        // sup over ω of |H0 / (T jω + 1)|: at 0 and on a dense logarithmic grid to 1e5 rad/s.
        let sup = (0..=8000)
            .map(|i| {
                let w = if i == 0 {
                    0.0
                } else {
                    10f64.powf(-3.0 + 8.0 * i as f64 / 8000.0)
                };
                (Complex::new(h0, 0.0) / Complex::new(1.0, t * w)).norm()
            })
            .fold(0.0, f64::max);
        assert!((sup - h0).abs() <= 1e-12 * h0.max(1.0), "{sup} vs {h0}");
        assert_eq!(sigma_max_q_first_order(&[h0, 0.0, 0.0]), h0);
    }
    // A 2x2 H with both entries first-order: sigma_max of the DC matrix.
    assert_eq!(sigma_max_q_first_order(&[0.0003, 0.0007]), 0.0007);
}

#[test]
fn k2_sigma_min_of_the_compliance_is_the_inverse_of_sigma_max_of_the_stiffness() {
    let m = ddarm();
    let rows = compliance_rows(&m).unwrap();
    let mut seed = 7u64;
    for _ in 0..200 {
        let q = JVec::<2>::new(
            -2.5 + 5.0 * lcg(&mut seed),
            0.2 + 2.2 * lcg(&mut seed), // away from the stretched arm
        );
        // A random SPD Kp = A Aᵀ + 10 I.
        let a = JMat::<2>::from_fn(|_, _| 100.0 * (lcg(&mut seed) - 0.5));
        let kp = a * a.transpose() + JMat::<2>::identity() * 10.0;
        let c = cartesian_compliance(&m, &rows, &GainInverse::new(&kp).unwrap(), &q);
        let j6 = m.jacobian(&q);
        let j = JMat::<2>::from_fn(|r, k| j6[(rows[r], k)]);
        let ji = j.try_inverse().unwrap();
        let stiffness = ji.transpose() * kp * ji;
        let smax = stiffness.symmetric_eigenvalues().max();
        let rel = (c.sigma_min() - 1.0 / smax).abs() / c.sigma_min();
        assert!(rel < 1e-10, "q {q:?}: {} vs {}", c.sigma_min(), 1.0 / smax);
    }
}

#[test]
fn k3_the_stability_region_vanishes_at_the_stretched_arm_and_scales_as_one_over_kp() {
    let m = ddarm();
    let rows = compliance_rows(&m).unwrap();
    let kp = JVec::<2>::new(300.0, 150.0);
    let inv = GainInverse::diagonal(&kp).unwrap();
    let mut last = f64::INFINITY;
    for q2 in [1.0, 0.5, 0.2, 0.1, 0.03, 0.01, 1e-3, 1e-4] {
        let s = cartesian_compliance(&m, &rows, &inv, &JVec::<2>::new(0.3, q2)).sigma_min();
        assert!(
            s < last,
            "sigma_min must fall as q2 -> 0: {s} at q2 = {q2}, before {last}"
        );
        last = s;
    }
    assert!(last < 1e-6, "at q2 = 1e-4: {last}");
    let q = JVec::<2>::new(-0.7, 1.3);
    let base = cartesian_compliance(&m, &rows, &inv, &q).sigma_min();
    for c in [2.0, 10.0, 1e3] {
        let s = cartesian_compliance(&m, &rows, &GainInverse::diagonal(&(kp * c)).unwrap(), &q)
            .sigma_min();
        assert!(((s * c - base) / base).abs() < 1e-12, "c = {c}: {s}");
    }
}

#[test]
fn the_bound_along_the_commanded_path_classifies_the_papers_three_gains() {
    let s = WallSetup::spec(0.0003);
    let b = commanded_path_bound(&s, &ddarm()).unwrap().bound;
    // The spec: inf ≈ 4.13e-4 m/N at x = 0.65 m; our commanded path runs at x = 0.66 m (1 cm
    // beyond the wall) and approaches from x = 0.62 m: 3.99e-4 m/N, at the slide's end.
    assert!(
        (b.inf_sigma_min - 3.99e-4).abs() < 0.01e-4,
        "{}",
        b.inf_sigma_min
    );
    assert!(
        b.satisfied_by(0.0003) && b.margin(0.0003) >= 1.2,
        "margin {}",
        b.margin(0.0003)
    );
    assert!(!b.satisfied_by(0.0005) && !b.satisfied_by(0.0015));
    // The same bound straight from the joint positions.
    let kp = JVec::<2>::new(300.0, 150.0);
    let again = path_compliance_bound(&ddarm(), &kp, [b.at_q]).unwrap();
    assert_eq!(again.inf_sigma_min, b.inf_sigma_min);
}

#[test]
fn k4_h0_0_0003_satisfies_the_bound_and_presses_stably() {
    let (_, r, m) = run(0.0003);
    assert!(m.completed && m.bound_satisfied, "{m:?}");
    let st = contact_stability(&r);
    assert!(m.stable, "{st:?}");
    assert_eq!(m.contact_losses_per_s, 0.0);
    assert!(m.margin_min > 1.0, "online margin {}", m.margin_min);
}

#[test]
fn k5_h0_0_0015_violates_the_bound_and_the_contact_force_oscillates() {
    let (_, r, m) = run(0.0015);
    assert!(!m.bound_satisfied && !m.stable, "{m:?}");
    assert!(
        m.force_p2p_ratio_last_s >= 1.0 || m.contact_losses_per_s >= 5.0,
        "p2p/mean {} losses/s {}",
        m.force_p2p_ratio_last_s,
        m.contact_losses_per_s
    );
    assert!(m.completed, "no divergence: {:?}", m.abort_reason);
    assert!(r.force_normal.iter().all(|f| f.is_finite()));
    assert!(m.margin_min < 1.0);
}

/// Depends on the chosen Kv and wall (spec K6): the paper's point is that (14) is only
/// sufficient, so a violating gain may still be stable.
#[test]
fn k6_h0_0_0005_violates_the_bound_yet_presses_stably() {
    let (_, r, m) = run(0.0005);
    assert!(!m.bound_satisfied, "{m:?}");
    assert!(m.stable, "{:?}", contact_stability(&r));
}

/// Not a claim of the paper: our finding against the spec's 1-D prediction (docs, §2 of the
/// interpretations): θ̇_d from the compliant command feeds the raw sensed force through Kv.
#[test]
fn compliant_rates_feed_the_raw_force_through_and_lose_contact() {
    let mut s = WallSetup::spec(0.0005);
    s.params.rates = "compliant".into();
    let r = run_wall(&s).unwrap();
    let m = metrics(&s, &r);
    assert!(!m.stable && m.contact_losses_per_s >= 5.0, "{m:?}");
}

#[test]
fn k7_one_law_in_free_space_and_in_contact() {
    let m = ddarm();
    let params = ComplianceParams::default();
    let mut c = Compliance::<2>::new(&params, &m, 1e-3).unwrap();
    let q = JVec::<2>::new(-0.75, 1.5);
    c.reset(&m, &q, &JVec::zeros());
    let p = Vector3::new(0.62, -0.1, 0.0);
    let r = Reference::Task(TaskReference {
        pose: Isometry3::from_parts(Translation3::from(p), Default::default()),
        twist: Vector6::new(0.05, 0.02, 0.0, 0.0, 0.0, 0.0),
        accel: Vector6::new(0.1, -0.2, 0.0, 0.0, 0.0, 0.0),
    });
    let input = |wrench| ControlInput {
        t: 0.0,
        dt: 1e-3,
        q,
        qd: JVec::<2>::new(0.01, -0.02),
        tau_measured: JVec::zeros(),
        wrench,
        reference: r,
        goal: r,
    };
    // With f = 0 the torque is (2) on θ_d = kin⁻¹(r) exactly.
    let out = c.step(&m, &input(Vector6::zeros()));
    let mut theta_d = q;
    for _ in 0..50 {
        let j6 = m.jacobian(&theta_d);
        let j = JMat::<2>::from_fn(|a, b| j6[(a, b)]);
        let x = m.fk(&theta_d).translation.vector;
        theta_d += j.try_inverse().unwrap() * JVec::<2>::new(p.x - x.x, p.y - x.y);
    }
    let j6 = m.jacobian(&theta_d);
    let ji = JMat::<2>::from_fn(|a, b| j6[(a, b)]).try_inverse().unwrap();
    let theta_dd = ji * JVec::<2>::new(0.05, 0.02);
    let jdqd = m.jdot_qd(&theta_d, &theta_dd);
    let theta_ddd = ji * (JVec::<2>::new(0.1, -0.2) - JVec::<2>::new(jdqd[0], jdqd[1]));
    let kp = JVec::<2>::new(300.0, 150.0);
    let kv = JVec::<2>::new(10.0, 5.0);
    let expected = kp.component_mul(&(theta_d - q))
        + kv.component_mul(&(theta_dd - JVec::<2>::new(0.01, -0.02)))
        + m.mass_matrix(&theta_d) * theta_ddd
        + m.coriolis(&theta_d, &theta_dd)
        + m.gravity(&theta_d);
    assert!(
        (out.tau - expected).norm() < 1e-9,
        "{} vs {expected}",
        out.tau
    );
    // In contact: the same law (same mode, the command only retreats by H f).
    let out_contact = c.step(&m, &input(Vector6::new(-20.0, 0.0, 0.0, 0.0, 0.0, 0.0)));
    assert_eq!(out.diagnostics.mode, out_contact.diagnostics.mode);
    let d = (m.fk(&q).translation.vector.x - p.x).abs();
    assert!(d > 0.0 && (out_contact.tau - out.tau).norm() > 0.0);
}

#[test]
fn k8_free_space_tracking_error_stays_under_5_mm() {
    let mut s = WallSetup::spec(0.0003);
    s.free_space = true;
    let r = run_wall(&s).unwrap();
    let m = metrics(&s, &r);
    assert!(
        m.completed && m.max_free_space_error_m <= 5e-3,
        "{}",
        m.max_free_space_error_m
    );
    assert!(r.force_normal.iter().all(|&f| f == 0.0));
}

#[test]
fn k9_the_static_force_follows_the_command_through_the_compliance() {
    let (_, _, m) = run(0.0003);
    let rel = (m.steady_force_n - m.predicted_steady_force_n).abs() / m.predicted_steady_force_n;
    assert!(
        rel < 0.05,
        "{} vs {} N",
        m.steady_force_n,
        m.predicted_steady_force_n
    );
}
