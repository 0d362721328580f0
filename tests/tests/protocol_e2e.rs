//! The control protocol end to end, as processes: armd-plant (stepped) + armd (fast mode,
//! joint controller) + armctl. Submit/execute/succeed, rejections with their exact messages,
//! malformed and binary files, cancel, preemption, hold/resume, a 100 000-point trajectory,
//! and the daemon still running after all of it.
//!
//! Fast mode runs simulated time as fast as the plant answers, so trajectories here are long
//! in simulated time (tens of seconds) to leave room for a command in between.

mod protocol_rig;

use std::process::{Command, Stdio};
use std::time::Duration;

use armd_tests::{bin, f64s, status, wait_status};
use protocol_rig::Rig;
use serde_json::Value;

#[test]
fn submit_execute_succeed() {
    let mut rig = Rig::start("psub");
    let q = rig.q();
    let file = rig.sweep("sweep.csv", &q, 0.4, 3.0, 301);
    let (code, out) = rig.json(&["send", &file, "--wait", "--json"]);
    assert_eq!(code, 0, "{out:?}");
    assert_eq!(out[0]["accepted"], true);
    let id = out[0]["id"].as_u64().unwrap();
    assert_eq!(out[1]["id"].as_u64(), Some(id));
    assert_eq!(out[1]["state"], "succeeded", "{out:?}");
    let s = status(&rig.instance).unwrap();
    assert_eq!(s["trajectory"]["id"].as_u64(), Some(id));
    assert_eq!(s["trajectory"]["state"], "succeeded");
    let end = f64s(&s["q"]);
    assert!((end[0] - (q[0] + 0.4)).abs() < 0.02, "ended at {end:?}");
    // Controller switches, both ways, while holding.
    for name in ["hold", "joint"] {
        let (code, out) = rig.json(&["switch", name, "--json"]);
        assert_eq!(
            (code, out[0]["accepted"].clone()),
            (0, Value::Bool(true)),
            "{out:?}"
        );
        wait_status(&rig.instance, Duration::from_secs(30), |s| {
            s["controller"] == name
        })
        .unwrap_or_else(|| panic!("controller did not become {name}"));
    }
    rig.assert_alive();
}

#[test]
fn rejections_carry_code_point_joint_and_exact_message() {
    let mut rig = Rig::start("prej");
    let q = rig.q();
    // Point 3 puts joint 2 beyond its upper limit (3.927 rad).
    let mut text = String::from("t,q1,q2,q3,q4,q5,q6\n");
    for i in 0..5 {
        let mut p = q.clone();
        if i == 3 {
            p[1] = 4.6;
        }
        text.push_str(&format!(
            "{i},{}\n",
            p.iter()
                .map(|v| v.to_string())
                .collect::<Vec<_>>()
                .join(",")
        ));
    }
    let file = rig.write("limit.csv", text.as_bytes());
    let (code, out) = rig.json(&["send", &file, "--json"]);
    assert_eq!(code, 4);
    assert_eq!(
        out[0],
        serde_json::json!({
            "error": "rejected",
            "accepted": false,
            "code": "position_limit",
            "message": "point 3, joint 2: position 4.600 rad beyond limit [-0.785, 3.927]",
            "point": 3,
            "joint": 2,
        })
    );

    // Too fast between two points: checked along the interpolated path.
    let mut text = String::from("t,q1,q2,q3,q4,q5,q6\n");
    let row = |t: f64, d: f64| {
        let mut p = q.clone();
        p[0] += d;
        format!(
            "{t},{}\n",
            p.iter()
                .map(|v| v.to_string())
                .collect::<Vec<_>>()
                .join(",")
        )
    };
    text.push_str(&row(0.0, 0.0));
    text.push_str(&row(0.5, 1.0));
    let file = rig.write("fast.csv", text.as_bytes());
    let (code, out) = rig.json(&["send", &file, "--json"]);
    assert_eq!(code, 4);
    assert_eq!(out[0]["code"], "velocity_limit");
    assert_eq!(
        out[0]["message"],
        "point 0, joint 1: velocity 3.750 rad/s beyond limit [-3.000, 3.000] at t = 0.250 s, between points 0 and 1"
    );

    // Malformed CSV, binary garbage, a missing file: exit 3, the daemon is never asked.
    let file = rig.write("bad.csv", b"t,q1,q2,q3,q4,q5,q6\n0,1,2,3\n");
    let (code, out) = rig.json(&["send", &file, "--json"]);
    assert_eq!(code, 3);
    assert_eq!(out[0]["code"], "malformed");
    assert!(
        out[0]["message"]
            .as_str()
            .unwrap()
            .ends_with("bad.csv: line 2 (point 0): 4 fields, the header has 7"),
        "{out:?}"
    );
    let file = rig.write(
        "noise.bin",
        &[0x7f, b'E', b'L', b'F', 2, 1, 1, 0, 0, 0, 0xff, 0xfe],
    );
    let (code, out) = rig.json(&["send", &file, "--json"]);
    assert_eq!(code, 3);
    assert!(out[0]["message"]
        .as_str()
        .unwrap()
        .ends_with("file contains NUL bytes: not a text trajectory file (binary?)"));
    let (code, _) = rig.json(&["send", "/nonexistent/armd/trajectory.csv", "--json"]);
    assert_eq!(code, 3);
    // A task-space file with a non-unit quaternion.
    let file = rig.write(
        "quat.csv",
        b"t,x,y,z,qw,qx,qy,qz\n0,0.4,0.1,0.5,0.5,0,0,0\n",
    );
    let (code, out) = rig.json(&["send", &file, "--json", "--space", "task"]);
    assert_eq!(code, 4);
    assert_eq!(out[0]["code"], "not_unit_quaternion");
    assert_eq!(out[0]["point"], 0);

    let (code, out) = rig.json(&["switch", "no-such-controller", "--json"]);
    assert_eq!(code, 4);
    assert_eq!(out[0]["code"], "unknown_controller");
    // The list grows as controllers are registered; it always starts with the runtime's own.
    assert!(
        out[0]["message"]
            .as_str()
            .unwrap()
            .starts_with("unknown controller \"no-such-controller\" (available: hold, joint"),
        "{out:?}"
    );
    rig.assert_alive();
}

#[test]
fn cancel_stops_and_preemption_replaces() {
    let mut rig = Rig::start("pcan");
    let q = rig.q();
    // Cancel: a long trajectory (60 s simulated), cancelled while it runs.
    let long = rig.sweep("long.csv", &q, 0.5, 60.0, 601);
    let (code, out) = rig.json(&["send", &long, "--json"]);
    assert_eq!(code, 0, "{out:?}");
    let id = out[0]["id"].as_u64().unwrap();
    wait_status(&rig.instance, Duration::from_secs(30), |s| {
        s["trajectory"]["id"].as_u64() == Some(id)
    })
    .expect("trajectory started");
    let (code, out) = rig.json(&["cancel", "--json"]);
    assert_eq!((code, out[0]["accepted"].clone()), (0, Value::Bool(true)));
    let s = wait_status(&rig.instance, Duration::from_secs(30), |s| {
        s["trajectory"]["state"] != "executing"
    })
    .expect("cancel took effect");
    assert_eq!(s["trajectory"]["state"], "cancelled", "{s}");
    assert!(s["trajectory"]["fraction"].as_f64().unwrap() < 1.0);

    // Preemption: a second submission replaces the first; the first reports preempted.
    let q = rig.q();
    let first = rig.sweep("first.csv", &q, 0.3, 60.0, 601);
    let (_, out) = rig.json(&["send", &first, "--json"]);
    let first_id = out[0]["id"].as_u64().unwrap();
    let waiter = Command::new(bin("armctl"))
        .args([
            "--instance",
            &rig.instance,
            "send",
            &first,
            "--wait",
            "--json",
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    // The waiter submitted its own copy (preempting `first_id`); now preempt it too.
    std::thread::sleep(Duration::from_millis(300));
    let q = rig.q();
    let second = rig.sweep("second.csv", &q, -0.2, 2.0, 201);
    let (code, out) = rig.json(&["send", &second, "--wait", "--json"]);
    assert_eq!(code, 0, "{out:?}");
    assert!(out[0]["id"].as_u64().unwrap() > first_id + 1);
    assert_eq!(out[1]["state"], "succeeded");
    let waited = waiter.wait_with_output().unwrap();
    assert_eq!(
        waited.status.code(),
        Some(5),
        "a preempted trajectory is not a success"
    );
    let last: Value = serde_json::from_str(
        String::from_utf8_lossy(&waited.stdout)
            .lines()
            .last()
            .unwrap(),
    )
    .unwrap();
    assert_eq!(last["state"], "preempted", "{last}");
    rig.assert_alive();
}

#[test]
fn hold_pauses_resume_continues() {
    let mut rig = Rig::start("phold");
    let q = rig.q();
    let long = rig.sweep("long.csv", &q, 0.5, 40.0, 401);
    let (_, out) = rig.json(&["send", &long, "--json"]);
    let id = out[0]["id"].as_u64().unwrap();
    wait_status(&rig.instance, Duration::from_secs(30), |s| {
        s["trajectory"]["id"].as_u64() == Some(id)
    })
    .unwrap();
    let (code, out) = rig.json(&["hold", "--json"]);
    assert_eq!(code, 0);
    // Accepted means taken by the loop (not merely queued); the status says so.
    assert_eq!(out[0]["message"], "holding", "{out:?}");
    let s = wait_status(&rig.instance, Duration::from_secs(30), |s| {
        s["trajectory"]["held"] == true
    })
    .expect("status shows the hold");
    assert_eq!(s["trajectory"]["id"].as_u64(), Some(id));
    // Once held the fraction stops moving.
    std::thread::sleep(Duration::from_millis(500));
    let a = status(&rig.instance).unwrap()["trajectory"]["fraction"]
        .as_f64()
        .unwrap();
    std::thread::sleep(Duration::from_millis(500));
    let b = status(&rig.instance).unwrap()["trajectory"]["fraction"]
        .as_f64()
        .unwrap();
    assert_eq!(a, b, "held trajectory advanced");
    assert!(a < 1.0);
    let (code, _) = rig.json(&["resume", "--json"]);
    assert_eq!(code, 0);
    wait_status(&rig.instance, Duration::from_secs(30), |s| {
        s["trajectory"]["held"] == false
    })
    .expect("status shows the resume");
    let s = wait_status(&rig.instance, Duration::from_secs(300), |s| {
        s["trajectory"]["state"] != "executing"
    })
    .unwrap();
    assert_eq!(s["trajectory"]["state"], "succeeded", "{s}");
    rig.assert_alive();
}

#[test]
fn a_hundred_thousand_point_trajectory_travels_in_one_request() {
    let mut rig = Rig::start("pbig");
    let q = rig.q();
    let file = rig.sweep("big.csv", &q, 0.2, 100.0, 100_000);
    let (code, out) = rig.json(&["send", &file, "--json"]);
    assert_eq!(code, 0, "{out:?}");
    assert!(
        out[0]["message"]
            .as_str()
            .unwrap()
            .contains("100000 points"),
        "{out:?}"
    );
    rig.assert_alive();
}

#[test]
fn task_space_file_executes_under_the_joint_controller() {
    use armd_core::model::{puma560, JVec, RobotModel};
    let mut rig = Rig::start("ptask");
    let q = rig.q();
    let model = puma560();
    // Poses along a joint sweep (so every one is reachable on the current IK branch).
    let mut text = String::from("t,x,y,z,qw,qx,qy,qz\n");
    for i in 0..=200 {
        let t = 0.02 * i as f64;
        let s = 0.5 * (1.0 - (std::f64::consts::PI * t / 4.0).cos());
        let mut qi = JVec::<6>::from_column_slice(&q);
        qi[0] += 0.3 * s;
        qi[2] += 0.2 * s;
        let pose = model.fk(&qi);
        let (p, r) = (pose.translation.vector, pose.rotation);
        text.push_str(&format!(
            "{t},{},{},{},{},{},{},{}\n",
            p.x, p.y, p.z, r.w, r.i, r.j, r.k
        ));
    }
    let file = rig.write("task.csv", text.as_bytes());
    let (code, out) = rig.json(&["send", &file, "--space", "task", "--wait", "--json"]);
    assert_eq!(code, 0, "{out:?}");
    assert_eq!(out[1]["state"], "succeeded", "{out:?}");
    let end = f64s(&status(&rig.instance).unwrap()["q"]);
    assert!(
        (end[0] - (q[0] + 0.3)).abs() < 0.02 && (end[2] - (q[2] + 0.2)).abs() < 0.02,
        "ended at {end:?}"
    );
    rig.assert_alive();
}

#[test]
fn executor_settings_from_the_config_reach_the_loop() {
    // A path tolerance no real tracking meets: the trajectory must abort with that reason.
    let mut rig = Rig::start_with("pexec", "[executor]\npath_tolerance = 1e-9\n");
    let config = rig.json(&["send", "/dev/null", "--json"]).1;
    assert_eq!(
        config[0]["code"], "malformed",
        "an empty file is refused: {config:?}"
    );
    let q = rig.q();
    let file = rig.sweep("sweep.csv", &q, 0.3, 2.0, 201);
    let (code, out) = rig.json(&["send", &file, "--wait", "--json"]);
    assert_eq!(code, 5, "{out:?}");
    assert_eq!(out[1]["state"], "aborted");
    assert_eq!(out[1]["abort_reason"], "path_tolerance");
    rig.assert_alive();
}
