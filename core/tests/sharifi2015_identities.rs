//! Sharifi et al. (2015): the identities of the impedance error (spec SF9, SF10), the gain
//! bounds (22) (SF11) and the constructor's refusals.

use armd_core::control::sharifi2015::{Impedance, Sharifi2015, Sharifi2015Params};
use armd_core::control::{ControlInput, JointReference, Reference, Tan2004Params};
use armd_core::model::{
    model_bounds, puma560, BoundsConfig, ChainPerturbation, JVec, PUMA560_DEFAULT_POSE,
};
use nalgebra::Vector6;

/// Deterministic values in [-1, 1).
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }
    fn vec(&mut self, scale: f64) -> JVec<6> {
        JVec::from_fn(|_, _| scale * self.next())
    }
}

fn spec_impedance() -> Impedance<6> {
    let p = Sharifi2015Params::default();
    Impedance::new(
        &JVec::from_column_slice(&p.md),
        &JVec::from_column_slice(&p.cd),
        &JVec::from_column_slice(&p.gd),
    )
    .unwrap()
}

#[test]
fn sf9_augmented_error_equals_z_dot_plus_xi_z_for_random_signals() {
    // Critically damped (the spec's) and over-damped impedances.
    let over = Impedance::new(
        &JVec::repeat(1.0),
        &JVec::repeat(30.0),
        &JVec::repeat(100.0),
    )
    .unwrap();
    let mut rng = Rng(0x1234_5678);
    for z in [spec_impedance(), over] {
        for i in 0..6 {
            assert!((z.lambda[i] + z.xi[i] - z.kd[i]).abs() <= 1e-12 * z.kd[i]);
            assert!((z.lambda[i] * z.xi[i] - z.kp[i]).abs() <= 1e-12 * z.kp[i]);
            assert!(z.lambda[i] > 0.0 && z.xi[i] > 0.0);
        }
        for _ in 0..1000 {
            let (e, ed, edd, l) = (rng.vec(1.0), rng.vec(3.0), rng.vec(30.0), rng.vec(2.0));
            let tau_d = rng.vec(50.0);
            // (11): l̇ = K_f τ_d − Ξ l; (13): z = ė + Λ e + l.
            let ld = z.kf.component_mul(&tau_d) - z.xi.component_mul(&l);
            let zz = ed + z.lambda.component_mul(&e) + l;
            let zd = edd + z.lambda.component_mul(&ed) + ld;
            // (9): w̄ = ë + K_d ė + K_p e + K_f τ_d; (14): w̄ = ż + Ξ z.
            let w_bar =
                edd + z.kd.component_mul(&ed) + z.kp.component_mul(&e) + z.kf.component_mul(&tau_d);
            let rhs = zd + z.xi.component_mul(&zz);
            let scale = w_bar.amax().max(1.0);
            assert!((w_bar - rhs).amax() <= 1e-12 * scale, "{w_bar} vs {rhs}");
            // (7) = M_d w̄.
            let w =
                z.md.component_mul(&edd) + z.cd.component_mul(&ed) + z.gd.component_mul(&e) + tau_d;
            assert!((w - z.md.component_mul(&w_bar)).amax() <= 1e-12 * w.amax().max(1.0));
        }
    }
}

#[test]
fn sf9_an_under_damped_impedance_is_refused_by_the_controller() {
    let m = puma560();
    let params = Sharifi2015Params {
        cd: vec![20.0, 40.0, 20.0, 4.0, 4.0, 4.0], // joint 1: ζ = 0.5
        ..Sharifi2015Params::default()
    };
    let err = Sharifi2015::<6>::for_model(&params, &Tan2004Params::default(), &m).unwrap_err();
    assert_eq!(
        err.to_string(),
        "cd[1]: under-damped desired impedance ((cd/md)² = 100 < 4 gd/md = 400): Λ + Ξ = K_d, \
         ΞΛ = K_p of (10) has no real positive solution; give cd ≥ 2 √(md gd) = 40"
    );
}

fn input(q: JVec<6>, qd: JVec<6>, wrench: Vector6<f64>, t: f64) -> ControlInput<6> {
    let r = Reference::Joint(JointReference::at_rest(q));
    ControlInput {
        t,
        dt: 1e-3,
        q,
        qd,
        tau_measured: JVec::zeros(),
        wrench,
        reference: r,
        goal: r,
    }
}

#[test]
fn sf10_z_bar_is_qdot_minus_qdot_r_and_the_estimator_follows_18() {
    let m = puma560();
    let mut c =
        Sharifi2015::<6>::for_model(&Sharifi2015Params::default(), &Tan2004Params::default(), &m)
            .unwrap();
    let q_d = JVec::from_column_slice(&PUMA560_DEFAULT_POSE);
    let mut rng = Rng(99);
    let z = *c.impedance();
    let dt = 1e-3;
    let mut l_expected = JVec::<6>::zeros();
    for k in 0..200 {
        let q = q_d + rng.vec(0.05);
        let qd = rng.vec(0.5);
        let (qd_d, qdd_d) = (rng.vec(0.2), rng.vec(1.0));
        let w = Vector6::new(5.0, -3.0, -20.0, 0.5, 0.2, -0.1) * (1.0 + 0.1 * rng.next());
        let inp = input(q, qd, w, k as f64 * dt);
        let (_, s) = c.impedance_torque(&m, &inp, &q_d, &qd_d, &qdd_d);
        let e = q - q_d;
        let ed = qd - qd_d;
        // (19): z̄ = ė + Λ e + l̂; (20): z̄ = q̇ − q̇_r.
        let z_bar = ed + z.lambda.component_mul(&e) + s.l_hat;
        assert!((s.z_bar - z_bar).amax() <= 1e-12, "{k}");
        assert!((s.z_bar - (qd - s.qd_r)).amax() <= 1e-12, "{k}");
        // τ̂_d = −Jᵀ ŵ.
        let tau_d_hat = -(m_jacobian_t(&m, &q) * w);
        assert!((s.tau_d_hat - tau_d_hat).amax() <= 1e-12);
        // l̂ is (18) discretised exactly for τ̂_d held over the period.
        assert!((s.l_hat - l_expected).amax() <= 1e-12, "{k}");
        let a = (-z.xi * dt).map(f64::exp);
        l_expected = JVec::from_fn(|i, _| {
            a[i] * l_expected[i] + (1.0 - a[i]) * z.kf[i] / z.xi[i] * tau_d_hat[i]
        });
    }
}

fn m_jacobian_t(m: &armd_core::model::SerialChain<6>, q: &JVec<6>) -> nalgebra::Matrix6<f64> {
    use armd_core::model::RobotModel;
    m.jacobian(q).transpose()
}

#[test]
fn the_torque_uses_no_model_dynamics() {
    // Model-free: the same inputs on a model with every mass and inertia scaled by 1.3 give
    // the same torque (only the kinematics enters, through J).
    let m = puma560();
    let heavy = m.perturbed(&ChainPerturbation::dynamics(1.3)).unwrap();
    // One controller (gains from the nominal bounds), copied: only the model differs.
    let params = Sharifi2015Params::default();
    let mut a = Sharifi2015::<6>::for_model(&params, &Tan2004Params::default(), &m).unwrap();
    let mut b = a;
    let q_d = JVec::from_column_slice(&PUMA560_DEFAULT_POSE);
    let mut rng = Rng(7);
    for k in 0..50 {
        let inp = input(
            q_d + rng.vec(0.05),
            rng.vec(0.5),
            Vector6::new(0.0, 0.0, -20.0, 0.0, 0.0, 0.0),
            k as f64 * 1e-3,
        );
        let (ta, _) = a.impedance_torque(&m, &inp, &q_d, &JVec::zeros(), &JVec::zeros());
        let (tb, _) = b.impedance_torque(&heavy, &inp, &q_d, &JVec::zeros(), &JVec::zeros());
        assert_eq!(ta, tb);
    }
}

#[test]
fn sf11_derived_gains_exceed_the_sampled_bounds_of_the_model_passed_in() {
    let m = puma560();
    let p = Sharifi2015Params::default();
    let c = Sharifi2015::<6>::for_model(&p, &Tan2004Params::default(), &m).unwrap();
    let b = model_bounds(&m, &BoundsConfig::default()).unwrap();
    let g = c.gains();
    for i in 0..6 {
        assert!(g.k1[i] >= b.mass.rows[i].bound, "k1[{i}]");
        assert!(g.k2[i] >= b.coriolis.rows[i].bound, "k2[{i}]");
        let k3 = b.gravity.rows[i].bound + b.friction.coulomb[i] + p.noise_budget;
        assert!(g.k3[i] >= k3, "k3[{i}]");
        assert!(g.k4[i] >= b.friction.viscous[i], "k4[{i}]");
        // The margins as documented.
        assert!((g.k1[i] - 1.5 * b.mass.rows[i].bound).abs() < 1e-12);
        assert!((g.k3[i] - 1.2 * k3).abs() < 1e-9);
    }
    println!("K1 = {:.3?}", g.k1.as_slice());
    println!("K2 = {:.3?}", g.k2.as_slice());
    println!("K3 = {:.3?}", g.k3.as_slice());
    println!("K4 = {:.3?}", g.k4.as_slice());
    // The spec's table (from its own sampling): K3 = 1.2 (k_G,i + Coulomb_i + 1) =
    // (33.9, 72.7, 20.2, 2.8, 2.5, 2.2) N m, within 3 %.
    let spec_k3 = [33.9, 72.7, 20.2, 2.8, 2.5, 2.2];
    for i in 0..6 {
        assert!(
            (g.k3[i] / spec_k3[i] - 1.0).abs() < 0.03,
            "k3[{i}] {}",
            g.k3[i]
        );
    }
}

#[test]
fn sf11_gains_below_the_bounds_are_refused_unless_allowed() {
    let m = puma560();
    let tan = Tan2004Params::default();
    let params = Sharifi2015Params {
        k3: vec![1.0],
        ..Sharifi2015Params::default()
    };
    let err = Sharifi2015::<6>::for_model(&params, &tan, &m)
        .unwrap_err()
        .to_string();
    assert!(
        err.starts_with("k3[1] = 1 is below the model's bound ")
            && err.ends_with(
                " of (22) (row bound of g + Coulomb friction + noise budget, N m); raise it or \
                 set allow_below_bounds = true"
            ),
        "{err}"
    );
    let allowed = Sharifi2015Params {
        allow_below_bounds: true,
        ..params
    };
    let c = Sharifi2015::<6>::for_model(&allowed, &tan, &m).unwrap();
    assert_eq!(c.gains().k3, JVec::<6>::repeat(1.0));
    let bad = Sharifi2015Params {
        phi: vec![-0.1],
        ..Sharifi2015Params::default()
    };
    assert_eq!(
        Sharifi2015::<6>::for_model(&bad, &tan, &m)
            .unwrap_err()
            .to_string(),
        "phi[1]: must be in finite values >= 0 (0 = sgn), got -0.1"
    );
    let short = Sharifi2015Params {
        md: vec![1.0, 2.0],
        ..Sharifi2015Params::default()
    };
    assert_eq!(
        Sharifi2015::<6>::for_model(&short, &tan, &m)
            .unwrap_err()
            .to_string(),
        "md: 2 values given, the robot has 6 joints (give 1 or 6)"
    );
}
