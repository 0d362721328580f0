//! The constant-curvature map `h(q) = L sin(q/2) / q` and its derivatives are smooth through
//! the straight configuration q = 0 (where the closed forms are 0/0 and the implementation
//! switches to a Taylor series at |q| = 0.1), and so are the hyriso model's terms.

use armd_core::model::{half_chord, hyriso, JVec, RobotModel};

#[test]
fn half_chord_derivatives_match_finite_differences_across_zero_and_the_series_switch() {
    let l = 0.2;
    let h = 1e-5;
    let mut q = -0.3;
    while q <= 0.3 {
        let c = half_chord(l, q);
        let (p, m) = (half_chord(l, q + h), half_chord(l, q - h));
        let dh_fd = (p.h - m.h) / (2.0 * h);
        let ddh_fd = (p.dh - m.dh) / (2.0 * h);
        assert!(
            (c.dh - dh_fd).abs() < 1e-10,
            "q {q}: h' {} vs {dh_fd}",
            c.dh
        );
        assert!(
            (c.ddh - ddh_fd).abs() < 1e-9,
            "q {q}: h'' {} vs {ddh_fd}",
            c.ddh
        );
        // Closed form evaluated away from the switch agrees with the series near it.
        assert!(c.h > 0.0 && c.h <= 0.5 * l);
        q += 0.00731;
    }
    // Exactly at zero: h = L/2, h' = 0, h'' = -L/24.
    let z = half_chord(l, 0.0);
    assert_eq!((z.h, z.dh), (0.5 * l, 0.0));
    assert!((z.ddh + l / 24.0).abs() < 1e-16);
    // Even function: h(-q) = h(q), h'(-q) = -h'(q).
    for q in [1e-9, 0.05, 0.0999, 0.1, 0.1001, 0.7, 2.5] {
        let (a, b) = (half_chord(l, q), half_chord(l, -q));
        assert!(
            (a.h - b.h).abs() < 1e-17
                && (a.dh + b.dh).abs() < 1e-17
                && (a.ddh - b.ddh).abs() < 1e-16
        );
    }
}

#[test]
fn half_chord_is_continuous_at_the_series_switch() {
    for l in [0.1, 0.2, 1.0] {
        for s in [0.1f64, -0.1] {
            let below = half_chord(l, s * (1.0 - 1e-13));
            let above = half_chord(l, s * (1.0 + 1e-13));
            assert!((below.h - above.h).abs() < 1e-15 * l.max(1.0));
            assert!((below.dh - above.dh).abs() < 1e-14 * l.max(1.0));
            assert!((below.ddh - above.ddh).abs() < 1e-12 * l.max(1.0));
        }
    }
}

#[test]
fn hyriso_terms_are_continuous_through_straight_segments() {
    let m = hyriso();
    let base = JVec::<6>::from([0.4, -0.7, 0.3, 0.0, 0.5, 0.0]);
    let qd = JVec::<6>::from([0.2, -0.3, 0.5, 1.0, -0.4, 0.8]);
    let at = |k3: f64, k4: f64| {
        let mut q = base;
        q[3] = k3;
        q[5] = k4;
        q
    };
    let q0 = at(0.0, 0.0);
    for eps in [1e-8, -1e-8] {
        let q = at(eps, -eps);
        assert!((m.mass_matrix(&q) - m.mass_matrix(&q0)).abs().max() < 1e-9);
        assert!((m.jacobian(&q) - m.jacobian(&q0)).abs().max() < 1e-8);
        assert!((m.coriolis(&q, &qd) - m.coriolis(&q0, &qd)).abs().max() < 1e-8);
        assert!((m.jdot_qd(&q, &qd) - m.jdot_qd(&q0, &qd)).abs().max() < 1e-8);
        let p = m.fk(&q).translation.vector - m.fk(&q0).translation.vector;
        assert!(p.norm() < 1e-8);
    }
    // The straight robot's tip: rigid links plus two straight segments along the last angle.
    let straight = JVec::<6>::zeros();
    let tip = m.fk(&straight).translation.vector;
    assert!((tip.x - (0.30 + 0.25 + 0.20 + 0.15)).abs() < 1e-15 && tip.y.abs() < 1e-15);
}
