//! `armctl model`: output keys and values, and the one-line errors with exit code 2.

mod support;
use support::armctl;

const QN: &str = "0,0.7853981633974483,-3.141592653589793,0,0.7853981633974483,0";

#[test]
fn puma560_json_at_qn_has_every_key_and_the_reference_gravity() {
    let (code, out, err) = armctl(&["model", "puma560", "--q", QN, "--json"]);
    assert_eq!(code, 0, "stderr: {err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    for key in [
        "fk",
        "jacobian",
        "jdot_qd",
        "mass_matrix",
        "gravity",
        "coriolis",
        "friction",
        "inverse_dynamics",
        "singular",
        "det_jacobian",
    ] {
        assert!(v.get(key).is_some(), "missing {key}");
    }
    let g: Vec<f64> = v["gravity"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    let want = [0.0, 31.6399, 6.0351, 0.0, 0.0283, 0.0];
    for (a, b) in g.iter().zip(want) {
        assert!((a - b).abs() < 1e-4, "{g:?}");
    }
    // Inertia with armature (roboticstoolbox: M[0][0] = 3.6594 at qn).
    assert!((v["mass_matrix"][0][0].as_f64().unwrap() - 3.659375).abs() < 1e-6);
    assert_eq!(v["jacobian"].as_array().unwrap().len(), 6);
    assert_eq!(v["fk"].as_array().unwrap().len(), 4);
    let s = &v["singular"];
    assert!((s["boundary"].as_f64().unwrap() + 0.4318).abs() < 1e-12);
    assert!((s["wrist"].as_f64().unwrap() - std::f64::consts::FRAC_1_SQRT_2).abs() < 1e-12);
    // det J = a2 * boundary * interior * wrist.
    let det = v["det_jacobian"].as_f64().unwrap();
    let prod = 0.4318
        * s["boundary"].as_f64().unwrap()
        * s["interior"].as_f64().unwrap()
        * s["wrist"].as_f64().unwrap();
    assert!((det.abs() - prod.abs()).abs() < 1e-12);
}

#[test]
fn rigid_drops_armature_and_friction() {
    let (_, out, _) = armctl(&[
        "model",
        "puma560",
        "--q",
        QN,
        "--qd",
        "1,1,1,1,1,1",
        "--rigid",
        "--json",
    ]);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert!(v["friction"]
        .as_array()
        .unwrap()
        .iter()
        .all(|x| x.as_f64().unwrap() == 0.0));
    // roboticstoolbox rigid M[0][0] at qn = 2.8753 (without Jm G^2 = 0.78403).
    assert!((v["mass_matrix"][0][0].as_f64().unwrap() - 2.8753454435107897).abs() < 1e-9);
    let (_, out, _) = armctl(&[
        "model",
        "puma560",
        "--q",
        QN,
        "--qd",
        "1,1,1,1,1,1",
        "--json",
    ]);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    // Joint 1 friction: -|G| (B |G| + Tc+) = -62.6111 (0.00148 * 62.6111 + 0.395).
    let f1 = v["friction"][0].as_f64().unwrap();
    assert!(
        (f1 + 62.6111 * (0.00148 * 62.6111 + 0.395)).abs() < 1e-9,
        "{f1}"
    );
}

#[test]
fn planar_robots_report_z_zero_and_a_determinant() {
    let (code, out, _) = armctl(&["model", "elbow2", "--q", "0.3,-1.2", "--json"]);
    assert_eq!(code, 0);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["fk"][2][3].as_f64().unwrap(), 0.0);
    // Square planar Jacobian: det = L1 L2 sin(q2).
    assert_eq!(v["det_jacobian_kind"], "det");
    assert!((v["det_jacobian"].as_f64().unwrap() - (-1.2f64).sin()).abs() < 1e-12);
    let (code, out, _) = armctl(&["model", "hyriso", "--q", "0.1,0.2,0.3,0.4,0.5,0.6"]);
    assert_eq!(code, 0);
    assert!(out.contains("sqrt_det_jjt"), "{out}");
    assert!(out.contains("inverse_dynamics"));
}

#[test]
fn bad_input_gets_one_line_naming_the_argument_and_exit_3() {
    let cases: [(&[&str], &str); 6] = [
        (
            &["model", "puma600", "--q", "0"],
            "armctl model: unknown robot 'puma600' (known robots: puma560, elbow2, ddarm, hyriso)",
        ),
        (
            &["model", "puma560", "--q", "1,2,3"],
            "armctl model: --q: expected 6 comma-separated values for puma560, got 3",
        ),
        (
            &["model", "elbow2", "--q", "1,2", "--qd", "1,x"],
            "armctl model: --qd: value 2 ('x') is not a number",
        ),
        (
            &["model", "elbow2", "--q", "1,2", "--qdd", "NaN,1"],
            "armctl model: --qdd: value 1 (NaN) is not finite",
        ),
        (
            &["model", "elbow2", "--q", "-inf,2"],
            "armctl model: --q: value 1 (-inf) is not finite",
        ),
        (
            &["model", "elbow2", "--q", "1,,2"],
            "armctl model: --q: value 2 ('') is not a number",
        ),
    ];
    for (args, message) in cases {
        let (code, out, err) = armctl(args);
        // 3 (bad input), not 2: 2 is clap's, for a command line that does not parse.
        assert_eq!(code, 3, "{args:?}");
        assert_eq!(err, format!("{message}\n"), "{args:?}");
        assert!(out.is_empty());
    }
}

/// `--compliance-bound` against the closed form of the planar 2R arm and the spec's figure
/// (Kazerooni 1990 on ddarm: σmin(J Kp⁻¹ Jᵀ) ≈ 4.13e-4 m/N at (0.65, ∓0.15) m, Kp = 300, 150).
#[test]
fn compliance_bound_of_the_ddarm_matches_the_closed_form_and_the_spec() {
    let (l1, l2, kp1, kp2) = (0.5f64, 0.4f64, 300.0f64, 150.0f64);
    let (x, y) = (0.65f64, -0.15f64);
    let q2 = ((x * x + y * y - l1 * l1 - l2 * l2) / (2.0 * l1 * l2)).acos();
    let q1 = y.atan2(x) - (l2 * q2.sin()).atan2(l1 + l2 * q2.cos());
    let q = format!("{q1},{q2}");
    let (code, out, err) = armctl(&[
        "model",
        "ddarm",
        "--q",
        &q,
        "--compliance-bound",
        "--kp",
        "300,150",
        "--json",
    ]);
    assert_eq!(code, 0, "stderr: {err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let b = &v["compliance_bound"];
    let smin = b["sigma_min_m_per_n"].as_f64().unwrap();
    // Closed form: J of the planar 2R arm, C = J Kp⁻¹ Jᵀ, smallest eigenvalue of the 2x2.
    let (s1, c1, s12, c12) = (q1.sin(), q1.cos(), (q1 + q2).sin(), (q1 + q2).cos());
    let j = [
        [-l1 * s1 - l2 * s12, -l2 * s12],
        [l1 * c1 + l2 * c12, l2 * c12],
    ];
    let c = |a: usize, b: usize| j[a][0] * j[b][0] / kp1 + j[a][1] * j[b][1] / kp2;
    let (a, d, o) = (c(0, 0), c(1, 1), c(0, 1));
    let closed = (a + d) / 2.0 - (((a - d) / 2.0).powi(2) + o * o).sqrt();
    assert!((smin - closed).abs() < 1e-12 * closed, "{smin} vs {closed}");
    assert!((smin - 4.13e-4).abs() < 0.005e-4, "{smin}");
    assert_eq!(b["max_admissible_h0_m_per_n"].as_f64().unwrap(), smin);
    // The text table says the same.
    let (_, table, _) = armctl(&[
        "model",
        "ddarm",
        "--q",
        &q,
        "--compliance-bound",
        "--kp",
        "300,150",
    ]);
    assert!(
        table.contains("compliance bound (Kazerooni 1990, kp [300.0, 150.0] N m/rad)"),
        "{table}"
    );
}

#[test]
fn compliance_bound_errors_are_one_line_with_exit_code_3() {
    let (code, _, err) = armctl(&[
        "model",
        "puma560",
        "--q",
        QN,
        "--compliance-bound",
        "--kp",
        "1,1,1,1,1,1",
    ]);
    assert_eq!(code, 3);
    assert_eq!(
        err,
        "armctl model: compliance bound: robot puma560 has 3 translational task rows for 6 joints (the \
         bound needs a square position Jacobian: a planar arm with 2 joints)\n"
    );
    let (code, _, err) = armctl(&[
        "model",
        "ddarm",
        "--q",
        "0,1",
        "--compliance-bound",
        "--kp",
        "300",
    ]);
    assert_eq!(code, 3);
    assert_eq!(
        err,
        "armctl model: --kp: expected 2 comma-separated values for ddarm, got 1\n"
    );
    let (code, _, err) = armctl(&[
        "model",
        "ddarm",
        "--q",
        "0,1",
        "--compliance-bound",
        "--kp",
        "300,-1",
    ]);
    assert_eq!(code, 3);
    assert!(
        err.starts_with("armctl model: compliance bound: kp must be symmetric positive definite"),
        "{err}"
    );
}
