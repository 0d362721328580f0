//! Unit identities of the backstepping design (spec S8, S9).

use armd_core::control::soltanpour2009::{BacksteppingParams, Law, RobustBackstepping};
use armd_core::control::{ControlInput, Controller, Reference, TaskReference};
use armd_core::model::{elbow2, JVec, RobotModel};
use nalgebra::{Isometry3, Matrix2, Translation3, Vector2, Vector6};

/// Deterministic pseudo-random numbers in [-1, 1) (SplitMix64).
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }
}

fn planar(j: &armd_core::model::Jacobian<2>) -> Matrix2<f64> {
    Matrix2::new(j[(0, 0)], j[(0, 1)], j[(1, 0)], j[(1, 1)])
}

/// S8: (31) ė = ê̇ + ẽ̇ with ẽ̇ = (Ĵ J⁻¹ − I)(Ẋ_d − ė), checked on the signals of the (29)
/// law at random states and references (relative 1e-12).
#[test]
fn s8_the_velocity_error_decomposition_31_holds_at_random_states() {
    let truth = elbow2();
    let mut c =
        RobustBackstepping::new(Law::TaskJhat, &BacksteppingParams::default(), &truth).unwrap();
    let mut rng = Rng(7);
    for _ in 0..200 {
        let q = JVec::<2>::new(rng.next() * 3.0, 0.3 + 1.2 * (rng.next() + 1.0));
        let qd = JVec::<2>::new(rng.next() * 2.0, rng.next() * 2.0);
        let xd_dot = Vector2::new(rng.next(), rng.next());
        let reference = Reference::Task(TaskReference {
            pose: Isometry3::from_parts(
                Translation3::new(rng.next(), rng.next(), 0.0),
                Default::default(),
            ),
            twist: Vector6::new(xd_dot.x, xd_dot.y, 0.0, 0.0, 0.0, 0.0),
            accel: Vector6::zeros(),
        });
        let input = ControlInput {
            t: 0.0,
            dt: 1e-3,
            q,
            qd,
            tau_measured: JVec::zeros(),
            wrench: Vector6::zeros(),
            reference,
            goal: reference,
        };
        c.step(&truth, &input);
        let s = *c.signals().unwrap();
        let j = planar(&truth.jacobian(&q));
        let jh = planar(&c.estimate().jacobian(&q));
        let ed = s.ed_true; // ė = Ẋ_d − J q̇ (true)
        let ed_hat = s.ed; // ê̇ = Ẋ_d − Ĵ q̇
        let tilde = ed - ed_hat;
        let predicted = (jh * j.try_inverse().unwrap() - Matrix2::identity()) * (xd_dot - ed);
        let scale = 1.0 + tilde.norm();
        assert!(
            (tilde - predicted).norm() <= 1e-12 * scale,
            "{tilde} vs {predicted}"
        );
        assert!((tilde - (jh - j) * qd).norm() <= 1e-12 * scale);
    }
}

/// S9: on the error system Ẋ1 = X2, Ẋ2 = −u + η with the law's u and a known η, the
/// derivative of V = ½‖e‖² + ½‖z‖² along the flow (central difference) equals
/// −λ‖e‖² − k‖z‖² + zᵀ(η − u_r), in both readings.
#[test]
fn s9_the_lyapunov_derivative_matches_the_design_identity() {
    let truth = elbow2();
    let mut rng = Rng(11);
    for robust in ["unit_vector", "linear"] {
        let params = BacksteppingParams {
            robust: robust.into(),
            lambda: 1.7,
            k: 0.6,
            ..BacksteppingParams::default()
        };
        let c = RobustBackstepping::new(Law::Task, &params, &truth).unwrap();
        let v = |e: &JVec<2>, ed: &JVec<2>| {
            let (z, _, _) = c.backstep(e, ed);
            0.5 * e.norm_squared() + 0.5 * z.norm_squared()
        };
        for _ in 0..100 {
            let e = JVec::<2>::new(rng.next(), rng.next()) * 0.2;
            let ed = JVec::<2>::new(rng.next(), rng.next()) * 0.2;
            let eta = JVec::<2>::new(rng.next(), rng.next()) * 5.0;
            let (z, u_r, _) = c.backstep(&e, &ed);
            let flow = |e: &JVec<2>, ed: &JVec<2>| (*ed, eta - c.backstep(e, ed).2);
            let h = 1e-6;
            let (de, ded) = flow(&e, &ed);
            let vdot_fd =
                (v(&(e + de * h), &(ed + ded * h)) - v(&(e - de * h), &(ed - ded * h))) / (2.0 * h);
            let vdot = -params.lambda * e.norm_squared() - params.k * z.norm_squared()
                + z.dot(&(eta - u_r));
            assert!(
                (vdot_fd - vdot).abs() <= 1e-6 * (1.0 + vdot.abs()),
                "{robust}: {vdot_fd} vs {vdot}"
            );
        }
    }
}

/// Regression (safety): the daemon's default `initial_error` was "estimated", so a switch to
/// `backstepping-sensorless` at rest started from the estimate's kinematic error (about 0.14 m
/// on the elbow arm) and moved the arm by that much although nobody commanded a motion. With
/// the default ("measured") the first step at rest, holding where the arm is, sees no error.
#[test]
fn regression_a_switch_to_the_sensorless_law_at_rest_moved_the_arm() {
    let truth = elbow2();
    let q = JVec::<2>::new(0.4, 1.1);
    let here = truth.fk(&q);
    let reference = Reference::Task(TaskReference {
        pose: Isometry3::from_parts(
            Translation3::from(here.translation.vector),
            Default::default(),
        ),
        twist: Vector6::zeros(),
        accel: Vector6::zeros(),
    });
    let input = ControlInput {
        t: 0.0,
        dt: 1e-3,
        q,
        qd: JVec::zeros(),
        tau_measured: JVec::zeros(),
        wrench: Vector6::zeros(),
        reference,
        goal: reference,
    };
    let mut c =
        RobustBackstepping::new(Law::Sensorless, &BacksteppingParams::default(), &truth).unwrap();
    c.step(&truth, &input);
    let e = c.signals().unwrap().e;
    assert!(e.norm() < 1e-12, "computed error at the switch: {e:?}");
    // The spec's reading still exists and starts from the kinematic error (what the scenario runs).
    let estimated = BacksteppingParams {
        initial_error: "estimated".into(),
        ..BacksteppingParams::default()
    };
    let mut c = RobustBackstepping::new(Law::Sensorless, &estimated, &truth).unwrap();
    c.step(&truth, &input);
    assert!(c.signals().unwrap().e.norm() > 0.05);
}
