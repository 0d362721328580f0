//! Issue 17 §1.3: control requests carry a client identity (name, uid, pid) into the status
//! and the recording. Over iceoryx2 (the service user's transport, as in these tests) the ids
//! are declared by the client; the socket's verified ids are tested in security_socket.rs.

mod protocol_rig;

use std::process::Command;

use armd_tests::bin;
use protocol_rig::Rig;
use serde_json::Value;

fn uid() -> u32 {
    // SAFETY: getuid has no preconditions.
    unsafe { libc::getuid() }
}

/// The status's `last_command` once its `count` reached `count` (the status thread publishes
/// at its rate: a status read right after a command may predate it).
fn last_command_after(rig: &Rig, count: u64) -> Value {
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(10);
    loop {
        let (code, out) = rig.json(&["status", "--json"]);
        assert_eq!(code, 0);
        let last = out[0]["last_command"].clone();
        if last["count"].as_u64() >= Some(count) || std::time::Instant::now() > deadline {
            return last;
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
}

#[test]
fn the_last_command_and_the_recording_name_each_commanding_client() {
    let rig = Rig::start("ident");
    let rec = rig.dir.join("rec");
    let rec_arg = rec.to_str().unwrap();
    let (code, _, err) = rig.armctl_full(&[
        "--client-name",
        "rec-tool",
        "record",
        "start",
        "--dir",
        rec_arg,
    ]);
    assert_eq!(code, 0, "{err}");
    let q = rig.q();
    let file = rig.sweep("id.csv", &q, 0.2, 0.5, 51);
    let (code, out, err) =
        rig.armctl_full(&["--client-name", "cell-7", "send", &file, "--wait", "--json"]);
    assert_eq!(code, 0, "{out:?} {err}");
    // A rejected command is noted as well as an accepted one.
    let (code, _, _) = rig.armctl_full(&["--client-name", "cell-7", "switch", "no-such"]);
    assert_eq!(code, 4);
    let last = &last_command_after(&rig, 3);
    assert_eq!(last["request"], "switch_controller", "{last}");
    assert_eq!(last["accepted"], false, "{last}");
    assert_eq!(last["code"], "unknown_controller", "{last}");
    assert_eq!(last["client"], "cell-7", "{last}");
    assert_eq!(last["uid"], uid(), "{last}");
    assert_eq!(last["transport"], "iceoryx2", "{last}");
    assert_eq!(last["verified"], false, "{last}");
    assert!(last["pid"].as_u64().unwrap() > 0, "{last}");
    // record start, submit, switch: three commands so far (reads do not count).
    assert_eq!(last["count"], 3, "{last}");
    // The default name, on the safety service.
    let (code, _) = rig.armctl(&["hold"]);
    assert_eq!(code, 0);
    let last = &last_command_after(&rig, 4);
    assert_eq!(
        (&last["request"], &last["client"], &last["accepted"]),
        (
            &Value::from("hold"),
            &Value::from("armctl"),
            &Value::from(true)
        ),
        "{last}"
    );
    let (code, _) = rig.armctl(&["resume"]);
    assert_eq!(code, 0);
    let (code, _, err) = rig.armctl_full(&["record", "stop"]);
    assert_eq!(code, 0, "{err}");

    // The recording: one client_request event per command while it recorded.
    let files: Vec<String> = std::fs::read_dir(&rec)
        .unwrap()
        .map(|e| e.unwrap().path().to_string_lossy().into_owned())
        .filter(|p| p.ends_with(".mcap"))
        .collect();
    assert_eq!(files.len(), 1, "{files:?}");
    let out = Command::new(bin("armctl"))
        .args(["replay", "--summary", "--json"])
        .args(&files)
        .output()
        .unwrap();
    assert!(out.status.success(), "{out:?}");
    let sum: Value = serde_json::from_slice(
        String::from_utf8_lossy(&out.stdout)
            .lines()
            .next()
            .unwrap()
            .as_bytes(),
    )
    .unwrap();
    let requests: Vec<&str> = sum["client_requests"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["request"].as_str().unwrap())
        .collect();
    let me = format!("(uid {}, pid ", uid());
    let expect = [
        "start_recording from rec-tool ",
        "submit_trajectory from cell-7 ",
        "switch_controller from cell-7 ",
        "hold from armctl ",
        "resume from armctl ",
    ];
    assert_eq!(requests.len(), expect.len(), "{requests:#?}");
    for (got, want) in requests.iter().zip(expect) {
        assert!(
            got.starts_with(&format!("{want}{me}")) && got.contains(", iceoryx2): "),
            "{got:?} is not {want:?}"
        );
    }
    assert!(
        requests[1].contains(": accepted (trajectory 1: 51 points"),
        "{}",
        requests[1]
    );
    assert!(
        requests[2].contains(": rejected (unknown_controller): unknown controller \"no-such\""),
        "{}",
        requests[2]
    );
    // The human summary lists them too.
    let text = Command::new(bin("armctl"))
        .args(["replay", "--summary"])
        .args(&files)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&text.stdout);
    assert!(text.contains("clients:   5 commanding requests"), "{text}");
    // Identity is not resimulated state: the recording still verifies.
    let verify = Command::new(bin("armctl"))
        .args(["replay", "--verify"])
        .args(&files)
        .output()
        .unwrap();
    assert!(verify.status.success(), "{verify:?}");
}

#[test]
fn a_client_name_that_is_not_printable_or_too_long_is_a_usage_error() {
    for (name, why) in [
        ("two words", "only printable ASCII without spaces"),
        (&"n".repeat(33)[..], "is longer than 32 bytes"),
    ] {
        let out = Command::new(bin("armctl"))
            .args(["--client-name", name, "status"])
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2), "{out:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains("--client-name") && err.contains(why), "{err}");
    }
}
