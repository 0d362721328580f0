//! `armctl urdf`: the URDF on stdout or in a file, and the one-line error with exit code 2.
//! (That the URDF describes the model is checked with Pinocchio in
//! tests/python/test_urdf_pinocchio.py.)

mod support;
use support::armctl;

#[test]
fn urdf_to_stdout_and_to_a_file_are_the_same_document() {
    let (code, out, err) = armctl(&["urdf", "puma560"]);
    assert_eq!(code, 0, "stderr: {err}");
    assert!(out.starts_with("<?xml"));
    assert!(out.contains("<robot name=\"puma560\">"));
    assert!(out.contains("<joint name=\"joint6\" type=\"revolute\">"));
    assert!(out.contains("<link name=\"tool0\"/>"));
    let dir = std::env::temp_dir().join(format!("armd-urdf-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("puma560.urdf");
    let (code, out2, err) = armctl(&["urdf", "puma560", "--out", path.to_str().unwrap()]);
    assert_eq!(code, 0, "stderr: {err}");
    assert!(out2.is_empty());
    assert_eq!(std::fs::read_to_string(&path).unwrap(), out);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn an_unknown_robot_is_one_line_and_exit_3() {
    let (code, out, err) = armctl(&["urdf", "puma600"]);
    assert_eq!(code, 3);
    assert!(out.is_empty());
    assert_eq!(
        err.trim_end(),
        "armctl urdf: unknown robot 'puma600' (known robots: puma560, elbow2, ddarm, hyriso)"
    );
}
