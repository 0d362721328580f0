//! HY2 (`hyriso-obstacles`) and the sampled loop's limit (docs/hyriso.md, "The sampled loop's
//! limit"): the 10 s run of the published law as sampled (K_s s held for the 1 ms period)
//! aborted at ~2 s by a θ4 velocity runaway, also with the exact model. The cause, measured
//! here along the run: the explicit damping's one-step gain T λ_max(M⁻¹ A K_s) of the *true*
//! robot passes 2 where a soft segment straightens (λ_min(M) falls to ~1e-5 kg m²). With the
//! damping in its backward-Euler form (the default) the run completes, and H5 (with its
//! tip-error clause) is checked over the whole run; H6 is reported.

use armd_core::control::hyriso::{explicit_loop_gain, PassivityLaw, SampledDamping};
use armd_core::model::{
    hyriso, min_eigenvalue, HyrisoParams, HyrisoPerturbation, JVec, RobotModel,
};
use armd_core::scenario::hyriso::OBSTACLES;
use armd_core::scenario::hyriso_run::{run_hyriso, HyrisoRun, HyrisoSetup};

fn hy2(damping: SampledDamping, uncertainty: HyrisoPerturbation, subtask: bool) -> HyrisoSetup {
    let mut s = OBSTACLES.spec_setup(PassivityLaw::Adaptive);
    s.damping = damping;
    s.uncertainty = uncertainty;
    s.subtask = subtask;
    s
}

/// The explicit damping's loop gain T λ_max(M⁻¹ G) on the true robot at q, G = A_true K_s
/// (N m s/rad), and λ_min(M).
fn loop_gain(setup: &HyrisoSetup, q: &[f64; 6]) -> (f64, f64) {
    let robot = hyriso();
    let p = HyrisoParams::nominal();
    let a = [
        p.joint_actuation[0],
        p.joint_actuation[1],
        p.joint_actuation[2],
        p.soft_actuation[0],
        p.joint_actuation[3],
        p.soft_actuation[1],
    ];
    let g = JVec::<6>::from_fn(|i, _| a[i] * setup.params.ks[i]);
    let m = robot.mass_matrix(&JVec::<6>::from(*q));
    (explicit_loop_gain(&g, &m, setup.dt), min_eigenvalue(&m))
}

fn window(r: &HyrisoRun, series: &[f64], from: f64, to: f64) -> Vec<f64> {
    r.t.iter()
        .zip(series)
        .filter(|(t, _)| **t >= from && **t <= to)
        .map(|(_, v)| *v)
        .collect()
}

fn rms(v: &[f64]) -> f64 {
    (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt()
}

fn max(v: &[f64]) -> f64 {
    v.iter().copied().fold(0.0, f64::max)
}

fn min_distance(r: &HyrisoRun) -> (f64, f64) {
    let k = (0..r.t.len())
        .min_by(|a, b| r.min_distance[*a].total_cmp(&r.min_distance[*b]))
        .unwrap();
    (r.min_distance[k], r.t[k])
}

/// The bug: the published law as sampled runs away on HY2 (with the spec's model and with
/// the exact one), and just before it does, the true robot's explicit loop gain
/// T λ_max(M⁻¹ A K_s) is past 2 and has risen by more than 0.3 since the start (measured: 2.13
/// at q0, 2.51 at the abort, spec model). It is already 2.1 at q0: the plant's own damping D
/// moves the threshold up (to x coth(x/2) ≥ 2 for x = T D / M along the direction), and the
/// segments straightening on the way up raise the gain past it. With the backward-Euler damping the same runs
/// complete the 10 s.
#[test]
fn regression_hy2_theta4_ran_away_where_the_sampled_damping_crossed_its_limit() {
    for (label, u) in [
        ("spec model", HyrisoPerturbation::spec_nominal()),
        ("exact model", HyrisoPerturbation::default()),
    ] {
        let setup = hy2(SampledDamping::Explicit, u, true);
        let run = run_hyriso(&setup).unwrap();
        let reason = run
            .abort_reason
            .clone()
            .expect("the explicit run completed");
        let end = *run.t.last().unwrap();
        let gains: Vec<(f64, f64, f64)> = run
            .t
            .iter()
            .zip(&run.q)
            .map(|(t, q)| {
                let (g, l) = loop_gain(&setup, q);
                (*t, g, l)
            })
            .collect();
        for probe in [0.0, 0.5, 1.0, 1.5, end - 0.2, end - 0.05, end] {
            let k = gains
                .iter()
                .position(|(t, _, _)| *t >= probe - 1e-9)
                .unwrap();
            let (t, g, l) = gains[k];
            let q = run.q[k];
            println!(
                "{label}: t = {t:.3} s: T lambda_max(M^-1 A K_s) = {g:.3}, lambda_min(M) = {l:.3e} kg m^2, kappa3 = {:.4}, kappa4 = {:.4} rad",
                q[3], q[5]
            );
        }
        let first_over = gains.iter().find(|(_, g, _)| *g > 2.0).map(|(t, _, _)| *t);
        println!("{label}: explicit run aborted: {reason}; gain first above 2 at {first_over:?} s");
        let late = gains
            .iter()
            .filter(|(t, _, _)| *t >= end - 0.2)
            .map(|(_, g, _)| *g)
            .fold(0.0, f64::max);
        assert!(late > 2.0, "{label}: gain before the abort {late}");
        assert!(
            late > gains[0].1 + 0.3,
            "{label}: {late} vs start {:?}",
            gains[0]
        );

        let fixed = run_hyriso(&hy2(SampledDamping::Implicit, u, true)).unwrap();
        assert_eq!(fixed.abort_reason, None, "{label}");
        let worst = fixed
            .q
            .iter()
            .map(|q| loop_gain(&setup, q).0)
            .fold(0.0, f64::max);
        println!(
            "{label}: implicit run completed {:.1} s; the explicit gain along it reaches {worst:.2}",
            fixed.t.last().unwrap()
        );
    }
}

/// H5 over the whole 10 s run (spec §4): with the subtask every control point keeps ≥ r = 3 cm
/// from both obstacles; without it the body passes inside r; the tip error with the subtask
/// stays ≤ 1.2 × the error without it + 0.5 mm over [0.5, 10] s, read as the max of ‖e‖ over
/// that window (the stricter reading; the RMS is printed too).
/// H6 reported: ‖e‖ at the segments' starts and ends and mid-segment (no assertion).
#[test]
fn h5_the_obstacle_subtask_keeps_the_body_outside_the_safe_distance_over_the_whole_run() {
    let u = HyrisoPerturbation::spec_nominal();
    let on = run_hyriso(&hy2(SampledDamping::Implicit, u, true)).unwrap();
    let off = run_hyriso(&hy2(SampledDamping::Implicit, u, false)).unwrap();
    assert_eq!(on.abort_reason, None);
    assert_eq!(off.abort_reason, None);
    assert!((on.t.last().unwrap() - 9.999).abs() < 1e-6);
    let (d_on, t_on) = min_distance(&on);
    let (d_off, t_off) = min_distance(&off);
    let (max_on, max_off) = (
        max(&window(&on, &on.error, 0.5, 10.0)),
        max(&window(&off, &off.error, 0.5, 10.0)),
    );
    let (rms_on, rms_off) = (
        rms(&window(&on, &on.error, 0.5, 10.0)),
        rms(&window(&off, &off.error, 0.5, 10.0)),
    );
    println!(
        "H5: min distance with the subtask {:.2} mm at {t_on:.3} s, without {:.2} mm at {t_off:.3} s; tip error over [0.5, 10] s: max {:.3} / {:.3} mm, rms {:.3} / {:.3} mm (on / off)",
        d_on * 1e3,
        d_off * 1e3,
        max_on * 1e3,
        max_off * 1e3,
        rms_on * 1e3,
        rms_off * 1e3
    );
    for (label, r) in [("on", &on), ("off", &off)] {
        let at = |t: f64| r.error[((t / 1e-3).round() as usize).min(r.error.len() - 1)];
        println!(
            "H6 ({label}): |e| at the segment boundaries t = 0, 3, 6, 9 s: {:.3}, {:.3}, {:.3}, {:.3} mm; mid-segment t = 1.5, 4.5, 7.5 s: {:.3}, {:.3}, {:.3} mm; max per segment [0,3], [3,6], [6,9], [9,10] s: {:.3}, {:.3}, {:.3}, {:.3} mm",
            at(0.0) * 1e3,
            at(3.0) * 1e3,
            at(6.0) * 1e3,
            at(9.0) * 1e3,
            at(1.5) * 1e3,
            at(4.5) * 1e3,
            at(7.5) * 1e3,
            max(&window(r, &r.error, 0.0, 3.0)) * 1e3,
            max(&window(r, &r.error, 3.0, 6.0)) * 1e3,
            max(&window(r, &r.error, 6.0, 9.0)) * 1e3,
            max(&window(r, &r.error, 9.0, 10.0)) * 1e3,
        );
    }
    assert!(d_on >= 0.03, "with the subtask: {d_on} m at {t_on} s");
    assert!(d_off < 0.03, "without the subtask: {d_off} m at {t_off} s");
    assert!(
        max_on <= 1.2 * max_off + 0.5e-3,
        "tip error with the subtask {max_on} m, without {max_off} m"
    );
}
