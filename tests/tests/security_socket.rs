//! Issue 17 §1.2: operators in the daemon's `[access] group` reach it through its Unix
//! socket without the service account; other local users are refused with one line; a
//! client that misbehaves on the socket blocks no one else. The tests create local users and
//! a group, so they need root (and fail saying so otherwise).

mod protocol_rig;

use std::io::{Read, Write};
use std::os::unix::fs::{MetadataExt, PermissionsExt};
use std::os::unix::net::UnixStream;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Duration;

use armd_core::wire::socket::{read_response, write_request, REQUEST_HEADER_BYTES, STATUS_BYTES};
use armd_core::wire::{ControlRequestHeader, RequestKind};
use armd_ipc::iceoryx::root::{default_root, ROOT_ENV};
use armd_tests::bin;
use armd_tests::local_user::{require_root, LocalUser};
use protocol_rig::Rig;
use serde_json::Value;

/// A local group that exists while the guard lives.
struct TestGroup {
    name: String,
    gid: u32,
}

impl TestGroup {
    fn create(tag: &str) -> TestGroup {
        require_root(tag);
        let name = format!("armdg{}{tag}", std::process::id());
        let _ = Command::new("groupdel").arg(&name).output();
        let out = Command::new("groupadd").arg(&name).output().unwrap();
        assert!(out.status.success(), "groupadd {name}: {out:?}");
        let line = Command::new("getent")
            .args(["group", &name])
            .output()
            .unwrap();
        let gid = String::from_utf8_lossy(&line.stdout)
            .split(':')
            .nth(2)
            .unwrap()
            .parse()
            .unwrap();
        TestGroup { name, gid }
    }

    fn add(&self, user: &LocalUser) {
        let out = Command::new("usermod")
            .args(["-a", "-G", &self.name, &user.name])
            .output()
            .unwrap();
        assert!(out.status.success(), "usermod: {out:?}");
    }
}

impl Drop for TestGroup {
    fn drop(&mut self) {
        let _ = Command::new("groupdel").arg(&self.name).output();
    }
}

/// A directory for the socket: 0750, root and `group` (as systemd's `RuntimeDirectory=` with
/// `RuntimeDirectoryMode=0750` and `Group=` would make it).
fn socket_dir(tag: &str, group: Option<&TestGroup>) -> PathBuf {
    let dir = std::env::temp_dir()
        .join("armd-tests")
        .join(format!("sock-{}-{tag}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    std::os::unix::fs::chown(&dir, Some(0), group.map(|g| g.gid)).unwrap();
    std::fs::set_permissions(&dir, std::fs::Permissions::from_mode(0o750)).unwrap();
    // The rig's directory above must be traversable (it is 0755 in /tmp).
    dir
}

fn access_toml(socket: &Path, group: &str, extra: &str) -> String {
    format!(
        "[access]\nsocket = \"{}\"\ngroup = \"{group}\"\n{extra}\n",
        socket.display()
    )
}

/// `armctl --instance I --socket P ARGS` as `user`: exit code, stdout lines, stderr.
fn armctl_as(
    user: &LocalUser,
    rig: &Rig,
    socket: &Path,
    args: &[&str],
) -> (i32, Vec<String>, String) {
    let out = Command::new("runuser")
        .args(["-u", &user.name, "--"])
        .arg(bin("armctl"))
        .args(["--instance", &rig.instance, "--socket"])
        .arg(socket)
        .args(args)
        .stdin(Stdio::null())
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout)
            .lines()
            .map(str::to_owned)
            .collect(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn json_lines(lines: &[String]) -> Vec<Value> {
    protocol_rig::parse_lines(lines)
}

#[test]
fn operators_in_the_group_are_served_and_outsiders_refused_with_one_line() {
    let operator = LocalUser::create("op");
    let outsider = LocalUser::create("ou");
    let group = TestGroup::create("g");
    group.add(&operator);
    let dir = socket_dir("served", Some(&group));
    let socket = dir.join("arm.sock");
    let mut rig = Rig::start_with("ssock", &access_toml(&socket, &group.name, ""));

    // The socket: 0660, the access group, the daemon's user.
    let meta = std::fs::symlink_metadata(&socket).unwrap();
    assert_eq!(meta.permissions().mode() & 0o777, 0o660);
    assert_eq!((meta.uid(), meta.gid()), (0, group.gid));

    // The outsider: refused with one line naming the socket and the group; exit code 1.
    for args in [&["status"][..], &["hold"][..]] {
        let (code, out, err) = armctl_as(&outsider, &rig, &socket, args);
        assert_eq!(code, 1, "{args:?}: {out:?} {err}");
        assert_eq!(
            err,
            format!(
                "armctl: permission denied on {}: armctl must run as a member of group {} (or as the service user)\n",
                socket.display(),
                group.name
            ),
            "{args:?}"
        );
    }

    // The operator: status, send --wait (a small trajectory) and hold are served.
    let (code, out, err) = armctl_as(&operator, &rig, &socket, &["status", "--json"]);
    assert_eq!(code, 0, "{err}");
    let status = &json_lines(&out)[0];
    assert_eq!(status["state"], "running", "{status}");
    let q = rig.q();
    let file = rig.sweep("sweep.csv", &q, 0.2, 1.0, 101);
    let (code, out, err) = armctl_as(
        &operator,
        &rig,
        &socket,
        &["send", &file, "--wait", "--json"],
    );
    assert_eq!(code, 0, "{out:?} {err}");
    let out = json_lines(&out);
    assert_eq!(out[0]["accepted"], true, "{out:?}");
    assert_eq!(out[1]["state"], "succeeded", "{out:?}");
    // ARMD_SOCKET does what --socket does.
    let env_status = Command::new("runuser")
        .args(["-u", &operator.name, "--"])
        .arg(bin("armctl"))
        .args(["--instance", &rig.instance, "status", "--json"])
        .env("ARMD_SOCKET", &socket)
        .stdin(Stdio::null())
        .output()
        .unwrap();
    assert!(env_status.status.success(), "{env_status:?}");
    let (code, out, err) = armctl_as(&operator, &rig, &socket, &["hold", "--json"]);
    assert_eq!(code, 0, "{out:?} {err}");
    assert_eq!(json_lines(&out)[0]["accepted"], true, "{out:?}");
    // Each commanding request is logged with its client (the ids from SO_PEERCRED).
    rig.wait_log_line(
        &format!("hold from armctl (uid {}, pid", operator.uid),
        Duration::from_secs(5),
    );

    // The operator cannot be the plant: iceoryx2 stays the service user's.
    let plant = Command::new("runuser")
        .args(["-u", &operator.name, "--"])
        .arg(bin("armd-plant"))
        .args(["--instance", &rig.instance])
        .env(ROOT_ENV, default_root())
        .stdin(Stdio::null())
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&plant.stderr);
    assert!(!plant.status.success(), "{stderr}");
    assert!(
        stderr.contains("permission denied: armd's iceoryx2 root"),
        "{stderr}"
    );
    rig.assert_alive();
    let (code, _, err) = armctl_as(&operator, &rig, &socket, &["resume"]);
    assert_eq!(code, 0, "{err}");
    drop(rig);
    let _ = std::fs::remove_dir_all(&dir);
}

/// The status request on a raw connection, answered?
fn status_answered(socket: &Path) -> bool {
    let mut s = UnixStream::connect(socket).unwrap();
    s.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
    let h = ControlRequestHeader {
        kind: armd_core::wire::socket::SOCKET_STATUS_KIND,
        ..Default::default()
    };
    write_request(&mut s, &h, &[]).unwrap();
    matches!(read_response(&mut s, 1 << 20), Ok((h, b)) if h.accepted == 1 && b.len() == STATUS_BYTES)
}

#[test]
fn a_half_frame_or_an_oversized_length_does_not_block_another_client() {
    require_root("a_half_frame_or_an_oversized_length_does_not_block_another_client");
    let dir = socket_dir("frames", None);
    let socket = dir.join("arm.sock");
    // The daemon's own group: the socket may be 0660 (root's group 0 exists).
    let rig = Rig::start_with(
        "sframe",
        &access_toml(&socket, "root", "max_connections = 3\nio_timeout_ms = 1000"),
    );

    // Half a frame, then silence: this connection holds its own thread only.
    let mut frame = Vec::new();
    let h = ControlRequestHeader::command(RequestKind::GetConfig, "");
    write_request(&mut frame, &h, &[]).unwrap();
    let mut half = UnixStream::connect(&socket).unwrap();
    half.write_all(&frame[..100]).unwrap();
    assert!(
        status_answered(&socket),
        "a half frame blocked another client"
    );

    // An oversized length: refused from the length alone, answered, closed.
    let mut big = UnixStream::connect(&socket).unwrap();
    big.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
    big.write_all(&(REQUEST_HEADER_BYTES as u32 + 2_000_000 * 200).to_le_bytes())
        .unwrap();
    let (h, text) = read_response(&mut big, 1 << 20).unwrap();
    let text = String::from_utf8_lossy(&text);
    assert_eq!(h.accepted, 0);
    assert_eq!(
        armd_core::trajectory::RejectCode::from_u16(h.code as u16),
        Some(armd_core::trajectory::RejectCode::TooManyPoints),
        "{text}"
    );
    assert!(
        text.contains("2000000 points") && text.ends_with("(connection closed)"),
        "{text}"
    );
    let mut rest = Vec::new();
    assert_eq!(big.read_to_end(&mut rest).unwrap(), 0);

    // The half frame (its 4-byte length and 96 of its 312 body bytes) is dropped after
    // [access] io_timeout_ms, answered `truncated`.
    half.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
    let (h, text) = read_response(&mut half, 1 << 20).unwrap();
    let text = String::from_utf8_lossy(&text);
    assert_eq!(h.accepted, 0);
    assert!(
        text.starts_with(&format!(
            "truncated frame: 96 of {REQUEST_HEADER_BYTES} bytes arrived (after its length)"
        )),
        "{text}"
    );

    // Connections beyond max_connections get one `busy` answer.
    let idle: Vec<UnixStream> = (0..3)
        .map(|_| UnixStream::connect(&socket).unwrap())
        .collect();
    std::thread::sleep(Duration::from_millis(200));
    let mut extra = UnixStream::connect(&socket).unwrap();
    extra
        .set_read_timeout(Some(Duration::from_secs(5)))
        .unwrap();
    let (h, text) = read_response(&mut extra, 1 << 20).unwrap();
    assert_eq!(
        armd_core::trajectory::RejectCode::from_u16(h.code as u16),
        Some(armd_core::trajectory::RejectCode::Busy)
    );
    assert!(String::from_utf8_lossy(&text).contains("all 3 connections in use"));
    drop(idle);
    std::thread::sleep(Duration::from_millis(200));
    assert!(status_answered(&socket));
    drop(rig);
    let _ = std::fs::remove_dir_all(&dir);
}

/// The status's `last_command` once its `count` reached `count` (read with `read`; the status
/// thread publishes at its rate, so a status read right after a command may predate it).
fn last_command_after(count: u64, read: impl Fn() -> Value) -> Value {
    let deadline = std::time::Instant::now() + Duration::from_secs(10);
    loop {
        let last = read();
        if last["count"].as_u64() >= Some(count) || std::time::Instant::now() > deadline {
            return last;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

#[test]
fn read_only_members_read_and_hold_but_every_other_command_is_refused_naming_the_rule() {
    let operator = LocalUser::create("rop");
    let viewer = LocalUser::create("rvi");
    let group = TestGroup::create("rg");
    let viewers = TestGroup::create("rv");
    group.add(&operator);
    group.add(&viewer);
    // A supplementary group of the viewer's (its primary group is its own).
    viewers.add(&viewer);
    let dir = socket_dir("readonly", Some(&group));
    let socket = dir.join("arm.sock");
    let mut rig = Rig::start_with(
        "sro",
        &access_toml(
            &socket,
            &group.name,
            &format!("read_only_groups = [\"{}\"]", viewers.name),
        ),
    );
    let refusal = |kind: &str| {
        format!(
            "read-only client: uid {} is in group \"{}\" ([access] read_only_groups in the daemon's config), which may read status and hold the arm but not {kind}",
            viewer.uid, viewers.name
        )
    };

    // Reads are served.
    let (code, out, err) = armctl_as(&viewer, &rig, &socket, &["status", "--json"]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(json_lines(&out)[0]["state"], "running");
    let (code, _, err) = armctl_as(&viewer, &rig, &socket, &["record", "status"]);
    assert_eq!(code, 0, "{err}");

    // A submission is refused with the rule, exit 4; nothing moves.
    let q = rig.q();
    let file = rig.sweep("ro.csv", &q, 0.2, 1.0, 101);
    let (code, out, err) = armctl_as(&viewer, &rig, &socket, &["send", &file, "--json"]);
    assert_eq!(code, 4, "{out:?} {err}");
    let reply = &json_lines(&out)[0];
    assert_eq!(reply["error"], "rejected", "{reply}");
    assert_eq!(reply["code"], "read_only", "{reply}");
    assert_eq!(reply["message"], refusal("submit_trajectory"), "{reply}");
    for (args, kind) in [
        (&["resume", "--json"][..], "resume"),
        (&["cancel", "--json"][..], "cancel"),
        (&["switch", "hold", "--json"][..], "switch_controller"),
        (&["record", "stop", "--json"][..], "stop_recording"),
        // Issue 13: run-time obstacles are commanding (refused before any other check).
        (&["obstacles", "clear", "--json"][..], "set_obstacles"),
    ] {
        let (code, out, err) = armctl_as(&viewer, &rig, &socket, args);
        assert_eq!(code, 4, "{args:?}: {out:?} {err}");
        let reply = &json_lines(&out)[0];
        assert_eq!(reply["code"], "read_only", "{args:?}: {reply}");
        assert_eq!(reply["message"], refusal(kind), "{args:?}: {reply}");
    }
    let status = &rig.wait_running();
    assert_eq!(
        status["trajectory"]["id"], 0,
        "a read-only send moved the arm"
    );

    // Hold is a safety stop: allowed.
    let (code, out, err) = armctl_as(&viewer, &rig, &socket, &["hold", "--json"]);
    assert_eq!(code, 0, "{out:?} {err}");
    assert_eq!(json_lines(&out)[0]["accepted"], true, "{out:?}");

    // The viewer's refused command is the last one, with the kernel's uid and its name.
    let (code, out, err) = armctl_as(
        &viewer,
        &rig,
        &socket,
        &["--client-name", "wall-screen", "resume", "--json"],
    );
    assert_eq!(code, 4, "{out:?} {err}");
    assert_eq!(json_lines(&out)[0]["message"], refusal("resume"), "{out:?}");
    // Commands so far: send, resume, cancel, switch, record stop, hold, this resume. The
    // status thread publishes at [status] rate: a status read at once may predate it.
    let last = last_command_after(7, || {
        let (_, out, _) = armctl_as(&operator, &rig, &socket, &["status", "--json"]);
        json_lines(&out)[0]["last_command"].clone()
    });
    let last = &last;
    assert_eq!(last["request"], "resume", "{last}");
    assert_eq!(last["accepted"], false, "{last}");
    assert_eq!(last["code"], "read_only", "{last}");
    assert_eq!(last["client"], "wall-screen", "{last}");
    assert_eq!(last["uid"], viewer.uid, "{last}");
    assert_eq!(last["transport"], "socket", "{last}");
    assert_eq!(last["verified"], true, "{last}");

    // The operator (not in the read-only group) commands as before.
    let (code, out, err) = armctl_as(&operator, &rig, &socket, &["resume", "--json"]);
    assert_eq!(code, 0, "{out:?} {err}");
    let (code, out, err) = armctl_as(
        &operator,
        &rig,
        &socket,
        &["send", &file, "--wait", "--json"],
    );
    assert_eq!(code, 0, "{out:?} {err}");
    assert_eq!(json_lines(&out)[1]["state"], "succeeded", "{out:?}");
    let last = last_command_after(9, || {
        let (_, out, _) = armctl_as(&operator, &rig, &socket, &["status", "--json"]);
        json_lines(&out)[0]["last_command"].clone()
    });
    assert_eq!(
        (&last["request"], &last["accepted"], &last["uid"]),
        (
            &Value::from("submit_trajectory"),
            &Value::from(true),
            &Value::from(operator.uid)
        ),
        "{last}"
    );
    rig.assert_alive();
    drop(rig);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn one_uid_holding_its_cap_of_idle_connections_does_not_lock_another_operator_out() {
    let operator = LocalUser::create("cap");
    let group = TestGroup::create("cg");
    group.add(&operator);
    let dir = socket_dir("percap", Some(&group));
    let socket = dir.join("arm.sock");
    let rig = Rig::start_with(
        "scap",
        &access_toml(
            &socket,
            &group.name,
            "max_connections = 6\nmax_connections_per_uid = 2",
        ),
    );
    // This test's uid (root) holds its two idle connections; a third is refused `busy`
    // naming the rule, and closed.
    let idle: Vec<UnixStream> = (0..2)
        .map(|_| UnixStream::connect(&socket).unwrap())
        .collect();
    std::thread::sleep(Duration::from_millis(200));
    let mut extra = UnixStream::connect(&socket).unwrap();
    extra
        .set_read_timeout(Some(Duration::from_secs(5)))
        .unwrap();
    let (h, text) = read_response(&mut extra, 1 << 20).unwrap();
    assert_eq!(
        armd_core::trajectory::RejectCode::from_u16(h.code as u16),
        Some(armd_core::trajectory::RejectCode::Busy)
    );
    assert_eq!(
        String::from_utf8_lossy(&text),
        "uid 0 already holds 2 connections to the operators' socket, as many as one uid may (`max_connections_per_uid` in the [access] section of the daemon's config); close one and try again"
    );
    let mut rest = Vec::new();
    assert_eq!(extra.read_to_end(&mut rest).unwrap(), 0, "not closed");
    // Another operator is served meanwhile.
    let (code, out, err) = armctl_as(&operator, &rig, &socket, &["status", "--json"]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(json_lines(&out)[0]["state"], "running");
    // Once one idle connection closes, this uid is served again.
    drop(idle);
    std::thread::sleep(Duration::from_millis(200));
    assert!(status_answered(&socket));
    drop(rig);
    let _ = std::fs::remove_dir_all(&dir);
}

/// The voluntary context switches of `pid`'s thread named `name` (its wake-ups from sleep).
fn thread_wakeups(pid: u32, name: &str) -> Option<u64> {
    for task in std::fs::read_dir(format!("/proc/{pid}/task"))
        .ok()?
        .flatten()
    {
        let comm = std::fs::read_to_string(task.path().join("comm")).unwrap_or_default();
        if comm.trim() != name {
            continue;
        }
        let status = std::fs::read_to_string(task.path().join("status")).ok()?;
        return status
            .lines()
            .find_map(|l| l.strip_prefix("voluntary_ctxt_switches:"))
            .and_then(|v| v.trim().parse().ok());
    }
    None
}

/// Regression (issue 17 §1.2 hand-back): the accepting thread polled every 5 ms, about 200
/// wake-ups a second with nobody connecting. Asleep in poll(2) now, it wakes for a connection
/// (or its stop) only.
#[test]
fn regression_the_idle_accepting_thread_does_not_wake_up() {
    require_root("regression_the_idle_accepting_thread_does_not_wake_up");
    let dir = socket_dir("idle", None);
    let socket = dir.join("arm.sock");
    let rig = Rig::start_with("sidle", &access_toml(&socket, "root", ""));
    let pid = rig.daemon.pid();
    assert!(status_answered(&socket));
    let before = thread_wakeups(pid, "armd-socket").expect("no armd-socket thread");
    std::thread::sleep(Duration::from_millis(500));
    let idle = thread_wakeups(pid, "armd-socket").unwrap() - before;
    // 5 ms polling: ~100 in this half second.
    assert!(
        idle <= 2,
        "{idle} wake-ups of the idle accepting thread in 0.5 s"
    );
    // A connection wakes it, and is served.
    assert!(status_answered(&socket));
    assert!(thread_wakeups(pid, "armd-socket").unwrap() > before + idle);
    drop(rig);
    let _ = std::fs::remove_dir_all(&dir);
}
