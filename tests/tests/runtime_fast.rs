//! Fast mode against a stepped plant, as processes: holding under gravity and bit-for-bit
//! determinism.

use armd_tests::{f64s, run_fast};

/// A non-default, non-singular PUMA 560 pose (rad): upper arm raised, elbow bent, wrist bent.
const Q0: [f64; 6] = [0.3, 0.5, -2.6, 0.4, 0.7, -0.5];
const Q0_ARG: &str = "0.3,0.5,-2.6,0.4,0.7,-0.5";

const NOISE: &str = "[faults]\nnoise_q = 1e-5\nnoise_qd = 1e-3\nnoise_seed = 42";

fn max_error(q: &[f64]) -> f64 {
    q.iter()
        .zip(Q0)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max)
}

#[test]
fn hold_controller_keeps_the_puma_at_its_pose_under_gravity() {
    // Controller and plant use the same model: the gravity compensation must cancel the
    // plant's gravity exactly (sign, frames, zero-order-hold timing), or the arm sags.
    let s = run_fast(
        "hold",
        3.0,
        "",
        &["--q0", Q0_ARG],
        &["--controller", "hold"],
    );
    assert_eq!(s["cycles"].as_u64(), Some(3001), "{s}");
    let e = max_error(&f64s(&s["q"]));
    println!("hold: steady-state error after 3 s: {e:.3e} rad");
    assert!(e < 1e-4, "steady-state error {e:.3e} rad >= 1e-4 ({s})");
}

#[test]
fn joint_controller_keeps_the_puma_at_its_pose_under_gravity() {
    let s = run_fast(
        "jhold",
        3.0,
        "",
        &["--q0", Q0_ARG],
        &["--controller", "joint"],
    );
    let e = max_error(&f64s(&s["q"]));
    println!("joint: steady-state error after 3 s: {e:.3e} rad");
    assert!(e < 1e-4, "steady-state error {e:.3e} rad >= 1e-4 ({s})");
}

#[test]
fn hold_resists_a_constant_end_effector_force() {
    // A 20 N push along base x on the end effector (plant environment): the hold PD deflects
    // by about Kp^-1 J^T f and comes to rest. Checks that the environment wrench reaches the
    // plant and that the loop stays stable under it.
    let s = run_fast(
        "push",
        3.0,
        "[environment]\nwrench = [20.0, 0.0, 0.0, 0.0, 0.0, 0.0]",
        &["--q0", Q0_ARG],
        &["--controller", "hold"],
    );
    let e = max_error(&f64s(&s["q"]));
    let qd = f64s(&s["qd"]).iter().fold(0.0f64, |m, v| m.max(v.abs()));
    println!("hold under a 20 N push: deflection {e:.3e} rad, residual velocity {qd:.2e} rad/s");
    assert!(e > 1e-3, "the push did not move the arm ({e:.3e} rad)");
    assert!(e < 0.2, "the hold gave way ({e:.3e} rad)");
    assert!(qd < 1e-3, "not at rest: {qd:.2e} rad/s");
}

#[test]
fn two_identical_fast_runs_are_bit_identical() {
    // With seeded sensor noise, so that the runs exercise the controller and friction.
    let a = run_fast(
        "det",
        2.0,
        NOISE,
        &["--q0", Q0_ARG],
        &["--controller", "joint"],
    );
    let b = run_fast(
        "det",
        2.0,
        NOISE,
        &["--q0", Q0_ARG],
        &["--controller", "joint"],
    );
    assert_eq!(a["cycles"], b["cycles"]);
    // Sensor noise is no reason to refuse a state (bad_state).
    for run in [&a, &b] {
        assert_eq!(run["faults"], serde_json::json!([]), "{run}");
    }
    assert_eq!(
        a["state_digest"], b["state_digest"],
        "state sequences differ:\n{a}\n{b}"
    );
    assert_eq!(a["q_bits"], b["q_bits"]);
}
