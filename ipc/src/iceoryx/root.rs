//! The private root directory of armd's iceoryx2 resources: which one, and why it can be
//! trusted.
//!
//! Every iceoryx2 resource of armd's [`Service`](super::Service) is a file under this one
//! directory, so the directory is the whole of armd's IPC attack surface. It is trusted only
//! if no other user can have put anything into it or can replace it: the root and every
//! directory above it are owned by this process's user or by root, the root is not group- or
//! other-writable and is not a symbolic link, and an ancestor that others can write is sticky
//! (as `/tmp` is: no one else can rename or remove what this user made there). A root that
//! fails a check is refused with one line naming the path and its owner, before any iceoryx2
//! node is created.
//!
//! The root, in order of precedence (the first that applies):
//! 1. the configuration's `[ipc] root` (daemon and plant), or `ARMD_IPC_ROOT`;
//! 2. `/run/armd/iceoryx2` when `/run/armd` exists and belongs to this user: the service
//!    account under systemd's `RuntimeDirectory=armd`;
//! 3. `$XDG_RUNTIME_DIR/armd/iceoryx2` when `XDG_RUNTIME_DIR` is an absolute directory of this
//!    user (a desktop or ssh session: `/run/user/<uid>`, 0700, tmpfs);
//! 4. for root, `/run/armd-0/iceoryx2` (`/run` is root's alone);
//! 5. otherwise `/tmp/armd-<uid>/iceoryx2`: another user can pre-create `/tmp/armd-<uid>`, and
//!    then start-up is refused (with the owner's name) rather than trusting their directory.

use std::ffi::CStr;
use std::fs::{self, DirBuilder, Metadata};
use std::os::unix::fs::{DirBuilderExt, MetadataExt, PermissionsExt};
use std::path::{Path, PathBuf};

/// The environment variable that names the root when no configuration file does.
pub const ROOT_ENV: &str = "ARMD_IPC_ROOT";

/// The runtime directory systemd creates for the service account (`RuntimeDirectory=armd`).
pub const SERVICE_RUNTIME_DIR: &str = "/run/armd";

/// Name of the root directory inside a runtime directory.
const ROOT_DIR_NAME: &str = "iceoryx2";

/// Why a root directory is not used.
#[derive(Debug, thiserror::Error)]
pub enum RootError {
    #[error("ipc root {path:?}: must be an absolute path")]
    NotAbsolute { path: PathBuf },
    #[error("ipc root {path:?}: must be a path of UTF-8 characters iceoryx2 accepts")]
    NotAccepted { path: PathBuf },
    #[error("ipc root {path:?}: cannot create it: {reason}")]
    Create {
        path: PathBuf,
        reason: std::io::Error,
    },
    #[error("ipc root {path:?}: cannot inspect it: {reason}")]
    Inspect {
        path: PathBuf,
        reason: std::io::Error,
    },
    #[error(
        "ipc root {path:?}: is not a directory (a symbolic link or a file); refusing to use it"
    )]
    NotADirectory { path: PathBuf },
    /// The root is inside a directory this user may not enter: it belongs to another user
    /// (the daemon's), whose processes alone may use it.
    #[error(
        "permission denied: armd's iceoryx2 root {path:?} is not accessible to user {me} ({dir:?}: owner {owner}, mode {mode:o}); run it as the user armd runs as ({owner_name}, e.g. `sudo armctl ...`)"
    )]
    PermissionDenied {
        path: PathBuf,
        dir: PathBuf,
        owner: String,
        owner_name: String,
        mode: u32,
        me: String,
    },
    #[error(
        "ipc root {path:?}: owned by {owner}, not by this process's user ({me}); refusing to use it"
    )]
    ForeignOwner {
        path: PathBuf,
        owner: String,
        me: String,
    },
    #[error(
        "ipc root {path:?}: mode {mode:04o} lets users other than its owner {owner} write into it; refusing to use it"
    )]
    Writable {
        path: PathBuf,
        mode: u32,
        owner: String,
    },
    #[error("ipc root {path:?}: cannot write the pinned iceoryx2 configuration: {reason}")]
    PinConfig {
        path: PathBuf,
        reason: std::io::Error,
    },
    #[error("ipc root {path:?}: iceoryx2's process-wide configuration was already set to another root ({other})")]
    AlreadyPinned { path: PathBuf, other: String },
}

/// The root directory this process uses unless a configuration file names one (precedence
/// 1 (environment) to 5 above).
/// Whether `path` lies on a RAM file system (tmpfs or ramfs). The root's files are mapped as
/// shared memory: on a disk file system the kernel writes their dirty pages back, which costs
/// I/O and write faults on the loop's pages after each writeback. `None`: `statfs` failed.
pub fn is_on_ram_filesystem(path: &Path) -> Option<bool> {
    const TMPFS_MAGIC: i64 = 0x0102_1994;
    const RAMFS_MAGIC: i64 = 0x8584_58f6;
    let c = std::ffi::CString::new(path.as_os_str().as_encoded_bytes()).ok()?;
    // SAFETY: statfs(2) writes only into the zeroed struct we own; `c` is NUL-terminated.
    let mut st: libc::statfs = unsafe { std::mem::zeroed() };
    if unsafe { libc::statfs(c.as_ptr(), &mut st) } != 0 {
        return None;
    }
    #[allow(clippy::unnecessary_cast)] // f_type's integer type differs between targets
    let kind = st.f_type as i64;
    Some(kind == TMPFS_MAGIC || kind == RAMFS_MAGIC)
}

pub fn default_root() -> PathBuf {
    if let Some(env) = std::env::var_os(ROOT_ENV).filter(|v| !v.is_empty()) {
        return PathBuf::from(env);
    }
    let uid = euid();
    let owned_dir = |p: &Path| {
        fs::metadata(p)
            .map(|m| m.is_dir() && m.uid() == uid)
            .unwrap_or(false)
    };
    let service = Path::new(SERVICE_RUNTIME_DIR);
    if owned_dir(service) {
        return service.join(ROOT_DIR_NAME);
    }
    if let Some(xdg) = std::env::var_os("XDG_RUNTIME_DIR").map(PathBuf::from) {
        if xdg.is_absolute() && owned_dir(&xdg) {
            return xdg.join("armd").join(ROOT_DIR_NAME);
        }
    }
    if uid == 0 {
        return PathBuf::from("/run/armd-0").join(ROOT_DIR_NAME);
    }
    PathBuf::from(format!("/tmp/armd-{uid}")).join(ROOT_DIR_NAME)
}

/// When the service account's runtime directory (`/run/armd`) exists but belongs to another
/// user than this process's, the clause that tells a client where the service's instances
/// are: each user has a root of their own, so another user's armctl finds no daemon in its
/// own (issue 17: root's `armctl status` said only "no armd instance is running").
pub fn service_root_hint() -> Option<String> {
    let meta = fs::metadata(SERVICE_RUNTIME_DIR).ok()?;
    let me = euid();
    if !meta.is_dir() || meta.uid() == me {
        return None;
    }
    let owner = bare_user_name(meta.uid());
    Some(format!(
        "; the armd service's instances are in {SERVICE_RUNTIME_DIR}/{ROOT_DIR_NAME}, which belongs to {owner}: run `runuser -u {owner} -- armctl ...`"
    ))
}

/// Creates `root` (and the directories missing above it, each 0700) if it does not exist, and
/// checks that it can be trusted (module documentation).
pub fn prepare(root: &Path) -> Result<(), RootError> {
    if !root.is_absolute() {
        return Err(RootError::NotAbsolute {
            path: root.to_owned(),
        });
    }
    if root.to_str().is_none() {
        return Err(RootError::NotAccepted {
            path: root.to_owned(),
        });
    }
    match fs::symlink_metadata(root) {
        Ok(_) => {}
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            DirBuilder::new()
                .recursive(true)
                .mode(0o700)
                .create(root)
                .map_err(|reason| RootError::Create {
                    path: root.to_owned(),
                    reason,
                })?;
        }
        Err(e) if e.kind() == std::io::ErrorKind::PermissionDenied => {
            return Err(denied(root, euid()));
        }
        Err(reason) => {
            return Err(RootError::Inspect {
                path: root.to_owned(),
                reason,
            })
        }
    }
    check_trusted(root)
}

/// The checks of [`prepare`] on an existing `root`.
pub fn check_trusted(root: &Path) -> Result<(), RootError> {
    let me = euid();
    let inspect = |p: &Path, follow: bool| {
        let m = if follow {
            fs::metadata(p)
        } else {
            fs::symlink_metadata(p)
        };
        m.map_err(|reason| {
            if reason.kind() == std::io::ErrorKind::PermissionDenied {
                return denied(root, me);
            }
            RootError::Inspect {
                path: p.to_owned(),
                reason,
            }
        })
    };
    let meta = inspect(root, false)?;
    if !meta.is_dir() {
        return Err(RootError::NotADirectory {
            path: root.to_owned(),
        });
    }
    if meta.uid() != me {
        return Err(foreign(root, &meta, me));
    }
    if meta.permissions().mode() & 0o022 != 0 {
        return Err(RootError::Writable {
            path: root.to_owned(),
            mode: meta.permissions().mode() & 0o7777,
            owner: user_name(meta.uid()),
        });
    }
    // Above the root: whoever can replace a directory on the way can replace the root.
    for dir in root.ancestors().skip(1) {
        let meta = inspect(dir, true)?;
        if meta.uid() != me && meta.uid() != 0 {
            return Err(foreign(dir, &meta, me));
        }
        let mode = meta.permissions().mode();
        let sticky = mode & 0o1000 != 0;
        if mode & 0o022 != 0 && !sticky {
            return Err(RootError::Writable {
                path: dir.to_owned(),
                mode: mode & 0o7777,
                owner: user_name(meta.uid()),
            });
        }
    }
    Ok(())
}

/// [`RootError::PermissionDenied`] for `root`, naming the lowest directory above it this user
/// can see but not enter.
fn denied(root: &Path, me: u32) -> RootError {
    let blocking = root
        .ancestors()
        .skip(1)
        .find_map(|dir| fs::metadata(dir).ok().map(|m| (dir.to_owned(), m)));
    let (dir, owner, mode) = match blocking {
        Some((dir, m)) => (dir, m.uid(), m.permissions().mode() & 0o7777),
        None => (PathBuf::from("/"), 0, 0),
    };
    RootError::PermissionDenied {
        path: root.to_owned(),
        dir,
        owner: user_name(owner),
        owner_name: bare_user_name(owner),
        mode,
        me: bare_user_name(me),
    }
}

fn foreign(path: &Path, meta: &Metadata, me: u32) -> RootError {
    RootError::ForeignOwner {
        path: path.to_owned(),
        owner: user_name(meta.uid()),
        me: user_name(me),
    }
}

/// This process's effective user id.
pub fn euid() -> u32 {
    // SAFETY: geteuid has no preconditions and cannot fail.
    unsafe { libc::geteuid() }
}

/// `name (uid N)`, or `uid N` for a uid without a passwd entry.
pub fn user_name(uid: u32) -> String {
    match passwd_name(uid) {
        Some(name) => format!("{name} (uid {uid})"),
        None => format!("uid {uid}"),
    }
}

/// `name`, or `uid N` for a uid without a passwd entry.
pub fn bare_user_name(uid: u32) -> String {
    passwd_name(uid).unwrap_or_else(|| format!("uid {uid}"))
}

/// The passwd entry's name of `uid` (also how the daemon finds a socket client's groups).
pub fn passwd_name(uid: u32) -> Option<String> {
    let mut buf = vec![0 as libc::c_char; 4096];
    // SAFETY: a zeroed passwd is a valid out-parameter for getpwuid_r.
    let mut pwd: libc::passwd = unsafe { std::mem::zeroed() };
    let mut result: *mut libc::passwd = std::ptr::null_mut();
    // SAFETY: every pointer is valid for the call; buf outlives the read of pw_name below.
    let rc = unsafe { libc::getpwuid_r(uid, &mut pwd, buf.as_mut_ptr(), buf.len(), &mut result) };
    if rc == 0 && !result.is_null() && !pwd.pw_name.is_null() {
        // SAFETY: getpwuid_r succeeded: pw_name is a NUL-terminated string inside buf.
        return Some(
            unsafe { CStr::from_ptr(pwd.pw_name) }
                .to_string_lossy()
                .into_owned(),
        );
    }
    None
}

#[cfg(test)]
mod ram_filesystem_tests {
    use super::*;

    #[test]
    fn dev_shm_is_a_ram_file_system_and_the_source_tree_is_not() {
        assert_eq!(is_on_ram_filesystem(Path::new("/dev/shm")), Some(true));
        assert_eq!(
            is_on_ram_filesystem(Path::new(env!("CARGO_MANIFEST_DIR"))),
            Some(false)
        );
        assert_eq!(is_on_ram_filesystem(Path::new("/nonexistent/armd")), None);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let dir =
            std::env::temp_dir().join(format!("armd-root-test-{}-{name}", std::process::id()));
        let _ = fs::remove_dir_all(&dir);
        dir
    }

    #[test]
    fn a_missing_root_is_created_owner_only() {
        let base = scratch("create");
        let root = base.join("a").join("iceoryx2");
        prepare(&root).unwrap();
        let mode = fs::metadata(&root).unwrap().permissions().mode() & 0o777;
        assert_eq!(mode, 0o700);
        fs::remove_dir_all(&base).unwrap();
    }

    #[test]
    fn a_group_writable_root_is_refused_with_its_mode() {
        let base = scratch("writable");
        let root = base.join("iceoryx2");
        prepare(&root).unwrap();
        fs::set_permissions(&root, fs::Permissions::from_mode(0o770)).unwrap();
        let e = prepare(&root).unwrap_err().to_string();
        assert!(
            e.contains("mode 0770 lets users other than its owner"),
            "{e}"
        );
        assert!(e.contains(&format!("{root:?}")), "{e}");
        fs::remove_dir_all(&base).unwrap();
    }

    #[test]
    fn a_symbolic_link_as_root_is_refused() {
        let base = scratch("link");
        fs::create_dir_all(base.join("real")).unwrap();
        std::os::unix::fs::symlink(base.join("real"), base.join("iceoryx2")).unwrap();
        let e = prepare(&base.join("iceoryx2")).unwrap_err().to_string();
        assert!(e.contains("is not a directory (a symbolic link"), "{e}");
        fs::remove_dir_all(&base).unwrap();
    }

    #[test]
    fn a_relative_root_is_refused() {
        let e = prepare(Path::new("config/iceoryx2"))
            .unwrap_err()
            .to_string();
        assert_eq!(e, "ipc root \"config/iceoryx2\": must be an absolute path");
    }
}
