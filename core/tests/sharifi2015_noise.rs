//! Sharifi et al. (2015), spec SH3: SH1 with uniform force-sensor noise in ±0.5 N per force
//! component. Theorem 1(i): ‖lim w‖ ≤ k_d ‖M_d‖ (claim SF3).

use armd_core::model::{puma560, ChainPerturbation, JVec, SerialChain, PUMA560_DEFAULT_POSE};
use armd_core::scenario::sharifi2015_run::{run_sharifi2015, Sharifi2015Run, Sharifi2015Setup};
use nalgebra::Vector6;

fn sh3(model: &SerialChain<6>, noise: f64) -> Sharifi2015Run {
    let mut setup = Sharifi2015Setup::rest(
        JVec::from_column_slice(&PUMA560_DEFAULT_POSE),
        Vector6::new(0.0, 0.0, -20.0, 0.0, 0.0, 0.0),
        2.0,
    );
    setup.noise = noise;
    let run = run_sharifi2015(model, &setup).unwrap();
    assert_eq!(run.abort_reason, None);
    run
}

/// (max, RMS) of ‖w‖ over [1, 2] s and ‖τ_d‖ at the end.
fn stats(run: &Sharifi2015Run) -> (f64, f64, f64) {
    let ks: Vec<usize> = (0..run.t.len()).filter(|&k| run.t[k] >= 1.0).collect();
    let max = ks.iter().map(|&k| run.w_norm[k]).fold(0.0, f64::max);
    let rms = (ks.iter().map(|&k| run.w_norm[k].powi(2)).sum::<f64>() / ks.len() as f64).sqrt();
    (max, rms, run.tau_d_norm[*ks.last().unwrap()])
}

#[test]
fn sf3_the_impedance_error_stays_within_the_noise_bound_on_the_papers_model() {
    // The paper's model (1): no friction (factor 1e-6).
    let p = ChainPerturbation {
        friction: JVec::repeat(1e-6),
        ..ChainPerturbation::identity()
    };
    let m = puma560().perturbed(&p).unwrap();
    let run = sh3(&m, 0.5);
    let (w_max, rms, tau_d) = stats(&run);
    let bound = run.k_d * run.md_norm;
    println!(
        "SH3 (no friction): k_d = {:.3} N m, k_d ‖M_d‖ = {bound:.3} N m; max ‖w‖ over [1, 2] s \
         = {w_max:.3} N m, RMS {rms:.3} N m (‖τ_d‖ = {tau_d:.3} N m)",
        run.k_d
    );
    assert!(run.k_d > 0.0);
    // The spec's criterion: max ‖w‖ ≤ k_d ‖M_d‖ + 5 % of ‖τ_d‖.
    assert!(
        w_max <= bound + 0.05 * tau_d,
        "max ‖w‖ {w_max} > {bound} + 5 % of {tau_d}"
    );
}

#[test]
fn sf3_with_the_plants_friction_noise_adds_at_most_the_bound() {
    // With friction the noise-free residual is not zero (see sharifi2015_rest, SF2), so the
    // criterion is relative: the noisy run's max and RMS of ‖w‖ exceed the noise-free run's by
    // at most k_d ‖M_d‖.
    let m = puma560();
    let clean = sh3(&m, 0.0);
    let noisy = sh3(&m, 0.5);
    let (max0, rms0, _) = stats(&clean);
    let (max1, rms1, tau_d) = stats(&noisy);
    let bound = noisy.k_d * noisy.md_norm;
    println!(
        "SH3: k_d ‖M_d‖ = {bound:.3} N m; ‖w‖ over [1, 2] s: max {max0:.3} -> {max1:.3} N m, \
         RMS {rms0:.3} -> {rms1:.3} N m (‖τ_d‖ = {tau_d:.3} N m)"
    );
    assert!(max1 <= max0 + bound, "{max1} > {max0} + {bound}");
    assert!(rms1 <= rms0 + bound, "{rms1} > {rms0} + {bound}");
}
