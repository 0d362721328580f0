//! `--robot R` starts with the built-in defaults for every built-in robot (issue 9, section
//! 9: `--robot elbow2` failed with the PUMA 560's six-joint gains): a fast-mode daemon against
//! `armd-plant --robot R` runs 0.5 s with each of the two built-in joint controllers and
//! holds the plant's start pose.

use armd_tests::{f64s, run_fast};

/// The plant's default start pose per robot (docs/runtime.md): Corke's qn for the PUMA 560,
/// zero for the others (inside their limits).
fn start_pose(robot: &str) -> Vec<f64> {
    match robot {
        "puma560" => vec![
            0.0,
            std::f64::consts::FRAC_PI_4,
            -std::f64::consts::PI,
            0.0,
            std::f64::consts::FRAC_PI_4,
            0.0,
        ],
        "hyriso" => vec![0.0; 6],
        _ => vec![0.0; 2],
    }
}

#[test]
fn regression_elbow2_failed_with_six_joint_gains_every_built_in_robot_starts_with_defaults() {
    for robot in armd_core::model::ROBOT_NAMES {
        for controller in ["hold", "joint"] {
            let summary = run_fast(
                &format!("robot{robot}"),
                0.5,
                "",
                &["--robot", robot],
                &["--robot", robot, "--controller", controller],
            );
            assert_eq!(summary["cycles"], 501, "{robot} {controller}: {summary}");
            let q = f64s(&summary["q"]);
            let q0 = start_pose(robot);
            assert_eq!(q.len(), q0.len(), "{robot}");
            let err = q
                .iter()
                .zip(&q0)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            println!("{robot} {controller}: max |q - q0| after 0.5 s = {err:.3e} rad");
            assert!(
                err < 1e-3,
                "{robot} {controller}: {err} rad from the start pose"
            );
        }
    }
}
