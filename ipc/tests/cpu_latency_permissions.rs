//! The udev rule's permissions, tested on the real device: a user who is not root but is in
//! the device's group (mode 0660, as `systemd/99-armd-cpu-dma-latency.rules` sets for group
//! `armd`) holds the CPU idle-latency request; with the kernel's default mode (0600, root
//! only) the same user gets the error that names the rule.
//!
//! /dev itself is left alone: the test makes a second node of the same character device
//! (same major/minor, so the same kernel PM QoS request) in a temporary directory, with the
//! owner and mode under test, and re-runs this test binary as uid 65534 (nobody) with that
//! group, pointing `ARMD_CPU_DMA_LATENCY_DEVICE` at the node. Needs root to make the node
//! and change user (CI runs as root); skipped with a message otherwise.

use std::os::unix::fs::MetadataExt;
use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::Command;

use armd_ipc::cpu_latency::{self, CpuLatencyRequest, DEVICE, DEVICE_ENV};

const NOBODY: u32 = 65534;
/// A group id no account uses here, standing for `armd`.
const GROUP: u32 = 64_999;
const CHILD_ENV: &str = "ARMD_TEST_CPU_LATENCY_CHILD";

/// The child half: runs only when re-executed by the tests below, as the unprivileged user.
/// Prints what holding the request gave (the parent asserts on it).
#[test]
fn child_holds_the_request_as_the_current_user() {
    if std::env::var_os(CHILD_ENV).is_none() {
        return;
    }
    let uid = unsafe { libc::geteuid() };
    match CpuLatencyRequest::hold(0) {
        Ok(r) => {
            let node = r.path().to_owned();
            println!(
                "CHILD uid={uid} held={} current={:?}",
                r.us(),
                cpu_latency::current_us(&node)
            );
        }
        Err(e) => println!("CHILD uid={uid} error={e}"),
    }
}

struct Node {
    dir: PathBuf,
    path: PathBuf,
}

impl Drop for Node {
    fn drop(&mut self) {
        // Best effort: a leftover node in /tmp is harmless and the next run uses a new dir.
        let _ = std::fs::remove_file(&self.path);
        let _ = std::fs::remove_dir(&self.dir);
    }
}

/// A node of the cpu_dma_latency device owned by root:GROUP with `mode`, or None (skip).
fn make_node(mode: u32) -> Option<Node> {
    if unsafe { libc::geteuid() } != 0 {
        eprintln!("skipped: needs root to make a device node and change user");
        return None;
    }
    let Ok(meta) = std::fs::metadata(DEVICE) else {
        eprintln!("skipped: {DEVICE} does not exist on this kernel");
        return None;
    };
    let dir =
        std::env::temp_dir().join(format!("armd-cpu-latency-{}-{mode:o}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::set_permissions(&dir, std::os::unix::fs::PermissionsExt::from_mode(0o755)).unwrap();
    let path = dir.join("cpu_dma_latency");
    let c = std::ffi::CString::new(path.to_str().unwrap()).unwrap();
    // SAFETY: valid NUL-terminated path; mknod and chown/chmod only create and change that node.
    unsafe {
        assert_eq!(
            libc::mknod(
                c.as_ptr(),
                libc::S_IFCHR | 0o600,
                meta.rdev() as libc::dev_t
            ),
            0,
            "mknod: {}",
            std::io::Error::last_os_error()
        );
        assert_eq!(libc::chown(c.as_ptr(), 0, GROUP), 0);
        assert_eq!(libc::chmod(c.as_ptr(), mode as libc::mode_t), 0);
    }
    Some(Node { dir, path })
}

/// Run the child half as nobody:GROUP against `node`; its report line.
fn run_child_as_nobody(node: &Path) -> String {
    let out = Command::new(std::env::current_exe().unwrap())
        .args([
            "--exact",
            "child_holds_the_request_as_the_current_user",
            "--nocapture",
            "--test-threads=1",
        ])
        .env(CHILD_ENV, "1")
        .env(DEVICE_ENV, node)
        .uid(NOBODY)
        .gid(GROUP)
        .output()
        .expect("running the test binary as nobody");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "child failed: {stdout}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // libtest prints `test NAME ... ` on the same line before the child's output.
    stdout
        .lines()
        .find_map(|l| l.find("CHILD ").map(|i| l[i..].to_owned()))
        .unwrap_or_else(|| panic!("no report from the child: {stdout}"))
}

#[test]
fn a_user_in_the_device_group_holds_the_request_with_mode_0660() {
    let Some(node) = make_node(0o660) else {
        return;
    };
    let line = run_child_as_nobody(&node.path);
    assert_eq!(line, format!("CHILD uid={NOBODY} held=0 current=Some(0)"));
}

#[test]
fn without_the_rule_the_user_is_told_what_grants_it() {
    let Some(node) = make_node(0o600) else {
        return;
    };
    let line = run_child_as_nobody(&node.path);
    assert_eq!(
        line,
        format!(
            "CHILD uid={NOBODY} error=opening {}: Permission denied (os error 13): the device \
             is root-only unless a udev rule grants it (systemd/99-armd-cpu-dma-latency.rules: \
             group armd, mode 0660)",
            node.path.display()
        )
    );
}
