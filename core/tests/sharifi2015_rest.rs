//! Sharifi et al. (2015), spec SH1: the PUMA 560 at rest at qn under a constant patient
//! wrench (0, 0, −20 N, 0, 0, 0) for 2 s, no sensor noise. Claims SF1, SF2, SF4, SF5 and the
//! report of SF6 (docs/sharifi2015.md, "Claims").

use armd_core::model::{
    puma560, ChainPerturbation, JVec, RobotModel, SerialChain, PUMA560_DEFAULT_POSE,
};
use armd_core::scenario::sharifi2015_run::{run_sharifi2015, Sharifi2015Run, Sharifi2015Setup};
use nalgebra::Vector6;
use std::sync::OnceLock;

fn sh1_on(model: &SerialChain<6>) -> Sharifi2015Run {
    let setup = Sharifi2015Setup::rest(
        JVec::from_column_slice(&PUMA560_DEFAULT_POSE),
        Vector6::new(0.0, 0.0, -20.0, 0.0, 0.0, 0.0),
        2.0,
    );
    run_sharifi2015(model, &setup).unwrap()
}

/// SH1 on the project's PUMA 560 (friction included).
fn sh1() -> &'static Sharifi2015Run {
    static RUN: OnceLock<Sharifi2015Run> = OnceLock::new();
    RUN.get_or_init(|| sh1_on(&puma560()))
}

/// The paper's model (1): the PUMA without friction (factor 1e-6: factors must be > 0).
fn frictionless_puma() -> SerialChain<6> {
    let p = ChainPerturbation {
        friction: JVec::repeat(1e-6),
        ..ChainPerturbation::identity()
    };
    puma560().perturbed(&p).unwrap()
}

fn rms_from(run: &Sharifi2015Run, from: f64) -> f64 {
    let ks: Vec<usize> = window(run, from).collect();
    (ks.iter().map(|&k| run.w_norm[k].powi(2)).sum::<f64>() / ks.len() as f64).sqrt()
}

fn window(run: &Sharifi2015Run, from: f64) -> impl Iterator<Item = usize> + '_ {
    (0..run.t.len()).filter(move |&k| run.t[k] >= from)
}

#[test]
fn sf1_every_signal_stays_bounded() {
    let run = sh1();
    let m = puma560();
    assert_eq!(run.abort_reason, None);
    assert_eq!(run.t.len(), 2000);
    let lim = m.limits();
    let mut zbar_max = 0.0f64;
    for k in 0..run.t.len() {
        assert!(run.q[k]
            .iter()
            .chain(run.qd[k].iter())
            .all(|v| v.is_finite()));
        for i in 0..6 {
            assert!(
                run.qd[k][i].abs() < lim.qd_max[i],
                "qd[{i}] at {}",
                run.t[k]
            );
        }
        zbar_max = zbar_max.max(run.z_bar[k].amax());
    }
    println!("SH1: max |z̄_i| = {zbar_max:.4} rad/s");
    assert!(zbar_max < 1.0, "{zbar_max}");
}

#[test]
fn sf2_the_impedance_error_vanishes_without_noise_on_the_papers_model() {
    // Theorem 1(i) on the paper's model (1), which has no friction: the spec's criterion,
    // RMS of ‖w‖ over [1, 2] s ≤ 5 % of ‖τ_d‖. What remains is the boundary layer's gravity
    // bias, w ≈ M_d Ξ z̄ with z̄ ≈ −g/(k3/φ + k): constant, not zero.
    let run = sh1_on(&frictionless_puma());
    assert_eq!(run.abort_reason, None);
    let rms = rms_from(&run, 1.0);
    let tau_d = *run.tau_d_norm.last().unwrap();
    println!(
        "SH1 (no friction): RMS ‖w‖ over [1, 2] s = {rms:.4} N m = {:.2} % of ‖τ_d‖",
        100.0 * rms / tau_d
    );
    assert!(rms <= 0.05 * tau_d, "rms {rms}, ‖τ_d‖ {tau_d}");
}

#[test]
fn sf2_with_the_plants_friction_the_boundary_layer_residual_holds() {
    // On the project's plant (pure-sign Coulomb friction, which (1) leaves out) the arm at
    // rest sticks and slips within the boundary layer and ‖w‖ (mean acceleration over each
    // period) keeps an oscillating part: the 5 % criterion does not hold (reported in
    // docs/sharifi2015.md). The spec's fallback is asserted: |z̄_i| ≤ 2 φ_i, and the
    // impedance error's mean over the window stays within 5 % of ‖τ_d‖.
    let run = sh1();
    let ks: Vec<usize> = window(run, 1.0).collect();
    let rms = rms_from(run, 1.0);
    let tau_d = run.tau_d_norm[*ks.last().unwrap()];
    let zbar = ks.iter().map(|&k| run.z_bar[k].amax()).fold(0.0, f64::max);
    let mean = ks.iter().fold(JVec::<6>::zeros(), |a, &k| a + run.w[k]) / ks.len() as f64;
    for i in 0..6 {
        let rms_i = (ks.iter().map(|&k| run.w[k][i].powi(2)).sum::<f64>() / ks.len() as f64).sqrt();
        println!(
            "SH1: w_{}: mean {:.4} N m, RMS {rms_i:.4} N m",
            i + 1,
            mean[i]
        );
    }
    println!(
        "SH1: RMS ‖w‖ over [1, 2] s = {rms:.4} N m = {:.2} % of ‖τ_d‖ = {tau_d:.3} N m; \
         ‖mean w‖ = {:.4} N m; max |z̄_i| = {zbar:.4} rad/s (φ = 0.03)",
        100.0 * rms / tau_d,
        mean.norm()
    );
    assert!(zbar <= 2.0 * 0.03, "max |z̄_i| {zbar}");
    assert!(mean.norm() <= 0.05 * tau_d, "‖mean w‖ {}", mean.norm());
}

#[test]
fn sf4_the_arm_realises_the_impedance_deflection_without_overshoot() {
    let run = sh1();
    let last = run.t.len() - 1;
    let e_final = run.q[last] - run.q_d[last];
    let predicted = run.predicted_deflection;
    println!(
        "SH1: e(2 s) = {:.5?}, G_d⁻¹ Jᵀ w = {:.5?}",
        e_final.as_slice(),
        predicted.as_slice()
    );
    // The spec's numbers at qn (first order, J(qn)): e_ss ≈ (0, −0.0596, −0.0582, 0, 0, 0)
    // rad; the prediction at the deflected final state (the fixed point) is smaller.
    let m = puma560();
    let qn = JVec::<6>::from_column_slice(&PUMA560_DEFAULT_POSE);
    let w = Vector6::new(0.0, 0.0, -20.0, 0.0, 0.0, 0.0);
    let at_qn = (m.jacobian(&qn).transpose() * w)
        .component_div(&JVec::from([200.0, 200.0, 100.0, 20.0, 20.0, 20.0]));
    println!("SH1: G_d⁻¹ Jᵀ(qn) w = {:.5?}", at_qn.as_slice());
    assert!((at_qn[1] + 0.0596).abs() < 5e-4 && (at_qn[2] + 0.0582).abs() < 5e-4);
    let err = (e_final - predicted).norm();
    assert!(
        err <= 0.1 * predicted.norm() + 1e-3,
        "‖e − e_pred‖ = {err}, ‖e_pred‖ = {}",
        predicted.norm()
    );
    // Overshoot per joint (ζ = 1): beyond the final value by at most 10 % of it.
    for i in [1, 2] {
        let fin = e_final[i];
        let peak = (0..run.t.len())
            .map(|k| (run.q[k][i] - run.q_d[k][i]) * fin.signum())
            .fold(0.0, f64::max);
        let overshoot = (peak - fin.abs()) / fin.abs();
        println!("SH1: joint {} overshoot {:.2} %", i + 1, 100.0 * overshoot);
        assert!(overshoot <= 0.10, "joint {}: {overshoot}", i + 1);
    }
}

/// First-order high-pass (100 Hz corner) RMS over the RMS of the signal.
fn high_pass_ratio(x: &[f64], dt: f64) -> f64 {
    let rc = 1.0 / (2.0 * std::f64::consts::PI * 100.0);
    let a = rc / (rc + dt);
    let (mut y, mut hp2, mut all2) = (0.0, 0.0, 0.0);
    for k in 1..x.len() {
        y = a * (y + x[k] - x[k - 1]);
        hp2 += y * y;
        all2 += x[k] * x[k];
    }
    (hp2 / all2.max(1e-300)).sqrt()
}

#[test]
fn sf5_torques_stay_within_the_limits_and_do_not_chatter() {
    let run = sh1();
    let m = puma560();
    let lim = m.limits().tau_max;
    for k in window(run, 0.05) {
        for i in 0..6 {
            assert!(
                run.tau[k][i].abs() <= lim[i],
                "joint {} at {}",
                i + 1,
                run.t[k]
            );
        }
    }
    let from: Vec<usize> = window(run, 0.05).collect();
    for i in 0..6 {
        let x: Vec<f64> = from.iter().map(|&k| run.tau[k][i]).collect();
        let r = high_pass_ratio(&x, 1e-3);
        println!("SH1: joint {} high-pass torque RMS ratio {:.4}", i + 1, r);
        // Joints whose torque is ~0 (1, 4, 6 at qn under a vertical force) are judged on
        // the absolute high-pass RMS instead: below 0.05 N m.
        let rms = (x.iter().map(|v| v * v).sum::<f64>() / x.len() as f64).sqrt();
        assert!(
            r <= 0.10 || r * rms <= 0.05,
            "joint {}: ratio {r}, rms {rms}",
            i + 1
        );
    }
}

#[test]
fn sf6_report_the_torque_range_against_the_papers_figure() {
    // Report only: Fig. 5 of the paper shows torques within about [−1, 1.5] over ≈ 2 s; the
    // PUMA needs ≈ 31.6 N m on joint 2 against gravity at qn, so the range cannot be
    // reproduced with gravity (docs/sharifi2015.md, SF6). What is asserted is that the
    // figure's range is exceeded for this physical reason: joint 2 holds gravity.
    let run = sh1();
    let last = run.t.len() - 1;
    for i in 0..6 {
        let (lo, hi) = run
            .tau
            .iter()
            .map(|t| t[i])
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                (a.min(v), b.max(v))
            });
        println!("SH1: joint {} torque range [{lo:.2}, {hi:.2}] N m", i + 1);
    }
    let m = puma560();
    let g2 = m.gravity(&run.q[last])[1];
    let tau2 = run.tau[last][1];
    println!("SH1: final τ_2 = {tau2:.2} N m, g_2(q) = {g2:.2} N m");
    assert!(tau2 > 1.5, "{tau2}");
}
