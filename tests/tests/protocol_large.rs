//! Large requests do not block control (issue 9 §3): the point count is checked before
//! anything is decoded (daemon) or built (client), and hold never waits behind a validation.
//!
//! Memory figures of the daemon are printed (run with `--nocapture`), never asserted.

mod protocol_rig;

use std::time::Duration;

use armctl::client::{ArmClient, PointLimit, Reply};
use armd_core::trajectory::{JointWaypoint, RejectCode, TrajectoryError, Waypoints};
use armd_core::wire::{ControlPoint, ControlRequestHeader, RequestKind};
use armd_tests::{status, wait_status};
use protocol_rig::Rig;

fn joint_header() -> ControlRequestHeader {
    ControlRequestHeader {
        kind: RequestKind::SubmitTrajectory as u32,
        dof: 6,
        ..Default::default()
    }
}

#[test]
fn regression_ten_million_point_request_is_rejected_before_decoding() {
    let mut rig = Rig::start("plarge");
    let q = rig.q();
    let before = rig.daemon_memory();
    let mut client = ArmClient::connect(&rig.instance).unwrap();
    client.set_point_limit(PointLimit::DaemonOnly);
    const N: usize = 10_000_000;
    // 2 GB of points written straight into shared memory: a legal-looking slow sweep.
    let reply = client
        .submit_encoded(joint_header(), N, |i| {
            let mut p = ControlPoint {
                t: i as f64 * 1e-3,
                ..Default::default()
            };
            p.values[..6].copy_from_slice(&q);
            p
        })
        .unwrap();
    let after = rig.daemon_memory();
    let limit = 1_000_000;
    let expected = TrajectoryError::TooManyPoints {
        point: limit,
        count: N,
        limit,
    };
    assert_eq!(
        reply,
        Reply::Rejected {
            code: RejectCode::TooManyPoints as u16,
            point: Some(limit),
            joint: None,
            message: format!("{expected} ([trajectory] max_points)"),
        }
    );
    // Refused on its length alone: it never reached the validation worker.
    let log = rig.daemon.stderr_text();
    assert!(log.contains("submission refused before decoding: too many points"));
    assert!(!log.contains("validating submission"), "{log}");
    armd_tests::figure(
        "oversized request (10^7 points)",
        &format!(
            "refused before decoding; daemon VmRSS {} -> {} kB, VmHWM {} -> {} kB, VmLck {} -> {} kB",
            before.0, after.0, before.1, after.1, before.2, after.2
        ),
    );
    // The client refuses the same before building anything, once it knows the limit.
    client.set_point_limit(PointLimit::FromDaemon);
    let mut refused = 0;
    let reply = client
        .submit_encoded(joint_header(), N, |_| {
            refused += 1;
            ControlPoint::default()
        })
        .unwrap();
    assert_eq!(
        refused, 0,
        "the client encoded points of a request it refuses"
    );
    assert_eq!(reply.code_name(), Some("too_many_points"), "{reply:?}");
    assert_eq!(
        rig.daemon
            .stderr_text()
            .matches("submission refused before decoding")
            .count(),
        1,
        "the second request reached the daemon"
    );
    let (code, out) = rig.json(&["hold", "--json"]);
    assert_eq!(code, 0, "{out:?}");
    rig.assert_alive();
}

#[test]
fn armctl_refuses_a_file_longer_than_the_daemon_limit_before_sending() {
    let rig = Rig::start_with("plimit", "[trajectory]\nmax_points = 100\n");
    let q = rig.q();
    let file = rig.sweep("long.csv", &q, 0.1, 10.0, 101);
    let (code, out) = rig.json(&["send", &file, "--json"]);
    assert_eq!(code, 4, "{out:?}");
    assert_eq!(
        out[0],
        serde_json::json!({
            "error": "rejected",
            "accepted": false,
            "code": "too_many_points",
            "message": format!(
                "{} (the daemon's [trajectory] max_points; refused by armctl before sending)",
                TrajectoryError::TooManyPoints { point: 100, count: 101, limit: 100 }
            ),
            "point": 100,
            "joint": null,
        })
    );
    assert!(!rig.daemon.stderr_text().contains("submission"));
    let file = rig.sweep("ok.csv", &q, 0.1, 10.0, 100);
    let (code, out) = rig.json(&["send", &file, "--json"]);
    assert_eq!(code, 0, "{out:?}");
}

#[test]
fn regression_hold_is_answered_and_applied_while_a_million_point_trajectory_validates() {
    let mut rig = Rig::start("pvalid");
    let q = rig.q();
    // Something to hold: a long trajectory running.
    let long = rig.sweep("long.csv", &q, 0.4, 120.0, 1201);
    let (code, out) = rig.json(&["send", &long, "--json"]);
    assert_eq!(code, 0, "{out:?}");
    let running = out[0]["id"].as_u64().unwrap();
    wait_status(&rig.instance, Duration::from_secs(30), |s| {
        s["trajectory"]["id"].as_u64() == Some(running)
    })
    .expect("trajectory started");

    // A legal 10^6-point trajectory (1000 s, 1 ms apart; an approach segment is prepended
    // since the arm moves), submitted from another thread: it takes seconds to validate.
    let instance = rig.instance.clone();
    let start_q = q.clone();
    let submit = std::thread::spawn(move || {
        let points: Vec<JointWaypoint> = (0..1_000_000)
            .map(|i| {
                let t = i as f64 * 1e-3;
                let mut p = start_q.clone();
                p[1] += 0.05 * (1.0 - (t * 0.01).cos());
                JointWaypoint::new(t, &p)
            })
            .collect();
        let mut client = ArmClient::connect(&instance).unwrap();
        client.set_timeout(Duration::from_secs(600));
        client.submit(&Waypoints::Joint(points)).unwrap()
    });
    // Submission 1 was the running trajectory; this is submission 2.
    let validating = rig.wait_log_line("validating submission 2", Duration::from_secs(120));

    let (code, out) = rig.json(&["hold", "--json"]);
    assert_eq!(code, 0, "{out:?}");
    assert_eq!(out[0]["message"], "holding", "{out:?}");
    // Applied: the running trajectory is held.
    let s = wait_status(&rig.instance, Duration::from_secs(30), |s| {
        s["trajectory"]["held"] == true
    })
    .expect("the hold took effect");
    assert_eq!(s["trajectory"]["id"].as_u64(), Some(running));

    let reply = submit.join().unwrap();
    assert_eq!(
        reply,
        Reply::Rejected {
            code: RejectCode::Superseded as u16,
            point: None,
            joint: None,
            message: "superseded: a hold arrived while this submission was being validated; nothing of it was executed".into(),
        }
    );
    let finished = rig.wait_log_line(
        "validation of submission 2 finished",
        Duration::from_secs(600),
    );
    let hold = rig.log_line("hold: taken by the loop").unwrap();
    let superseded = rig.log_line("superseded by a hold (answered)").unwrap();
    // The order of events: validation started, then the hold applied and the submission
    // answered, both before the validation ended. The hold's "taken by the loop" line (safety
    // server) and the "superseded" line (control server) come from two threads that both
    // react to the same hold, so their order between themselves is not fixed.
    assert!(
        validating < hold && validating < superseded && hold < finished && superseded < finished,
        "order: validating {validating}, hold {hold}, superseded {superseded}, finished {finished}\n{}",
        rig.daemon.stderr_text()
    );
    // Logged when the control server next polls the worker, just after the worker's line.
    rig.wait_log_line(
        "was superseded while it was validated; its result is discarded",
        Duration::from_secs(30),
    );
    // Nothing of it ran: the held trajectory is still the running one.
    let s = status(&rig.instance).unwrap();
    assert_eq!(s["trajectory"]["id"].as_u64(), Some(running), "{s}");
    assert_eq!(s["trajectory"]["held"], true, "{s}");
    let mem = rig.daemon_memory();
    println!(
        "daemon memory after a 10^6-point validation: VmRSS {} kB, VmHWM {} kB, VmLck {} kB",
        mem.0, mem.1, mem.2
    );
    rig.assert_alive();
}
