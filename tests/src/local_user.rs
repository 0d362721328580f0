//! A local user created for one test and removed when it ends (also when the test fails: the
//! guard's `Drop`), and commands run as that user. Tests of who may use armd (issue 17) need a
//! second user on the machine; they need root to create one.

use std::process::{Command, Output, Stdio};

/// Panics with a clear message unless the tests run as root: a test that needs another local
/// user must fail, not pass silently, where it cannot create one.
pub fn require_root(what: &str) {
    // SAFETY: geteuid has no preconditions.
    let euid = unsafe { libc::geteuid() };
    assert_eq!(
        euid, 0,
        "{what}: this test creates local users (useradd) and runs commands as them; run it as root (CI does)"
    );
}

/// A local user (and its user group) that exists while the guard lives.
pub struct LocalUser {
    pub name: String,
    pub uid: u32,
}

impl LocalUser {
    /// Creates the user `armdt<pid><tag>` (no home, no login shell, its own group).
    pub fn create(tag: &str) -> LocalUser {
        require_root(tag);
        let name = format!("armdt{}{tag}", std::process::id());
        assert!(name.len() <= 32, "user name {name:?} too long");
        // A leftover of an earlier, killed run of the same pid would make useradd fail.
        let _ = Command::new("userdel").arg(&name).output();
        let out = Command::new("useradd")
            .args([
                "--no-create-home",
                "--user-group",
                "--shell",
                "/usr/sbin/nologin",
            ])
            .arg(&name)
            .output()
            .expect("running useradd");
        assert!(
            out.status.success(),
            "useradd {name}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let id = Command::new("id").args(["-u", &name]).output().unwrap();
        let uid = String::from_utf8_lossy(&id.stdout).trim().parse().unwrap();
        LocalUser { name, uid }
    }

    /// `sh -c script` as this user, with `env` added; its output.
    pub fn sh(&self, script: &str, env: &[(&str, &str)]) -> Output {
        Command::new("runuser")
            .args(["-u", &self.name, "--", "sh", "-c", script])
            .envs(env.iter().copied())
            .stdin(Stdio::null())
            .output()
            .expect("running runuser")
    }
}

impl Drop for LocalUser {
    fn drop(&mut self) {
        // Every command of the user ran to its end ([`LocalUser::sh`] waits for it).
        let _ = Command::new("userdel").arg(&self.name).output();
    }
}
