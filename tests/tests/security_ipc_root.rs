//! Issue 17 §1: armd's iceoryx2 resources live in a private root directory, so that another
//! local user can neither prevent nor hang a start by any write they may make, nor read or
//! open anything of armd's. Each attack of the issue has a regression test of its own; they
//! need root (to create the outsider) and fail saying so otherwise.
//!
//! The attacks on iceoryx2's old, shared locations (`/tmp/iceoryx2`, `/dev/shm/iox2_*`) are
//! made on armd's equivalents only (`/tmp/armd-0/...`, `/dev/shm/armd_*`): other iceoryx2
//! users on this machine (other checkouts' tests) still rely on the shared ones.

mod protocol_rig;

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Duration;

use armd_ipc::iceoryx::root::{default_root, ROOT_ENV};
use armd_tests::local_user::{require_root, LocalUser};
use armd_tests::{bin, spawn_in};
use protocol_rig::Rig;

/// The tests that write into `/tmp/armd-0` and `/dev/shm/armd_*` (or look for them) run one
/// at a time; each starts from neither existing.
static ATTACKS: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn attacks_alone() -> std::sync::MutexGuard<'static, ()> {
    let guard = ATTACKS.lock().unwrap_or_else(|e| e.into_inner());
    clean_attack_leftovers();
    guard
}

fn clean_attack_leftovers() {
    let _ = std::fs::remove_file("/dev/shm/armd_node.global_mgmt");
    let _ = std::fs::remove_dir_all("/tmp/armd-0");
}

/// Every file and directory under `dir` (as root sees them). Other tests' daemons share the
/// root: what they remove while this walks is skipped.
fn tree(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut todo = vec![dir.to_path_buf()];
    while let Some(d) = todo.pop() {
        let Ok(entries) = std::fs::read_dir(&d) else {
            continue;
        };
        for e in entries.flatten() {
            let p = e.path();
            if e.file_type().is_ok_and(|t| t.is_dir()) {
                todo.push(p.clone());
            }
            out.push(p);
        }
    }
    out
}

/// The global management file in armd's root (iceoryx2's node counter; 0666 in /dev/shm
/// before issue 17).
fn management_file(root: &Path) -> PathBuf {
    tree(root)
        .into_iter()
        .find(|p| p.to_string_lossy().ends_with("global_mgmt"))
        .unwrap_or_else(|| panic!("no global management file under {root:?}: {:?}", tree(root)))
}

/// A trajectory sent to the rig runs to its end.
fn a_trajectory_completes(rig: &Rig) {
    let q = rig.q();
    let file = rig.sweep("sweep.csv", &q, 0.2, 1.0, 101);
    let (code, out) = rig.json(&["send", &file, "--wait", "--json"]);
    assert_eq!(code, 0, "{out:?}");
    assert_eq!(out[1]["state"], "succeeded", "{out:?}");
}

/// `script` as `user` must fail with "Permission denied" (sh's message for open/mkdir/...).
fn refused(user: &LocalUser, script: &str) {
    let out = user.sh(script, &[]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success() && stderr.contains("Permission denied"),
        "{script:?} as {}: status {}, stderr {stderr:?}",
        user.name,
        out.status
    );
}

fn quoted(p: &Path) -> String {
    format!("'{}'", p.display())
}

#[test]
fn the_root_is_private_to_the_daemons_user() {
    require_root("the_root_is_private_to_the_daemons_user");
    let _alone = attacks_alone();
    let root = default_root();
    // Not in a world-writable place (neither /tmp nor /dev/shm), so no one can pre-create it.
    assert!(root.starts_with("/run"), "{root:?}");
    let rig = Rig::start("sroot");
    rig.wait_running();
    let mode = std::fs::metadata(&root).unwrap();
    use std::os::unix::fs::{MetadataExt, PermissionsExt};
    assert_eq!(mode.uid(), 0);
    assert_eq!(mode.permissions().mode() & 0o077, 0, "{root:?}");
    // Nothing of this build's iceoryx2 in /dev/shm: every resource is a file under the root.
    let shm: Vec<_> = std::fs::read_dir("/dev/shm")
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with(armd_ipc::iceoryx::PREFIX))
        .collect();
    assert!(shm.is_empty(), "{shm:?}");
}

#[test]
fn an_outsider_cannot_prevent_or_hang_a_start_nor_read_or_open_anything() {
    let outsider = LocalUser::create("out");
    let _alone = attacks_alone();
    let root = default_root();
    // Every write the outsider may make before the start: the names armd's own processes
    // would pick in /tmp (the fallback root of uid 0) and in /dev/shm, and into the root.
    let pre = outsider.sh(
        "mkdir -p /tmp/armd-0/iceoryx2/nodes /tmp/armd-0/iceoryx2/services && \
         head -c 4096 /dev/urandom > /tmp/armd-0/iceoryx2/armd_node.global_mgmt && \
         head -c 4096 /dev/urandom > /dev/shm/armd_node.global_mgmt",
        &[],
    );
    assert!(pre.status.success(), "{pre:?}");
    refused(&outsider, &format!("mkdir -p {}", quoted(&root)));
    refused(&outsider, &format!("touch {}/x", quoted(&root)));

    let mut rig = Rig::start("sout");
    a_trajectory_completes(&rig);

    // While it runs: nothing under the root can be read, written or listed by the outsider.
    let files = tree(&root);
    assert!(files.len() > 10, "{files:?}");
    refused(&outsider, &format!("ls {}", quoted(&root)));
    for f in &files {
        refused(&outsider, &format!("cat {} > /dev/null", quoted(f)));
        refused(&outsider, &format!("printf garbage >> {}", quoted(f)));
    }
    // Roles: the outsider cannot be the plant (nor open any service of the instance).
    let root_str = root.to_string_lossy().into_owned();
    let plant = Command::new("runuser")
        .args(["-u", &outsider.name, "--"])
        .arg(bin("armd-plant"))
        .args(["--instance", &rig.instance])
        .env(ROOT_ENV, &root_str)
        .stdin(Stdio::null())
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&plant.stderr);
    assert!(!plant.status.success(), "{stderr}");
    assert!(
        stderr.contains("permission denied: armd's iceoryx2 root")
            && stderr.contains(&format!("is not accessible to user {}", outsider.name)),
        "{stderr}"
    );
    rig.assert_alive();
    a_trajectory_completes(&rig);
    clean_attack_leftovers();
}

/// Issue 17: "Writing garbage into it made the daemon exit (`UnableToGenerateUniqueNodeId`)".
#[test]
fn regression_garbage_in_the_management_file_cannot_stop_a_start() {
    let outsider = LocalUser::create("gar");
    let rig = Rig::start("sgar1");
    rig.wait_running();
    let mgmt = management_file(&default_root());
    refused(
        &outsider,
        &format!("head -c 64 /dev/urandom > {}", quoted(&mgmt)),
    );
    drop(rig);
    let rig = Rig::start("sgar2");
    a_trajectory_completes(&rig);
}

/// Issue 17: "truncating it made the daemon hang in node creation, ignoring SIGTERM".
#[test]
fn regression_truncating_the_management_file_cannot_hang_a_start() {
    let outsider = LocalUser::create("trn");
    let rig = Rig::start("strn1");
    rig.wait_running();
    let mgmt = management_file(&default_root());
    refused(&outsider, &format!("truncate -s 0 {}", quoted(&mgmt)));
    refused(&outsider, &format!(": > {}", quoted(&mgmt)));
    drop(rig);
    let rig = Rig::start("strn2");
    a_trajectory_completes(&rig);
}

/// Issue 17: "Pre-creating iceoryx2's fixed directory under the system temp directory made the
/// daemon wait for a plant forever". armd's root is not a fixed directory under /tmp: the
/// outsider's directories there change nothing.
#[test]
fn regression_a_pre_created_directory_under_tmp_cannot_stall_the_daemon() {
    let outsider = LocalUser::create("pre");
    let _alone = attacks_alone();
    let pre = outsider.sh(
        "mkdir -p /tmp/armd-0/iceoryx2/nodes /tmp/armd-0/iceoryx2/services && chmod 700 /tmp/armd-0",
        &[],
    );
    assert!(pre.status.success(), "{pre:?}");
    assert!(!default_root().starts_with("/tmp"));
    let rig = Rig::start("spre");
    a_trajectory_completes(&rig);
    clean_attack_leftovers();
}

/// Issue 17: "iceoryx2 also reads `./config/iceoryx2.toml` relative to the working
/// directory". A valid iceoryx2 configuration planted in the working directory of the daemon
/// and the plant moves nothing: both run to the end, nothing appears at its root.
#[test]
fn regression_a_config_iceoryx2_toml_in_the_working_directory_is_not_read() {
    require_root("regression_a_config_iceoryx2_toml_in_the_working_directory_is_not_read");
    let cwd = armd_tests::fresh_dir("armd-cwd", "planted");
    let planted_root = cwd.join("planted-root");
    // armd's own configuration with another root: a file iceoryx2 would accept.
    armd_ipc::iceoryx::use_root(None).unwrap();
    let pinned = std::fs::read_to_string(default_root().join("iceoryx2.toml")).unwrap();
    let planted = pinned.replace(
        &format!("root-path = \"{}/\"", default_root().display()),
        &format!("root-path = \"{}/\"", planted_root.display()),
    );
    assert_ne!(planted, pinned);
    std::fs::create_dir_all(cwd.join("config")).unwrap();
    std::fs::write(cwd.join("config/iceoryx2.toml"), planted).unwrap();

    let instance = armd_tests::unique_instance("scwd");
    std::fs::write(cwd.join("plant.toml"), "brake_after = 5.0\n").unwrap();
    std::fs::write(cwd.join("armd.toml"), "[loop]\nfast_sample_timeout = 5.0\n").unwrap();
    let _plant = spawn_in(
        &cwd,
        "armd-plant",
        &["--instance", &instance, "--config", "plant.toml"],
    );
    let mut daemon = spawn_in(
        &cwd,
        "armd",
        &[
            "--instance",
            &instance,
            "--mode",
            "fast",
            "--duration",
            "0.5",
            "--summary",
            "--config",
            "armd.toml",
        ],
    );
    let exit = daemon
        .wait_exit(Duration::from_secs(120))
        .expect("fast run did not finish (hang guard)");
    assert!(exit.success(), "{}", daemon.stderr_text());
    let summary: serde_json::Value =
        serde_json::from_str(daemon.stdout_text().lines().last().unwrap()).unwrap();
    assert_eq!(summary["cycles"].as_u64(), Some(501), "{summary}");
    assert!(
        !planted_root.exists(),
        "iceoryx2 used the planted configuration"
    );
}

/// Removes the directory it was made for when dropped.
struct RemoveOnDrop(PathBuf);

impl Drop for RemoveOnDrop {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// Issue 17: "root's `armctl status` says 'no armd instance is running'" under the shipped
/// units: each user has a root of their own, so root's armctl looks in root's. It still finds
/// no daemon there, but now says where the service's instances are and how to reach them.
#[test]
fn regression_another_users_armctl_is_told_where_the_service_instances_are() {
    let service = LocalUser::create("svc");
    let run_armd = Path::new(armd_ipc::iceoryx::root::SERVICE_RUNTIME_DIR);
    assert!(
        !run_armd.exists(),
        "{run_armd:?} exists (an installed armd service?): this test needs to create it"
    );
    std::fs::create_dir(run_armd).unwrap();
    let _remove = RemoveOnDrop(run_armd.to_path_buf());
    let chown = Command::new("chown")
        .arg(format!("{0}:{0}", service.name))
        .arg(run_armd)
        .output()
        .unwrap();
    assert!(chown.status.success(), "{chown:?}");
    let instance = armd_tests::unique_instance("shint");
    let out = Command::new(bin("armctl"))
        .args(["--instance", &instance, "status", "--timeout", "0.5"])
        .stdin(Stdio::null())
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    // No daemon answering: exit 7 since issue 18 (client/src/exit_code.rs; 2 before).
    assert_eq!(
        out.status.code(),
        Some(i32::from(armctl::exit_code::NOT_ANSWERING)),
        "{stderr}"
    );
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    let hint = format!(
        "; the armd service's instances are in /run/armd/iceoryx2, which belongs to {0}: run `runuser -u {0} -- armctl ...`\n",
        service.name
    );
    assert!(
        stderr.starts_with(&format!("armctl: no armd instance {instance:?} is running"))
            && stderr.ends_with(&hint),
        "{stderr}"
    );
}

/// What the literal attack changed outside armd's root, undone when the test ends (also when
/// it fails): files and directories it created are removed; a file that was there before
/// (another iceoryx2 user's) gets its bytes back and is never deleted.
struct LiteralAttack {
    created: Vec<PathBuf>,
    restore: Vec<(PathBuf, Vec<u8>)>,
}

impl Drop for LiteralAttack {
    fn drop(&mut self) {
        for (path, bytes) in &self.restore {
            let _ = std::fs::write(path, bytes);
        }
        for path in self.created.iter().rev() {
            if path.is_dir() {
                let _ = std::fs::remove_dir_all(path);
            } else {
                let _ = std::fs::remove_file(path);
            }
        }
    }
}

/// Issue 17, literally: an outsider writes garbage into iceoryx2's global management files in
/// /dev/shm (`iox2_*global_mgmt`, created when absent), truncates them, and pre-creates
/// iceoryx2's fixed directory under the temp directory with files of its own; armd (its
/// private root) starts and runs a trajectory regardless.
#[test]
fn regression_the_literal_dev_shm_and_tmp_attack_of_the_issue_cannot_stop_a_start() {
    let outsider = LocalUser::create("lit");
    let _alone = attacks_alone();
    let mut attack = LiteralAttack {
        created: Vec::new(),
        restore: Vec::new(),
    };
    let mut targets: Vec<PathBuf> = std::fs::read_dir("/dev/shm")
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .filter(|p| {
            let name = p.file_name().unwrap().to_string_lossy();
            name.starts_with("iox2_") && name.ends_with("global_mgmt")
        })
        .collect();
    for path in &targets {
        attack
            .restore
            .push((path.clone(), std::fs::read(path).unwrap_or_default()));
    }
    {
        // And one of the outsider's own (world-writable, as iceoryx2 made them), so that the
        // attack is made even where every file there is another's and read-only.
        let path = PathBuf::from(format!(
            "/dev/shm/iox2_armdtest{}_node.global_mgmt",
            std::process::id()
        ));
        attack.created.push(path.clone());
        let made = outsider.sh(&format!("umask 0; : > {}", quoted(&path)), &[]);
        assert!(made.status.success(), "{made:?}");
        targets.push(path);
    }
    // $TMPDIR/iceoryx2: pre-created with the outsider's own files when absent; when another
    // user's is already there (a foreign directory is the attack's state too), left alone.
    let tmp_dir = std::env::temp_dir().join("iceoryx2");
    if !tmp_dir.exists() {
        attack.created.push(tmp_dir.clone());
        let pre = outsider.sh(
            &format!(
                "mkdir -p {d}/nodes {d}/services && head -c 256 /dev/urandom > {d}/nodes/garbage && head -c 256 /dev/urandom > {d}/services/garbage.service",
                d = quoted(&tmp_dir)
            ),
            &[],
        );
        assert!(pre.status.success(), "{pre:?}");
    }
    let mut attacks = 0;
    for path in &targets {
        let wrote = outsider.sh(&format!("head -c 64 /dev/urandom > {}", quoted(path)), &[]);
        // A pre-existing file the outsider may not write (not 0666) is no attack it can make.
        if wrote.status.success() {
            attacks += 1;
            let rig = Rig::start("slitg");
            a_trajectory_completes(&rig);
        }
        let cut = outsider.sh(&format!("truncate -s 0 {}", quoted(path)), &[]);
        if cut.status.success() {
            attacks += 1;
            let rig = Rig::start("slitt");
            a_trajectory_completes(&rig);
        }
    }
    assert!(
        attacks >= 2,
        "the outsider could not write its own file: {targets:?}"
    );
    // Nothing of armd's went to either place.
    assert!(!default_root().starts_with("/dev/shm") && !default_root().starts_with("/tmp"));
    drop(attack);
    assert!(!std::path::Path::new(&format!(
        "/dev/shm/iox2_armdtest{}_node.global_mgmt",
        std::process::id()
    ))
    .exists());
}
