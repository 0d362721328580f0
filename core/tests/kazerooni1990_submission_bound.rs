//! The bound (14) at trajectory submission (issue 15 §2): the spec's approach-and-slide path
//! submitted as planar waypoints to the validator, checked against the compliance
//! controller's σmax(Q) = H0. The infimum along the interpolated path is the offline
//! scenario's along the commanded path (same sampling), H0 = 0.0003 passes with the
//! scenario's margin, 0.0015 and 0.0005 are refused naming the point, the time, q, σmin there
//! and the admissible H0 (the exact message), and `bound = "warn"` accepts carrying it.

use armd_core::control::kazerooni1990::{
    BoundPolicy, ComplianceParams, SubmissionBound, SubmittedBound,
};
use armd_core::model::{ddarm, RobotModel};
use armd_core::scenario::kazerooni1990_run::{commanded_path_bound, WallSetup};
use armd_core::trajectory::{RejectCode, Trajectory, ValidationConfig, Validator, Waypoints};

fn submitted(setup: &WallSetup) -> Trajectory<2> {
    let model = ddarm();
    let v = Validator::new(&model, *model.limits(), ValidationConfig::default());
    let w = Waypoints::Planar(setup.planar_waypoints(0.1));
    v.validate(1, &w, &setup.q0(&model))
        .expect("the wall path is valid")
}

fn check(
    h0: f64,
    policy: BoundPolicy,
) -> Result<SubmittedBound<2>, armd_core::trajectory::TrajectoryError> {
    let setup = WallSetup::spec(h0);
    let params = ComplianceParams {
        bound: policy,
        ..setup.params.clone()
    };
    let b = SubmissionBound::<2>::from_params(&params).unwrap();
    b.check(&ddarm(), &submitted(&setup))
}

#[test]
fn the_submitted_path_has_the_offline_commanded_paths_infimum() {
    let setup = WallSetup::spec(0.0003);
    let model = ddarm();
    let offline = commanded_path_bound(&setup, &model).unwrap().bound;
    let b = check(0.0003, BoundPolicy::Reject).expect("0.0003 satisfies (14)");
    // Same 10 ms samples of (nearly) the same path: the quintic through the 0.1 s waypoints
    // with r's velocity and acceleration differs from r by far less than a micrometre.
    let rel = (b.path.inf_sigma_min - offline.inf_sigma_min).abs() / offline.inf_sigma_min;
    assert!(
        rel < 1e-3,
        "{} vs {}",
        b.path.inf_sigma_min,
        offline.inf_sigma_min
    );
    assert_eq!(
        b.path.at_index, offline.at_index,
        "{:?} vs {:?}",
        b.path, offline
    );
    assert_eq!(b.path.samples, offline.samples);
    assert!(b.satisfied());
    assert!((b.margin() - 1.33).abs() < 0.01, "margin {}", b.margin());
    // The infimum is where the arm is most stretched, |r| = |(0.66, ±0.15)| m: first reached
    // at the approach's end (t = 1 s), again at the slide's end (σmin depends on q2 only).
    assert_eq!(b.at_t, 1.0);
    assert!(model.fk(&b.path.at_q).translation.vector[0] > 0.655);
    assert_eq!(
        b.summary(),
        format!(
            "compliance bound (14) holds: margin {:.3} (inf sigma_min {:.3e} m/N at t = {:.3} s, sigma_max(Q) 3.000e-4 m/N)",
            b.margin(),
            b.path.inf_sigma_min,
            b.at_t
        )
    );
}

#[test]
fn a_violating_h0_is_refused_naming_the_point_and_the_admissible_h0() {
    let e = check(0.0015, BoundPolicy::Reject).expect_err("0.0015 violates (14)");
    assert_eq!(e.code(), RejectCode::ComplianceBound);
    assert_eq!(e.code().name(), "compliance_bound");
    assert_eq!(e.point(), Some(10));
    assert_eq!(e.to_string(), EXPECTED_0_0015);
    // Violated yet stable in the paper (Fig. 8): the sufficient bound still refuses it.
    let e = check(0.0005, BoundPolicy::Reject).expect_err("0.0005 violates (14)");
    assert_eq!(e.code(), RejectCode::ComplianceBound);
}

/// The rejection of the spec's path with H0 = 0.0015 (tests/tests/scenario_live_kazerooni1990.rs
/// expects the same text from the daemon).
const EXPECTED_0_0015: &str = "point 10: compliance bound (14) violated: inf sigma_min(J Kp^-1 J^T) along the path is 3.992e-4 m/N, at t = 1.000 s (sample 100 of 501, every 10 ms), q = [-0.850, 1.450] rad, not above sigma_max(Q) = 1.500e-3 m/N of [controllers.compliance] h0 (margin 0.266); admissible: h0 < 3.992e-4 m/N (bound = \"warn\" accepts with a warning)";

#[test]
fn warn_accepts_and_carries_the_violation() {
    let b = check(0.0015, BoundPolicy::Warn).expect("warn accepts");
    assert!(!b.satisfied());
    assert_eq!(b.summary(), format!("warning: {EXPECTED_0_0015}"));
}

#[test]
fn the_policy_is_read_from_the_section_and_unknown_values_are_refused() {
    let p: ComplianceParams = toml::from_str("bound = \"warn\"\n").unwrap();
    assert_eq!(p.bound, BoundPolicy::Warn);
    assert_eq!(ComplianceParams::default().bound, BoundPolicy::Reject);
    let e = toml::from_str::<ComplianceParams>("bound = \"ignore\"\n")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("unknown variant `ignore`, expected `reject` or `warn`"),
        "{e}"
    );
}

#[test]
fn a_stiff_position_controller_always_satisfies_the_bound() {
    // H0 = 0 (no compliance): sigma_max(Q) = 0, the margin is infinite.
    let b = check(0.0, BoundPolicy::Reject).unwrap();
    assert!(b.margin().is_infinite() && b.satisfied());
}
