//! Capacity of the client-facing services (issue 9 §4): commands do not need a status
//! subscription, hold/cancel/resume have capacity of their own, and a full service answers
//! with a `busy` error naming the limit and its `[control]` key, never an iceoryx2 type name.

mod protocol_rig;

use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use armctl::client::ArmClient;
use armd_tests::{bin, status, wait_status};
use protocol_rig::{assert_clean, parse_lines, Rig};
use serde_json::Value;

fn busy_message(instance: &str, service: &str, slots: &str, limit: usize, key: &str) -> String {
    format!(
        "armd instance \"{instance}\" is busy: armd/{instance}/{service} has all {limit} {slots} in use (the limit is `{key}` in the [control] section of the daemon's config); try again later"
    )
}

/// Wait for a background armctl; (exit code, stdout lines, stderr).
fn finish(child: Child) -> (i32, Vec<String>, String) {
    let out = child.wait_with_output().expect("armctl");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout)
            .lines()
            .map(String::from)
            .collect(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn regression_status_watchers_in_every_subscriber_slot_do_not_lock_out_hold() {
    const LIMIT: usize = 3;
    let rig = Rig::start_with(
        "pcapst",
        &format!("[control]\nstatus_max_subscribers = {LIMIT}\n"),
    );
    let q = rig.q();
    let long = rig.sweep("long.csv", &q, 0.4, 60.0, 601);
    let (code, out) = rig.json(&["send", &long, "--json"]);
    assert_eq!(code, 0, "{out:?}");
    let id = out[0]["id"].as_u64().unwrap();
    wait_status(&rig.instance, Duration::from_secs(30), |s| {
        s["trajectory"]["id"].as_u64() == Some(id)
    })
    .expect("trajectory started");

    // Every subscriber slot taken by a live view, one after the other (each connected, i.e.
    // printing, before the next starts: they must not race each other for the slots).
    let mut watchers: Vec<Child> = Vec::new();
    for i in 0..LIMIT {
        let out = rig.dir.join(format!("watcher{i}.json"));
        let child = Command::new(bin("armctl"))
            .args(["--instance", &rig.instance, "status", "--watch", "--json"])
            .stdin(Stdio::null())
            .stdout(std::fs::File::create(&out).unwrap())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        watchers.push(child);
        let start = Instant::now();
        while std::fs::read_to_string(&out)
            .unwrap_or_default()
            .lines()
            .count()
            == 0
        {
            if let Ok(Some(exit)) = watchers[i].try_wait() {
                panic!("watcher {i} exited ({exit})");
            }
            assert!(
                start.elapsed() < Duration::from_secs(30),
                "watcher {i} prints nothing"
            );
            std::thread::sleep(Duration::from_millis(20));
        }
    }
    let (code, out, stderr) = rig.armctl_full(&["status", "--json"]);
    assert_eq!(code, 6, "{out:?} {stderr}");
    let v = parse_lines(&out);
    assert_eq!(v[0]["code"], "busy", "{out:?}");
    assert_eq!(
        v[0]["message"],
        busy_message(
            &rig.instance,
            "status",
            "subscriber slots",
            LIMIT,
            "status_max_subscribers"
        )
    );
    assert_clean(&format!("{out:?}{stderr}"));
    // Human form: the same message on one stderr line.
    let (code, out, stderr) = rig.armctl_full(&["status"]);
    assert_eq!((code, out.len()), (6, 0), "{stderr}");
    assert_eq!(
        stderr.trim_end(),
        format!(
            "armctl: {}",
            busy_message(
                &rig.instance,
                "status",
                "subscriber slots",
                LIMIT,
                "status_max_subscribers"
            )
        )
    );

    // Hold, resume, cancel and a plain send need no status subscription: they work.
    for (cmd, message) in [
        ("hold", "holding"),
        ("resume", "resuming"),
        ("cancel", "cancelling"),
    ] {
        let (code, out) = rig.json(&[cmd, "--json"]);
        assert_eq!(code, 0, "{cmd}: {out:?}");
        assert_eq!(out[0]["accepted"], true, "{cmd}: {out:?}");
        assert_eq!(out[0]["message"], message, "{cmd}: {out:?}");
    }
    let short = rig.sweep("short.csv", &q, 0.1, 5.0, 51);
    let (code, out) = rig.json(&["send", &short, "--json"]);
    assert_eq!(code, 0, "{out:?}");
    let second = out[0]["id"].as_u64().unwrap();
    assert!(second > id);
    // Following it needs the status: a clear busy error, exit 6.
    let (code, out, stderr) = rig.armctl_full(&["send", &short, "--wait", "--json"]);
    let v = parse_lines(&out);
    assert_eq!(v[0]["accepted"], true, "{out:?}");
    assert_eq!(code, 6, "{out:?} {stderr}");
    assert_eq!(v[1]["code"], "busy", "{out:?}");
    assert_clean(&format!("{out:?}{stderr}"));

    // A slot freed: status works again, and shows what the commands did.
    let mut w = watchers.pop().unwrap();
    w.kill().unwrap();
    let _ = w.wait();
    let s = wait_status(&rig.instance, Duration::from_secs(30), |s| {
        s["trajectory"]["id"].as_u64() > Some(second)
    })
    .expect("status readable after a watcher left");
    assert_eq!(s["state"], "running");
    for mut w in watchers {
        w.kill().unwrap();
        let _ = w.wait();
    }
    armd_tests::figure(
        "status readers at the service's capacity",
        &format!("{LIMIT} of {LIMIT} subscriber slots watched: one more reader gets the busy message naming status_max_subscribers (exit 6); hold, resume, cancel and send answered; status readable again once a slot is freed"),
    );
}

#[test]
fn regression_parallel_sends_beyond_the_client_limit_get_an_answer_or_a_clear_busy_error() {
    const LIMIT: usize = 3;
    let mut rig = Rig::start_with("pcapcl", &format!("[control]\nmax_clients = {LIMIT}\n"));
    let q = rig.q();
    let file = rig.sweep("sweep.csv", &q, 0.1, 5.0, 51);
    let busy = busy_message(
        &rig.instance,
        "control",
        "client slots",
        LIMIT,
        "max_clients",
    );

    // Every client slot held (in this process), then sends in parallel: all busy, cleanly.
    let held: Vec<ArmClient> = (0..LIMIT)
        .map(|_| {
            let c = ArmClient::connect(&rig.instance).unwrap();
            c.config().unwrap();
            c
        })
        .collect();
    let children: Vec<Child> = (0..6)
        .map(|_| rig.armctl_spawn(&["send", &file, "--json"]))
        .collect();
    for child in children {
        let (code, out, stderr) = finish(child);
        assert_eq!(code, 6, "{out:?} {stderr}");
        let v = parse_lines(&out);
        assert_eq!(v[0]["code"], "busy");
        assert_eq!(v[0]["message"], busy);
        assert_clean(&format!("{out:?}{stderr}"));
    }
    // The safety service has capacity of its own.
    let (code, out) = rig.json(&["hold", "--json"]);
    assert_eq!(
        (code, out[0]["accepted"].clone()),
        (0, Value::Bool(true)),
        "{out:?}"
    );
    drop(held);

    // Slots free again: many parallel sends, more than the limit. Each gets an answer
    // (accepted, or superseded by a newer one while it was validated) or the busy error.
    let children: Vec<Child> = (0..12)
        .map(|_| rig.armctl_spawn(&["send", &file, "--json"]))
        .collect();
    let mut accepted = 0;
    let mut answered = 0;
    for child in children {
        let (code, out, stderr) = finish(child);
        assert_clean(&format!("{out:?}{stderr}"));
        let v = parse_lines(&out);
        match code {
            0 => {
                assert_eq!(v[0]["accepted"], true);
                accepted += 1;
                answered += 1;
            }
            4 => {
                assert_eq!(v[0]["code"], "superseded", "{out:?}");
                assert!(
                    v[0]["message"]
                        .as_str()
                        .unwrap()
                        .starts_with("superseded: a newer submission"),
                    "{out:?}"
                );
                answered += 1;
            }
            6 => assert_eq!(v[0]["message"], busy, "{out:?}"),
            other => panic!("exit {other}: {out:?} {stderr}"),
        }
    }
    // The newest submission that got through is never superseded.
    if answered > 0 {
        assert!(accepted >= 1, "every answered submission was superseded");
    }
    rig.assert_alive();
}

#[test]
fn busy_names_the_node_limit_when_every_process_slot_is_taken() {
    // 3 processes besides the daemon's own node.
    let rig = Rig::start_with("pcapnd", "[control]\nmax_clients = 3\nmax_nodes = 4\n");
    let held: Vec<ArmClient> = (0..3)
        .map(|_| {
            let c = ArmClient::connect(&rig.instance).unwrap();
            c.config().unwrap();
            c
        })
        .collect();
    let (code, out, stderr) = rig.armctl_full(&["switch", "hold", "--json"]);
    assert_eq!(code, 6, "{out:?} {stderr}");
    let v = parse_lines(&out);
    assert_eq!(
        v[0]["message"],
        busy_message(
            &rig.instance,
            "control",
            "process (node) slots",
            4,
            "max_nodes"
        )
    );
    drop(held);
    let (code, out) = rig.json(&["switch", "hold", "--json"]);
    assert_eq!(code, 0, "{out:?}");
    assert!(status(&rig.instance).is_some());
}
