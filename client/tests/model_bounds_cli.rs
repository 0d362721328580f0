//! `armctl model <robot> --bounds [--json]`: keys, the PUMA's reference values, and the
//! one-line errors with exit code 2.

mod support;
use support::armctl;

#[test]
fn puma560_bounds_as_json_without_a_state() {
    let (code, out, err) = armctl(&["model", "puma560", "--bounds", "--json"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["robot"], "puma560");
    assert_eq!(v["samples"], 3000);
    assert_eq!(v["seed"], 1);
    let k_m = v["mass"]["norm"]["sampled"].as_f64().unwrap();
    assert!((k_m - 5.55).abs() < 0.05, "{k_m}");
    assert_eq!(v["mass"]["rows"].as_array().unwrap().len(), 6);
    assert_eq!(v["mass"]["norm"]["q"].as_array().unwrap().len(), 6);
    let k_c = v["coriolis"]["norm"]["sampled"].as_f64().unwrap();
    assert!((k_c - 1.50).abs() < 0.03, "{k_c}");
    assert!(v["coriolis"]["norm"]["qd"].is_array());
    let g2 = v["gravity"]["rows"][1]["sampled"].as_f64().unwrap();
    assert!((g2 - 46.0).abs() < 0.5, "{g2}");
    let coulomb = v["friction"]["coulomb"][0].as_f64().unwrap();
    assert!((coulomb - 27.24).abs() < 0.01, "{coulomb}");
}

#[test]
fn safety_factor_scales_the_bounds_and_the_text_form_names_them() {
    let (code, out, _) = armctl(&[
        "model",
        "elbow2",
        "--bounds",
        "--json",
        "--safety-factor",
        "1.5",
        "--samples",
        "500",
    ]);
    assert_eq!(code, 0);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let g = &v["gravity"]["norm"];
    // serde_json's default float parsing may be one ulp off: compare relatively.
    let (bound, sampled) = (g["bound"].as_f64().unwrap(), g["sampled"].as_f64().unwrap());
    assert!(
        (bound / (1.5 * sampled) - 1.0).abs() < 1e-15,
        "{bound} vs {sampled}"
    );
    let (code, out, _) = armctl(&["model", "ddarm", "--bounds"]);
    assert_eq!(code, 0);
    for needle in [
        "k_M = sup |M|_2",
        "k_C = sup |C|_2/|qd|",
        "k_G = sup |g|",
        "Coulomb friction",
    ] {
        assert!(out.contains(needle), "{needle} in\n{out}");
    }
}

#[test]
fn bad_bounds_settings_are_one_line_and_exit_3() {
    let cases: [(&[&str], &str); 3] = [
        (
            &["model", "elbow2", "--bounds", "--safety-factor", "0.5"],
            "armctl model: bounds: safety_factor = 0.5 must be finite and >= 1",
        ),
        (
            &["model", "elbow2", "--bounds", "--samples", "0"],
            "armctl model: bounds: samples = 0 must be at least 1",
        ),
        (
            &["model", "elbow2", "--bounds", "--qd-bound", "1,x"],
            "armctl model: --qd-bound: value 2 ('x') is not a number",
        ),
    ];
    for (args, message) in cases {
        let (code, out, err) = armctl(args);
        assert_eq!(code, 3, "{args:?}");
        assert_eq!(err, format!("{message}\n"), "{args:?}");
        assert!(out.is_empty());
    }
}
