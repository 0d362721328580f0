//! Requests the loop cannot execute are rejected, and `send --wait` ends as soon as the
//! trajectory can no longer succeed (issue 9 §5); faults are logged by the daemon when they are
//! raised and when they clear, and a non-root armctl says in one line what is wrong (§9).

mod protocol_rig;

use std::process::{Command, Stdio};
use std::time::Duration;

use armd_tests::{bin, f64s, wait_status};
use protocol_rig::{assert_clean, parse_lines, Rig};

#[test]
fn regression_send_while_plant_lost_is_rejected_and_wait_ends_at_once() {
    let mut rig = Rig::start_realtime("pfault", "");
    let q = rig.q();
    // Followed to its end by `send --wait` (default timeout: an hour).
    let long = rig.sweep("long.csv", &q, 0.3, 30.0, 301);
    let waiter = rig.armctl_spawn(&["send", &long, "--wait", "--json"]);
    wait_status(&rig.instance, Duration::from_secs(30), |s| {
        s["trajectory"]["state"] == "executing"
    })
    .expect("trajectory started");
    let raised_before = rig
        .daemon
        .stderr_text()
        .matches("fault raised: plant_lost")
        .count();
    rig.plant.kill9();

    // The waiter ends (hang guard only): aborted because the plant was lost, exit 5.
    let out = waiter.wait_with_output().unwrap();
    let lines: Vec<String> = String::from_utf8_lossy(&out.stdout)
        .lines()
        .map(String::from)
        .collect();
    let v = parse_lines(&lines);
    assert_eq!(out.status.code(), Some(5), "{lines:?}");
    assert_eq!(v[1]["state"], "aborted", "{lines:?}");
    assert_eq!(v[1]["abort_reason"], "plant_lost", "{lines:?}");

    // While the plant is lost a submission is rejected, with the reason.
    let s = wait_status(&rig.instance, Duration::from_secs(30), |s| {
        armd_tests::faults(s).contains(&"plant_lost".to_string())
    })
    .expect("plant_lost in status");
    let short = rig.sweep("short.csv", &f64s(&s["q"]), 0.1, 2.0, 21);
    let (code, out) = rig.json(&["send", &short, "--json"]);
    assert_eq!(code, 4, "{out:?}");
    assert_eq!(out[0]["code"], "plant_lost", "{out:?}");
    let message = out[0]["message"].as_str().unwrap();
    assert!(
        message.starts_with("the plant is not answering (plant_lost since cycle ")
            && message.ends_with(
                "there is nothing to execute a trajectory on; the daemon holds and takes trajectories again once the plant is back"
            ),
        "{message}"
    );
    // Logged once when raised, by the daemon, with its context.
    let log = rig.daemon.stderr_text();
    assert_eq!(
        log.matches("fault raised: plant_lost").count(),
        raised_before + 1,
        "{log}"
    );
    let line = log
        .lines()
        .rfind(|l| l.contains("fault raised: plant_lost"))
        .unwrap();
    assert!(
        line.contains("no joint state for `loop.plant_lost_after` cycles; holding at the last desired position"),
        "{line}"
    );

    // A new plant: the fault clears (and is logged so), submissions are taken again.
    rig.restart_plant(&f64s(&s["q"]));
    let s = wait_status(&rig.instance, Duration::from_secs(30), |s| {
        !armd_tests::faults(s).contains(&"plant_lost".to_string()) && s["state"] == "running"
    })
    .expect("plant_lost cleared");
    let cleared = rig.wait_log_line(
        "fault cleared: plant_lost (the plant answers again; re-anchored at the measured position",
        Duration::from_secs(30),
    );
    let log = rig.daemon.stderr_text();
    let lines: Vec<&str> = log.lines().collect();
    let raised = lines
        .iter()
        .rposition(|l| l.contains("fault raised: plant_lost"))
        .unwrap();
    assert!(raised < cleared);
    let short = rig.sweep("short2.csv", &f64s(&s["q"]), 0.1, 2.0, 21);
    let (code, out) = rig.json(&["send", &short, "--json"]);
    assert_eq!(code, 0, "{out:?}");
}

/// `setpriv` to run armctl as `nobody`, when this test runs as root (CI does).
fn as_nobody() -> Option<Command> {
    // SAFETY: geteuid has no preconditions.
    if unsafe { libc::geteuid() } != 0 {
        eprintln!("not root: cannot run armctl as another user; skipped");
        return None;
    }
    let mut c = Command::new("setpriv");
    c.args(["--reuid=65534", "--regid=65534", "--clear-groups"]);
    c.arg(bin("armctl"));
    // nobody's own default root would be a directory of nobody's, where no daemon runs: point
    // it at the daemon's (root's default root, issue 17).
    c.env(
        armd_ipc::iceoryx::root::ROOT_ENV,
        armd_ipc::iceoryx::root::default_root(),
    );
    Some(c)
}

#[test]
fn regression_non_root_armctl_prints_one_line_saying_what_to_do() {
    let rig = Rig::start("pnroot");
    let file = rig.sweep("s.csv", &rig.q(), 0.1, 2.0, 21);
    // The test's files must be readable by nobody.
    for p in [rig.dir.as_path(), std::path::Path::new(&file)] {
        use std::os::unix::fs::PermissionsExt;
        let mode = if p.is_dir() { 0o755 } else { 0o644 };
        std::fs::set_permissions(p, std::fs::Permissions::from_mode(mode)).unwrap();
    }
    for args in [
        vec!["status"],
        vec!["hold"],
        vec!["cancel"],
        vec!["send", file.as_str()],
        vec!["switch", "hold"],
    ] {
        let Some(mut cmd) = as_nobody() else { return };
        let out = cmd
            .arg("--instance")
            .arg(&rig.instance)
            .args(&args)
            .stdin(Stdio::null())
            .output()
            .expect("setpriv");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{args:?}: {stderr}");
        assert_eq!(stderr.lines().count(), 1, "{args:?}: {stderr}");
        assert!(
            stderr.starts_with("armctl: permission denied: armd's iceoryx2 root ")
                && stderr.contains("is not accessible to user nobody (")
                && stderr.contains("owner root (uid 0), mode 700); run it as the user armd runs as (root, e.g. `sudo armctl ...`)"),
            "{args:?}: {stderr}"
        );
        assert_clean(&stderr);
        assert!(out.stdout.is_empty());
    }
}
