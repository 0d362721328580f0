//! The model-bound calculator on the PUMA 560 against the Sharifi spec's numbers (§1.5,
//! computed by `shared/specs/calc/puma.py`: 3000 configurations, 150 x 8 for C) and against an
//! independent dense estimate (a grid over the joints that matter, refined by a local search,
//! with nalgebra's own eigen/singular-value routines).
//!
//! Sampled values are lower estimates of a sup, so the assertions are "within a few % of the
//! spec's (also sampled) value" and "not above the dense estimate", never equality.

use armd_core::model::{model_bounds, puma560, BoundsConfig, JVec, RobotModel, SerialChain};

/// Largest value of `f` over a grid of `steps` points per axis on the joints `axes` (others
/// at 0), then refined by coordinate ascent (step halving down to 1e-5 rad) inside the limits.
fn dense_sup(m: &SerialChain<6>, axes: &[usize], steps: usize, f: &dyn Fn(&JVec<6>) -> f64) -> f64 {
    let l = m.limits();
    let mut best = (f64::NEG_INFINITY, JVec::<6>::zeros());
    let total = steps.pow(axes.len() as u32);
    for k in 0..total {
        let mut q = JVec::<6>::zeros();
        let mut rest = k;
        for &a in axes {
            let i = rest % steps;
            rest /= steps;
            q[a] = l.q_min[a] + (l.q_max[a] - l.q_min[a]) * i as f64 / (steps - 1) as f64;
        }
        let v = f(&q);
        if v > best.0 {
            best = (v, q);
        }
    }
    let (mut value, mut q) = best;
    let mut step = 0.2;
    while step > 1e-5 {
        let mut improved = false;
        for &a in axes {
            for dir in [1.0, -1.0] {
                let mut t = q;
                t[a] = (t[a] + dir * step).clamp(l.q_min[a], l.q_max[a]);
                let v = f(&t);
                if v > value {
                    (value, q, improved) = (v, t, true);
                }
            }
        }
        if !improved {
            step *= 0.5;
        }
    }
    value
}

fn close(name: &str, ours: f64, spec: f64, rel: f64) {
    assert!(
        (ours - spec).abs() <= rel * spec,
        "{name}: {ours} vs the spec's {spec} (allowed {:.0} %)",
        rel * 100.0
    );
}

#[test]
fn puma560_bounds_match_the_spec_and_stay_below_a_dense_estimate() {
    let m = puma560();
    let b = model_bounds(&m, &BoundsConfig::default()).unwrap();

    // Inertia: k_M ≈ 5.55 kg m², rows ≈ 5.04, 5.33, 1.21, 0.193, 0.171, 0.194.
    close("k_M", b.mass.norm.sampled, 5.55, 0.01);
    for (i, spec) in [5.04, 5.33, 1.21, 0.193, 0.171, 0.194].iter().enumerate() {
        close(
            &format!("k_M row {}", i + 1),
            b.mass.rows[i].sampled,
            *spec,
            0.01,
        );
    }
    // M_ii minima ≈ 2.34, 3.87, 0.935, 0.192, 0.171, 0.194 kg m² (spec 1.5, discrete stability).
    for (i, spec) in [2.34, 3.87, 0.935, 0.192, 0.171, 0.194].iter().enumerate() {
        close(
            &format!("min M_{}{}", i + 1, i + 1),
            b.mass.diagonal_min[i].sampled,
            *spec,
            0.01,
        );
    }
    // Gravity: rows ≈ 0, 46.0, 8.78, 0.03, 0.03, 0 N m; k_G ≈ 46-47 N m.
    close("k_G", b.gravity.norm.sampled, 46.5, 0.02);
    close("k_G row 2", b.gravity.rows[1].sampled, 46.0, 0.01);
    close("k_G row 3", b.gravity.rows[2].sampled, 8.78, 0.01);
    assert!(b.gravity.rows[0].sampled < 1e-9 && b.gravity.rows[5].sampled < 1e-9);
    // Coriolis (Christoffel form): k_C ≈ 1.50 kg m², rows ≈ 1.42, 1.21, 0.40, 0.003, 0.004, ~0.
    // Rows 2 and 3 are sampled poorly by both (a 12-dimensional search): 10 %.
    close("k_C", b.coriolis.norm.sampled, 1.50, 0.02);
    close("k_C row 1", b.coriolis.rows[0].sampled, 1.42, 0.02);
    close("k_C row 2", b.coriolis.rows[1].sampled, 1.21, 0.10);
    close("k_C row 3", b.coriolis.rows[2].sampled, 0.40, 0.10);
    assert!(b.coriolis.rows[3].sampled < 0.01 && b.coriolis.rows[5].sampled < 0.001);
    // Friction at the joint: Coulomb |G| max|Tc| ≈ 27.2, 13.6, 7.1, 1.3, 1.0, 0.8 N m; viscous
    // B G² ≈ 5.8, 9.5, 4.0, 0.41, 0.43, 0.22 N m s/rad (exact up to rounding).
    for (i, l) in m.joints().iter().enumerate() {
        let g = l.drive.g.abs();
        let coulomb = g * l.drive.tc[0].abs().max(l.drive.tc[1].abs());
        assert!(
            (b.friction.coulomb[i] - coulomb).abs() < 1e-9,
            "Coulomb {}",
            i + 1
        );
        assert!(
            (b.friction.viscous[i] - l.drive.b * g * g).abs() < 1e-9,
            "viscous {}",
            i + 1
        );
    }
    close("Coulomb 1", b.friction.coulomb[0], 27.2, 0.01);
    close("viscous 2", b.friction.viscous[1], 9.5, 0.01);

    // Independent dense estimates. M depends on q2..q5 only (q1 turns about the vertical,
    // link 6 is axisymmetric about its joint), g on q2, q3, q5 (and q4).
    let mass_norm = |q: &JVec<6>| {
        let e = m.mass_matrix(q).symmetric_eigen().eigenvalues;
        e.iter().copied().fold(f64::NEG_INFINITY, f64::max)
    };
    let dense_m = dense_sup(&m, &[1, 2, 3, 4], 13, &mass_norm);
    assert!(
        b.mass.norm.sampled <= dense_m + 1e-9,
        "{} > {dense_m}",
        b.mass.norm.sampled
    );
    assert!(b.mass.norm.sampled >= 0.99 * dense_m);
    let dense_g = dense_sup(&m, &[1, 2, 3, 4], 13, &|q| m.gravity(q).norm());
    assert!(
        b.gravity.norm.sampled <= dense_g + 1e-9,
        "{} > {dense_g}",
        b.gravity.norm.sampled
    );
    assert!(b.gravity.norm.sampled >= 0.99 * dense_g);
    for i in 0..3 {
        let d = dense_sup(&m, &[1, 2, 3, 4], 11, &|q| m.mass_matrix(q).row(i).norm());
        assert!(b.mass.rows[i].sampled <= d + 1e-9 && b.mass.rows[i].sampled >= 0.98 * d);
    }

    // Where each sup was found is a configuration inside the box that reproduces it.
    let q = JVec::<6>::from_column_slice(&b.gravity.rows[1].q);
    assert!(m.limits().contains(&q));
    assert_eq!(m.gravity(&q)[1].abs(), b.gravity.rows[1].sampled);
}

#[test]
fn refinement_and_safety_factor_only_raise_the_sups() {
    let m = puma560();
    let base = model_bounds(&m, &BoundsConfig::default()).unwrap();
    let refined = model_bounds(
        &m,
        &BoundsConfig {
            refine: true,
            safety_factor: 1.5,
            ..Default::default()
        },
    )
    .unwrap();
    let pairs = [
        (&base.mass.norm, &refined.mass.norm),
        (&base.gravity.norm, &refined.gravity.norm),
        (&base.coriolis.norm, &refined.coriolis.norm),
        (
            &base.coriolis.model_form_norm,
            &refined.coriolis.model_form_norm,
        ),
    ];
    for (a, b) in pairs {
        assert!(b.sampled >= a.sampled, "{} < {}", b.sampled, a.sampled);
        assert_eq!(b.bound, 1.5 * b.sampled);
        assert_eq!(a.bound, a.sampled);
    }
    for i in 0..6 {
        assert!(refined.coriolis.rows[i].sampled >= base.coriolis.rows[i].sampled);
        assert!(refined.mass.diagonal_min[i].sampled <= base.mass.diagonal_min[i].sampled);
        assert_eq!(
            refined.mass.diagonal_min[i].bound,
            refined.mass.diagonal_min[i].sampled / 1.5
        );
    }
    // The sampled k_C is well below the local maximum the search finds (12 dimensions):
    // the reason the spec says to use 1.2-1.5 x the sampled values.
    assert!(refined.coriolis.norm.sampled > 1.1 * base.coriolis.norm.sampled);
    // The model's spatial-algebra C is a different valid factorisation with a larger norm.
    assert!(base.coriolis.model_form_norm.sampled > base.coriolis.norm.sampled);
    // Deterministic: same settings, same numbers.
    assert_eq!(model_bounds(&m, &BoundsConfig::default()).unwrap(), base);
}
