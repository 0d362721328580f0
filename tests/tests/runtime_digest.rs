//! Fast-mode runs are bit-identical to the runs recorded before the architecture refactor
//! (issue 10): `armd --mode fast --duration 10 --summary` against `armd-plant`, for several
//! robots, controllers and plant environments, must report the same `state_digest` (FNV-1a
//! over the bits of every joint state the loop used) as when the expected values below were
//! taken, with the release binaries of commit 415a691 (the tree before issue 10).
//!
//! A change of any of these digests means the loop, a controller, a model or the simulator
//! computes something else than before: a behaviour change, to be justified and the value
//! updated in the same commit, never silently.

use armd_tests::run_fast;

/// A non-default, non-singular PUMA 560 pose (rad).
const Q0: &str = "0.3,0.5,-2.6,0.4,0.7,-0.5";
/// An end-effector push the controllers' model does not know: the arm deflects and the
/// controllers work.
const PUSH_PUMA: &str = "[environment]\nwrench = [20.0, -10.0, 5.0, 0.0, 1.0, 0.0]";
const PUSH_PLANAR: &str = "[environment]\nwrench = [5.0, -3.0, 0.0, 0.0, 0.0, 0.0]";
const PUSH_HYRISO: &str = "[environment]\nwrench = [0.2, -0.1, 0.0, 0.0, 0.0, 0.0]";
const NOISE: &str = "[faults]\nnoise_q = 1e-5\nnoise_qd = 1e-3\nnoise_seed = 42";

struct Case {
    robot: &'static str,
    controller: &'static str,
    plant_toml: &'static str,
    q0: Option<&'static str>,
    digest: &'static str,
}

const CASES: &[Case] = &[
    // The default robot at its default pose (Corke's qn), holding.
    Case {
        robot: "puma560",
        controller: "hold",
        plant_toml: "",
        q0: None,
        digest: "b5a74f85ef4c1afb",
    },
    Case {
        robot: "puma560",
        controller: "hybrid",
        plant_toml: "",
        q0: None,
        digest: "9b3895b144136145",
    },
    // Pushed, away from the default pose: every built-in controller.
    Case {
        robot: "puma560",
        controller: "hold",
        plant_toml: PUSH_PUMA,
        q0: Some(Q0),
        digest: "3ba5946567325d16",
    },
    Case {
        robot: "puma560",
        controller: "joint",
        plant_toml: PUSH_PUMA,
        q0: Some(Q0),
        digest: "8fed577496d367e2",
    },
    Case {
        robot: "puma560",
        controller: "hybrid",
        plant_toml: PUSH_PUMA,
        q0: Some(Q0),
        digest: "e7c0426efdce2c12",
    },
    Case {
        robot: "puma560",
        controller: "task",
        plant_toml: PUSH_PUMA,
        q0: Some(Q0),
        digest: "e7c0426efdce2c12",
    },
    Case {
        robot: "puma560",
        controller: "dls",
        plant_toml: PUSH_PUMA,
        q0: Some(Q0),
        digest: "e7c0426efdce2c12",
    },
    // Seeded sensor noise (the controller sees a moving state).
    Case {
        robot: "puma560",
        controller: "joint",
        plant_toml: NOISE,
        q0: Some(Q0),
        digest: "3f74de7b48507950",
    },
    // The other built-in robots, pushed.
    Case {
        robot: "elbow2",
        controller: "hold",
        plant_toml: PUSH_PLANAR,
        q0: None,
        digest: "af049bb2a57ce402",
    },
    Case {
        robot: "elbow2",
        controller: "joint",
        plant_toml: PUSH_PLANAR,
        q0: None,
        digest: "f2516ac292ae375e",
    },
    Case {
        robot: "ddarm",
        controller: "hold",
        plant_toml: PUSH_PLANAR,
        q0: None,
        digest: "95a12aed5e38b6eb",
    },
    Case {
        robot: "ddarm",
        controller: "joint",
        plant_toml: PUSH_PLANAR,
        q0: None,
        digest: "20946d0fc029b282",
    },
    Case {
        robot: "hyriso",
        controller: "hold",
        plant_toml: PUSH_HYRISO,
        q0: None,
        digest: "12dc2f10570a696d",
    },
    Case {
        robot: "hyriso",
        controller: "joint",
        plant_toml: PUSH_HYRISO,
        q0: None,
        digest: "562871389f4a0932",
    },
];

#[test]
fn fast_mode_state_digests_are_unchanged_since_before_the_refactor() {
    let mut differ = Vec::new();
    for (i, c) in CASES.iter().enumerate() {
        let mut plant_args = vec!["--robot", c.robot];
        if let Some(q0) = c.q0 {
            plant_args.extend(["--q0", q0]);
        }
        let s = run_fast(
            &format!("digest{i}"),
            10.0,
            c.plant_toml,
            &plant_args,
            &["--robot", c.robot, "--controller", c.controller],
        );
        assert_eq!(s["cycles"].as_u64(), Some(10_001), "{s}");
        assert_eq!(s["faults"], serde_json::json!([]), "{s}");
        let digest = s["state_digest"].as_str().unwrap_or("?");
        println!(
            "{} {} {:?}: {digest}",
            c.robot,
            c.controller,
            c.plant_toml.lines().nth(1).unwrap_or("at rest")
        );
        if digest != c.digest {
            differ.push(format!(
                "{} {} (case {i}): state digest {digest}, expected {}",
                c.robot, c.controller, c.digest
            ));
        }
    }
    assert!(differ.is_empty(), "{}", differ.join("\n"));
}
