//! armctl's second transport: the daemon's operators' socket (issue 17 §1.2; docs/protocol.md
//! "The socket transport"), for users in the daemon's `[access] group` who may not use its
//! iceoryx2 root.
//!
//! Which transport: `--socket PATH` or `ARMD_SOCKET` force the socket; otherwise armctl uses
//! iceoryx2 when it finds the daemon in its own root (the service user, the tests and the live
//! scenarios), and falls back to the socket at the daemon's default place
//! (`<instance>.sock` next to this user's root, or `/run/armd/<instance>.sock`) when it does
//! not. One connection per request: nothing to keep alive, and a daemon restart costs nothing.

use std::io::ErrorKind;
use std::os::unix::fs::{FileTypeExt, MetadataExt};
use std::os::unix::net::UnixStream;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;
use std::time::Duration;

use armd_core::wire::socket::{read_response, write_request, FrameError, SOCKET_STATUS_KIND};
use armd_core::wire::{ControlPoint, ControlRequestHeader, ControlResponseHeader};
use armd_ipc::client::ConnectError;

/// The environment variable that forces the socket transport at this path.
pub const SOCKET_ENV: &str = "ARMD_SOCKET";

/// Largest answer armctl reads (the configuration's JSON is a few kB).
const MAX_ANSWER_BYTES: usize = 16 << 20;

/// The service account's runtime directory (the daemon's default socket is there).
const SERVICE_DIR: &str = armd_ipc::iceoryx::root::SERVICE_RUNTIME_DIR;

static FORCED: OnceLock<PathBuf> = OnceLock::new();

/// `--socket PATH`: use the socket at `path` for every request of this process.
pub fn force_socket(path: PathBuf) {
    let _ = FORCED.set(path);
}

/// The socket forced by `--socket` or `ARMD_SOCKET`, if any.
pub fn forced_socket() -> Option<PathBuf> {
    FORCED.get().cloned().or_else(|| {
        std::env::var_os(SOCKET_ENV)
            .filter(|v| !v.is_empty())
            .map(PathBuf::from)
    })
}

/// The daemon's socket at its default place, if one is there (or there but out of reach:
/// then connecting reports the permission problem).
pub fn default_socket(instance: &str) -> Option<PathBuf> {
    let name = format!("{instance}.sock");
    let root = armd_ipc::iceoryx::chosen_root()
        .map(Path::to_path_buf)
        .unwrap_or_else(armd_ipc::iceoryx::root::default_root);
    let candidates = [
        root.parent().map(|p| p.join(&name)),
        Some(Path::new(SERVICE_DIR).join(&name)),
    ];
    candidates
        .into_iter()
        .flatten()
        .find(|p| match std::fs::symlink_metadata(p) {
            Ok(m) => m.file_type().is_socket(),
            Err(e) => e.kind() == ErrorKind::PermissionDenied,
        })
}

/// The name of the group that may use the socket at `path` (its group, else its
/// directory's, else `armd`), for the permission-denied message.
fn socket_group(path: &Path) -> String {
    let gid = std::fs::metadata(path)
        .or_else(|_| std::fs::metadata(path.parent().unwrap_or(Path::new("/"))))
        .map(|m| m.gid())
        .ok();
    gid.and_then(group_name).unwrap_or_else(|| "armd".into())
}

fn group_name(gid: u32) -> Option<String> {
    let mut group: libc::group = {
        // SAFETY: `libc::group` is a C struct of pointers and integers: all zeroes is valid.
        unsafe { std::mem::zeroed() }
    };
    let mut buf = vec![0u8; 16 * 1024];
    let mut result: *mut libc::group = std::ptr::null_mut();
    // SAFETY: getgrgid_r writes the entry into `group` and its strings into `buf` (of the
    // length given); `result` points at `group` or is null.
    let rc = unsafe {
        libc::getgrgid_r(
            gid,
            &mut group,
            buf.as_mut_ptr().cast(),
            buf.len(),
            &mut result,
        )
    };
    if rc != 0 || result.is_null() {
        return None;
    }
    // SAFETY: on success gr_name is a NUL-terminated string inside `buf`, alive here.
    let name = unsafe { std::ffi::CStr::from_ptr(group.gr_name) };
    Some(name.to_string_lossy().into_owned())
}

/// A failure of one request on the socket.
#[derive(Debug)]
pub enum SocketFailure {
    Connect(ConnectError),
    /// No answer within the timeout.
    NoAnswer,
    /// The exchange broke (the daemon closed the connection, a bad frame).
    Broken(String),
}

/// The socket of one daemon instance.
#[derive(Clone, Debug)]
pub struct SocketClient {
    path: PathBuf,
    instance: String,
}

impl SocketClient {
    /// A client of the socket at `path`, checked by connecting once (permission, a daemon
    /// listening).
    pub fn open(path: PathBuf, instance: &str) -> Result<Self, ConnectError> {
        let client = Self {
            path,
            instance: instance.into(),
        };
        client.connect()?;
        Ok(client)
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// What the service is called in messages.
    pub fn service(&self) -> String {
        format!("socket {}", self.path.display())
    }

    fn connect(&self) -> Result<UnixStream, ConnectError> {
        UnixStream::connect(&self.path).map_err(|e| match e.kind() {
            ErrorKind::PermissionDenied => ConnectError::PermissionDenied(format!(
                "permission denied on {}: armctl must run as a member of group {} (or as the service user)",
                self.path.display(),
                socket_group(&self.path)
            )),
            ErrorKind::NotFound | ErrorKind::ConnectionRefused => ConnectError::NoDaemon {
                instance: self.instance.clone(),
                service: self.service(),
            },
            _ => ConnectError::Failed {
                instance: self.instance.clone(),
                service: self.service(),
                why: "connecting to the socket failed",
            },
        })
    }

    /// One request and its answer, waiting at most `timeout` for each step.
    pub fn exchange(
        &self,
        header: &ControlRequestHeader,
        points: &[ControlPoint],
        timeout: Duration,
    ) -> Result<(ControlResponseHeader, Vec<u8>), SocketFailure> {
        let mut stream = self.connect().map_err(SocketFailure::Connect)?;
        let timeout = timeout.max(Duration::from_millis(1));
        let _ = stream.set_read_timeout(Some(timeout));
        let _ = stream.set_write_timeout(Some(timeout));
        write_request(&mut stream, header, points).map_err(|e| {
            SocketFailure::Broken(format!(
                "sending the request failed ({e}; the daemon stopped?)"
            ))
        })?;
        read_response(&mut stream, MAX_ANSWER_BYTES).map_err(|e| match e {
            FrameError::Io(e)
                if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut) =>
            {
                SocketFailure::NoAnswer
            }
            FrameError::Closed => SocketFailure::Broken(
                "the daemon closed the connection without an answer (it stopped?)".into(),
            ),
            e => SocketFailure::Broken(format!("reading the answer failed: {e}")),
        })
    }

    /// The daemon's newest published status (bytes as sent), or why not.
    pub fn status_bytes(
        &self,
        timeout: Duration,
    ) -> Result<(ControlResponseHeader, Vec<u8>), SocketFailure> {
        let header = ControlRequestHeader {
            kind: SOCKET_STATUS_KIND,
            ..Default::default()
        };
        self.exchange(&header, &[], timeout)
    }
}

/// The socket to use for `instance` after iceoryx2 failed with `iceoryx` (its error is kept
/// when there is no socket to fall back to).
pub fn fallback(instance: &str, iceoryx: ConnectError) -> Result<SocketClient, ConnectError> {
    let usable = matches!(
        iceoryx,
        ConnectError::NoDaemon { .. }
            | ConnectError::PermissionDenied(_)
            | ConnectError::Root(_)
            | ConnectError::NoNode(_)
    );
    match default_socket(instance) {
        Some(path) if usable => match SocketClient::open(path, instance) {
            // A stale socket (its daemon killed): the iceoryx2 answer says it better. So it
            // does when this user pointed armctl at the service's root (ARMD_IPC_ROOT) and
            // may use neither: it names the root and the user to run as.
            Err(ConnectError::NoDaemon { .. }) => Err(iceoryx),
            Err(ConnectError::PermissionDenied(_))
                if matches!(iceoryx, ConnectError::PermissionDenied(_)) =>
            {
                Err(iceoryx)
            }
            other => other,
        },
        _ => Err(iceoryx),
    }
}
