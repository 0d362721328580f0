//! armctl as a script sees it, against a fast-mode daemon (issue 18 §3): a rejection is exit 4
//! with the reject code in the JSON error object; progress and `status --watch` write plain
//! lines (no escape codes, no carriage returns) into a pipe; `armctl record start | status |
//! stop`: the status says recording into the file, and stop leaves a finished recording that
//! `replay --verify` accepts. (No daemon, usage errors
//! and the JSON form of every offline verb: client/tests/cli_json.rs; a verify mismatch, exit
//! 8: record_verify.rs; a run that does not succeed, exit 5: protocol_faults.rs.)

mod protocol_rig;

use std::io::{BufRead, BufReader};

use armctl::exit_code;
use armd_tests::{bin, fresh_dir, mcap_files};
use protocol_rig::Rig;

fn assert_plain(what: &str, text: &str) {
    assert!(
        !text.contains('\x1b') && !text.contains('\r'),
        "{what}: escape code or carriage return in {text:?}"
    );
}

#[test]
fn a_rejection_is_exit_4_with_the_reject_code_in_the_error_object() {
    let rig = Rig::start("clirej");
    let q = rig.q();
    let mut far = q.clone();
    far[0] += 100.0;
    let row = |t: f64, q: &[f64]| {
        let q: Vec<String> = q.iter().map(|v| v.to_string()).collect();
        format!("{t},{}\n", q.join(","))
    };
    let text = format!("t,q1,q2,q3,q4,q5,q6\n{}{}", row(0.0, &q), row(1.0, &far));
    let file = rig.write("far.csv", text.as_bytes());
    let (code, out) = rig.json(&["--json", "send", &file]);
    assert_eq!(code, i32::from(exit_code::REJECTED), "{out:?}");
    assert_eq!(out.len(), 1, "{out:?}");
    assert_eq!(out[0]["error"], "rejected", "{out:?}");
    assert_eq!(out[0]["code"], "position_limit", "{out:?}");
    assert_eq!(out[0]["accepted"], false, "{out:?}");
    let message = out[0]["message"].as_str().unwrap().to_string();
    // Text form: the same exit code, the daemon's message on one stderr line.
    let (code, lines, stderr) = rig.armctl_full(&["send", &file]);
    assert_eq!(code, i32::from(exit_code::REJECTED));
    assert!(lines.is_empty(), "{lines:?}");
    assert_eq!(
        stderr.trim_end(),
        format!("rejected (position_limit): {message}")
    );
}

#[test]
fn progress_and_status_watch_write_plain_lines_into_a_pipe() {
    let rig = Rig::start("clipipe");
    let q = rig.q();
    let file = rig.sweep("short.csv", &q, 0.1, 1.0, 11);
    let (code, lines, stderr) = rig.armctl_full(&["send", &file, "--wait"]);
    assert_eq!(code, 0, "{lines:?} {stderr}");
    assert_plain("send --wait", &format!("{}{stderr}", lines.join("\n")));
    assert!(
        stderr.lines().any(|l| l.starts_with("progress ")),
        "no plain progress line: {stderr}"
    );
    assert!(
        lines.last().is_some_and(|l| l.ends_with(": succeeded")),
        "{lines:?}"
    );

    // status --watch into a pipe: one line per update.
    let mut watch = rig.armctl_spawn(&["status", "--watch"]);
    let stdout = watch.stdout.take().unwrap();
    let updates: Vec<String> = BufReader::new(stdout)
        .lines()
        .take(3)
        .map(|l| l.expect("reading armctl status --watch"))
        .collect();
    watch.kill().unwrap();
    watch.wait().unwrap();
    assert_eq!(updates.len(), 3, "{updates:?}");
    for u in &updates {
        assert_plain("status --watch", u);
        assert!(
            u.contains(" | controller joint") && u.contains("deadline misses"),
            "{u}"
        );
    }
}

#[test]
fn record_start_status_stop_leaves_a_recording_that_verifies() {
    let rig = Rig::start("clirec");
    let dir = fresh_dir("cli-record", "rec");
    let d = dir.to_str().unwrap();
    let (code, out) = rig.json(&["record", "start", "--dir", d, "--json"]);
    assert_eq!(code, 0, "{out:?}");
    assert_eq!(out[0]["recording"], true, "{out:?}");
    let file = out[0]["file"].as_str().unwrap().to_string();
    assert!(file.starts_with(d) && file.ends_with(".mcap"), "{file}");

    let (code, out) = rig.json(&["record", "status", "--json"]);
    assert_eq!(code, 0, "{out:?}");
    assert_eq!(out[0]["recording"], true, "{out:?}");
    assert_eq!(out[0]["file"], file.as_str(), "{out:?}");
    assert_eq!(out[0]["fault"], serde_json::Value::Null, "{out:?}");
    let (code, lines, _) = rig.armctl_full(&["record", "status"]);
    assert_eq!(code, 0);
    assert!(
        lines[0].starts_with(&format!("recording into {file} | ")),
        "{lines:?}"
    );

    // A second start while recording: rejected, naming the file.
    let (code, out) = rig.json(&["record", "start", "--dir", d, "--json"]);
    assert_eq!(code, i32::from(exit_code::REJECTED), "{out:?}");
    assert_eq!(out[0]["error"], "rejected");
    assert_eq!(
        out[0]["message"],
        format!("starting the recording in {d}: already recording to {file}")
    );

    // Something to record: a short motion, followed to its end.
    let q = rig.q();
    let motion = rig.sweep("short.csv", &q, 0.05, 0.5, 6);
    let (code, _, stderr) = rig.armctl_full(&["send", &motion, "--wait"]);
    assert_eq!(code, 0, "{stderr}");

    let (code, lines, stderr) = rig.armctl_full(&["record", "stop"]);
    assert_eq!(code, 0, "{stderr}");
    assert_eq!(lines, [format!("stopped recording {file}")]);
    let (code, lines, _) = rig.armctl_full(&["record", "stop"]);
    assert_eq!((code, lines), (0, vec!["not recording".to_string()]));

    let (code, out) = rig.json(&["record", "status", "--json"]);
    assert_eq!(code, 0, "{out:?}");
    assert_eq!(out[0]["recording"], false, "{out:?}");
    assert_eq!(out[0]["files_finished"], 1, "{out:?}");
    assert!(out[0]["cycles_written"].as_u64().unwrap() > 0, "{out:?}");
    assert!(out[0]["bytes_written"].as_u64().unwrap() > 0, "{out:?}");

    assert_eq!(mcap_files(&dir), std::slice::from_ref(&file));
    let verify = std::process::Command::new(bin("armctl"))
        .args(["replay", "--verify", &file])
        .output()
        .unwrap();
    assert_eq!(
        verify.status.code(),
        Some(0),
        "{}{}",
        String::from_utf8_lossy(&verify.stdout),
        String::from_utf8_lossy(&verify.stderr)
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
