//! The operators' socket: the control protocol on a Unix-domain stream socket (issue 17
//! §1.2), for members of `[access] group`, who may not use armd's iceoryx2 root (it is the
//! service user's alone).
//!
//! The socket is created at start with mode 0660 and group `[access] group` (0600 if that
//! group cannot be given: never world-accessible); a stale socket of ours from a killed daemon
//! is replaced, anything else at the path refuses the start of the socket. An accepting thread
//! (housekeeping CPU, normal priority) hands each connection to a thread of its own, at most
//! `[access] max_connections` at once (one more is answered `busy` and closed). Every read and
//! write has a timeout, so a client that sends half a frame or stops reading only loses its
//! own connection. Framing: [`armd_core::wire::socket`].
//!
//! Requests go to the same handlers as on iceoryx2: hold, cancel and resume are issued here
//! directly ([`issue_safety`], as the safety server does: never behind a validation); every
//! other request goes to the control server, which answers it exactly as an iceoryx2 request;
//! the status request is answered from the status thread's last published status. Nothing
//! here touches the loop thread. The peer's uid, gid and pid (`SO_PEERCRED`) are logged with
//! every commanding request.

use std::collections::HashMap;
use std::io::ErrorKind;
use std::os::unix::fs::{FileTypeExt, MetadataExt, PermissionsExt};
use std::os::unix::io::AsRawFd;
use std::os::unix::net::{UnixListener, UnixStream};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::mpsc::{self, SyncSender, TrySendError};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use armd_core::trajectory::RejectCode;
use armd_core::wire::socket::{
    read_request, status_bytes, write_response, FrameError, SOCKET_STATUS_KIND,
};
use armd_core::wire::{
    ClientIdentity, ClientTransport, ControlRequestHeader, ControlResponseHeader, PROTOCOL_VERSION,
};

use crate::commands::CommandSender;
use crate::config::access::AccessConfig;
use crate::server::access_class::{read_only_may, read_only_refusal, ClientClass, ReadOnlyRule};
use crate::server::client_log::ClientLog;
use crate::server::reply::{check_request, issue_safety, Reply, SafetyCommand, SocketRequest};
use crate::server::spawn_thread;
use crate::shared::Shared;

/// The pause after a failed accept or poll (EMFILE and the like) before the next try. The
/// idle accepting thread does not poll: it sleeps in poll(2) until a connection or its stop.
const ACCEPT_RETRY: Duration = Duration::from_millis(5);

/// Why the socket could not be set up (the daemon then runs without it, and says so).
#[derive(Debug, thiserror::Error)]
pub enum SocketError {
    #[error("operators' socket {path:?}: {what}")]
    Path { path: PathBuf, what: String },
    #[error("operators' socket {path:?}: {what}: {reason}")]
    Io {
        path: PathBuf,
        what: &'static str,
        reason: std::io::Error,
    },
}

/// What the socket server gets from the control server's start.
pub(crate) struct SocketContext<const N: usize> {
    pub instance: String,
    pub path: PathBuf,
    pub access: AccessConfig,
    pub sender: CommandSender<N>,
    pub shared: Arc<Shared>,
    /// To the control server (every request but hold, cancel, resume and status).
    pub control: SyncSender<SocketRequest>,
    /// `[trajectory] max_points`: a longer request is refused from its length alone.
    pub max_points: usize,
    pub housekeeping_cpu: i32,
    /// Where answered commands are noted with their (verified) client.
    pub log: Arc<ClientLog>,
}

/// The connecting process, from `SO_PEERCRED`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Peer {
    pub uid: u32,
    pub gid: u32,
    pub pid: i32,
}

/// The credentials of the process at the other end of `stream`.
pub fn peer_credentials(stream: &UnixStream) -> std::io::Result<Peer> {
    let mut cred = libc::ucred {
        pid: 0,
        uid: 0,
        gid: 0,
    };
    let mut len = std::mem::size_of::<libc::ucred>() as libc::socklen_t;
    // SAFETY: getsockopt writes at most `len` bytes into `cred`, a live ucred.
    let rc = unsafe {
        libc::getsockopt(
            stream.as_raw_fd(),
            libc::SOL_SOCKET,
            libc::SO_PEERCRED,
            (&mut cred as *mut libc::ucred).cast(),
            &mut len,
        )
    };
    if rc != 0 {
        return Err(std::io::Error::last_os_error());
    }
    Ok(Peer {
        uid: cred.uid,
        gid: cred.gid,
        pid: cred.pid,
    })
}

/// The gid of group `name`, if it exists.
pub fn group_id(name: &str) -> Option<u32> {
    let c = std::ffi::CString::new(name).ok()?;
    // SAFETY: `libc::group` is a C struct of pointers and integers: all zeroes is valid.
    let mut group: libc::group = unsafe { std::mem::zeroed() };
    let mut buf = vec![0u8; 16 * 1024];
    let mut result: *mut libc::group = std::ptr::null_mut();
    // SAFETY: getgrnam_r writes the entry into `group` and its strings into `buf` (of the
    // length given); `result` points at `group` or is null.
    let rc = unsafe {
        libc::getgrnam_r(
            c.as_ptr(),
            &mut group,
            buf.as_mut_ptr().cast(),
            buf.len(),
            &mut result,
        )
    };
    (rc == 0 && !result.is_null()).then_some(group.gr_gid)
}

/// Create the listening socket at `path`: a stale socket of this user's (nobody listening)
/// is replaced; it is bound under a temporary name, given its group and mode, then renamed
/// into place, so it is never reachable with looser permissions. Returns the listener and
/// the mode it got.
pub fn bind(path: &Path, group: &str) -> Result<(UnixListener, u32), SocketError> {
    let io = |what: &'static str| {
        move |reason| SocketError::Io {
            path: path.to_owned(),
            what,
            reason,
        }
    };
    match std::fs::symlink_metadata(path) {
        Ok(m) => {
            let me = armd_ipc::iceoryx::root::euid();
            if !m.file_type().is_socket() || m.uid() != me {
                return Err(SocketError::Path {
                    path: path.to_owned(),
                    what: format!(
                        "something else is there (owner {}, not a socket of this user's); refusing to replace it",
                        armd_ipc::iceoryx::root::user_name(m.uid())
                    ),
                });
            }
            if UnixStream::connect(path).is_ok() {
                return Err(SocketError::Path {
                    path: path.to_owned(),
                    what: "another daemon is serving it (is this instance running twice?)".into(),
                });
            }
            std::fs::remove_file(path).map_err(io("removing the stale socket"))?;
        }
        Err(e) if e.kind() == ErrorKind::NotFound => {}
        Err(e) => return Err(io("inspecting the path")(e)),
    }
    let tmp = path.with_extension(format!("sock.{}.tmp", std::process::id()));
    let _ = std::fs::remove_file(&tmp);
    let listener = UnixListener::bind(&tmp).map_err(io("binding"))?;
    let mode = match group_id(group) {
        None => {
            tracing::warn!(
                "operators' socket {}: group {group:?} does not exist: only the service user can use the socket (mode 0600)",
                path.display()
            );
            0o600
        }
        // Already the group (the units' `Group=armd`: a new file gets the creator's group):
        // no chown, which the units' `SystemCallFilter=~@privileged` refuses with EPERM
        // (@privileged holds @chown; found under systemd by scripts/check-units-nspawn.sh).
        Some(gid) if std::fs::metadata(&tmp).is_ok_and(|m| m.gid() == gid) => 0o660,
        Some(gid) => match std::os::unix::fs::chown(&tmp, None, Some(gid)) {
            Ok(()) => 0o660,
            Err(e) => {
                tracing::warn!(
                    "operators' socket {}: cannot give it to group {group:?} ({e}): only the service user can use the socket (mode 0600)",
                    path.display()
                );
                0o600
            }
        },
    };
    let placed = std::fs::set_permissions(&tmp, std::fs::Permissions::from_mode(mode))
        .map_err(io("setting its mode"))
        .and_then(|()| std::fs::rename(&tmp, path).map_err(io("moving it into place")));
    if let Err(e) = placed {
        let _ = std::fs::remove_file(&tmp);
        return Err(e);
    }
    listener
        .set_nonblocking(true)
        .map_err(io("making it non-blocking"))?;
    Ok((listener, mode))
}

struct Served<const N: usize> {
    ctx: SocketContext<N>,
    /// The read-only groups, resolved at start.
    read_only: ReadOnlyRule,
    open: AtomicUsize,
    /// Open connections per uid (`[access] max_connections_per_uid`).
    per_uid: Mutex<HashMap<u32, usize>>,
}

/// A connection's place in the counts, given back when it ends (even by a panic, or a
/// thread that could not be started: the slot is dropped with its closure).
struct Slot<const N: usize> {
    served: Arc<Served<N>>,
    uid: u32,
}

impl<const N: usize> Drop for Slot<N> {
    fn drop(&mut self) {
        self.served.open.fetch_sub(1, Ordering::AcqRel);
        let mut per_uid = lock(&self.served.per_uid);
        if let Some(n) = per_uid.get_mut(&self.uid) {
            *n -= 1;
            if *n == 0 {
                per_uid.remove(&self.uid);
            }
        }
    }
}

fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    // The counts stay consistent whatever panicked (each update is one statement).
    m.lock().unwrap_or_else(|poisoned| poisoned.into_inner())
}

/// The accepting thread: stopped (woken from its wait) and joined by the control server.
pub(crate) struct SocketThread {
    join: std::thread::JoinHandle<()>,
    /// Dropping this end wakes the accepting thread's poll(2).
    wake: UnixStream,
}

impl SocketThread {
    /// Wake the accepting thread (the loop is done) and wait for it.
    pub(crate) fn stop_and_join(self) -> std::thread::Result<()> {
        drop(self.wake);
        self.join.join()
    }
}

/// Create the socket and start the accepting thread; it ends (and removes the socket) once
/// the control server stops it. A socket that cannot be created is logged and the daemon
/// runs without.
pub(crate) fn spawn<const N: usize>(ctx: SocketContext<N>) -> Option<SocketThread> {
    let read_only = match ctx.access.read_only_gids() {
        Ok(groups) => ReadOnlyRule::new(groups),
        Err(e) => {
            // Checked when the configuration was loaded; a group deleted since then.
            tracing::error!(
                "{e}; operators cannot reach this daemon (only the service user, over iceoryx2)"
            );
            return None;
        }
    };
    let (listener, mode) = match bind(&ctx.path, &ctx.access.group) {
        Ok(l) => l,
        Err(e) => {
            tracing::error!(
                "{e}; operators cannot reach this daemon (only the service user, over iceoryx2)"
            );
            return None;
        }
    };
    let (wake, woken) = match UnixStream::pair() {
        Ok(pair) => pair,
        Err(e) => {
            tracing::error!("operators' socket: no wake-up pair for the accepting thread ({e}); operators cannot reach this daemon");
            return None;
        }
    };
    tracing::info!(
        instance = %ctx.instance,
        socket = %ctx.path.display(),
        mode = format!("{mode:04o}"),
        group = %ctx.access.group,
        max_connections = ctx.access.max_connections,
        max_connections_per_uid = ctx.access.per_uid_limit(),
        read_only_groups = ?ctx.access.read_only_groups,
        "operators' socket ready"
    );
    let served = Arc::new(Served {
        ctx,
        read_only,
        open: AtomicUsize::new(0),
        per_uid: Mutex::new(HashMap::new()),
    });
    match spawn_thread("armd-socket", move || accept(listener, woken, served)) {
        Ok(join) => Some(SocketThread { join, wake }),
        Err(e) => {
            tracing::error!("{e}");
            None
        }
    }
}

/// Wait, without a timeout, until a connection is pending on `listener` (true) or `woken`
/// becomes readable: its other end was dropped, time to stop (false). Costs nothing while
/// idle (no periodic wake-up).
fn wait_for_connection(listener: &UnixListener, woken: &UnixStream) -> bool {
    let mut fds = [
        libc::pollfd {
            fd: listener.as_raw_fd(),
            events: libc::POLLIN,
            revents: 0,
        },
        libc::pollfd {
            fd: woken.as_raw_fd(),
            events: libc::POLLIN,
            revents: 0,
        },
    ];
    loop {
        // SAFETY: `fds` is an array of two live pollfd structs, its length passed.
        let rc = unsafe { libc::poll(fds.as_mut_ptr(), fds.len() as libc::nfds_t, -1) };
        if rc < 0 {
            let e = std::io::Error::last_os_error();
            if e.kind() == ErrorKind::Interrupted {
                continue;
            }
            tracing::warn!("socket: waiting for connections: {e}");
            std::thread::sleep(ACCEPT_RETRY);
        }
        return fds[1].revents == 0;
    }
}

fn accept<const N: usize>(listener: UnixListener, woken: UnixStream, served: Arc<Served<N>>) {
    if let Err(e) = armd_ipc::rt::pin_current_thread(served.ctx.housekeeping_cpu) {
        tracing::debug!("socket server not pinned: {e}");
    }
    while wait_for_connection(&listener, &woken)
        && !served.ctx.shared.loop_done.load(Ordering::Acquire)
    {
        // Non-blocking: a connection that went away between the wake-up and here is
        // WouldBlock, not a hang.
        let stream = match listener.accept() {
            Ok((stream, _)) => stream,
            Err(e) if e.kind() == ErrorKind::WouldBlock => continue,
            Err(e) => {
                // (EMFILE and the like: retried after a pause, not in a busy loop.)
                tracing::warn!("socket: accepting a connection: {e}");
                std::thread::sleep(ACCEPT_RETRY);
                continue;
            }
        };
        admit(stream, &served);
    }
    if let Err(e) = std::fs::remove_file(&served.ctx.path) {
        tracing::debug!("removing the operators' socket: {e}");
    }
}

/// Give `stream` a thread of its own, or answer it `busy` when every connection, or every
/// one its uid may hold, is in use.
fn admit<const N: usize>(stream: UnixStream, served: &Arc<Served<N>>) {
    let access = &served.ctx.access;
    let peer = match peer_credentials(&stream) {
        Ok(p) => p,
        Err(e) => {
            tracing::warn!("socket: no peer credentials ({e}); connection closed");
            return;
        }
    };
    if served.open.fetch_add(1, Ordering::AcqRel) >= access.max_connections {
        served.open.fetch_sub(1, Ordering::AcqRel);
        return refuse_busy(
            stream,
            access,
            format!(
                "the operators' socket has all {} connections in use (`max_connections` in the [access] section of the daemon's config); try again later",
                access.max_connections
            ),
        );
    }
    let limit = access.per_uid_limit();
    {
        let mut per_uid = lock(&served.per_uid);
        let n = per_uid.entry(peer.uid).or_insert(0);
        if *n >= limit {
            drop(per_uid);
            served.open.fetch_sub(1, Ordering::AcqRel);
            tracing::info!(
                uid = peer.uid,
                pid = peer.pid,
                limit,
                "socket: connection refused, its uid has every connection it may hold"
            );
            return refuse_busy(
                stream,
                access,
                format!(
                    "uid {} already holds {limit} connections to the operators' socket, as many as one uid may (`max_connections_per_uid` in the [access] section of the daemon's config); close one and try again",
                    peer.uid
                ),
            );
        }
        *n += 1;
    }
    let slot = Slot {
        served: served.clone(),
        uid: peer.uid,
    };
    let spawned = std::thread::Builder::new()
        .name("armd-socket-conn".into())
        .spawn(move || connection(stream, &slot.served, peer));
    if let Err(e) = spawned {
        // The closure and its slot are gone with the failed spawn: the counts are back.
        tracing::warn!("socket: cannot start a connection thread: {e}");
    }
}

fn io_timeout(access: &AccessConfig) -> Duration {
    Duration::from_millis(access.io_timeout_ms)
}

fn refuse_busy(mut stream: UnixStream, access: &AccessConfig, why: String) {
    let _ = stream.set_nonblocking(false);
    let _ = stream.set_write_timeout(Some(io_timeout(access)));
    let reply = Reply::rejected(RejectCode::Busy, why);
    let _ = write_response(&mut stream, &reply.header, reply.text.as_bytes());
}

fn connection<const N: usize>(mut stream: UnixStream, served: &Served<N>, peer: Peer) {
    let ctx = &served.ctx;
    let timeout = io_timeout(&ctx.access);
    if stream.set_nonblocking(false).is_err()
        || stream.set_read_timeout(Some(timeout)).is_err()
        || stream.set_write_timeout(Some(timeout)).is_err()
    {
        return;
    }
    // Resolved once per connection (getgrouplist: the groups as of the connect).
    let class = served.read_only.class_of(peer);
    if let ClientClass::ReadOnly { group } = &class {
        tracing::info!(
            uid = peer.uid,
            pid = peer.pid,
            group = %group,
            "socket: read-only client connected"
        );
    }
    let mut idle = Duration::ZERO;
    loop {
        let (header, points) = match read_request(&mut stream, ctx.max_points) {
            Ok(r) => r,
            Err(FrameError::Closed) => return,
            Err(FrameError::Io(e))
                if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut) =>
            {
                idle += timeout;
                if idle >= Duration::from_millis(ctx.access.idle_timeout_ms)
                    || ctx.shared.loop_done.load(Ordering::Acquire)
                {
                    return;
                }
                continue;
            }
            Err(e) => {
                // The stream is out of step after a bad frame: answer (best effort), close.
                let code = match e {
                    FrameError::TooManyPoints { .. } => RejectCode::TooManyPoints,
                    _ => RejectCode::Malformed,
                };
                tracing::info!(uid = peer.uid, pid = peer.pid, "socket: bad frame: {e}");
                let reply = Reply::rejected(code, format!("{e} (connection closed)"));
                let _ = write_response(&mut stream, &reply.header, reply.text.as_bytes());
                return;
            }
        };
        idle = Duration::ZERO;
        let written = if header.kind == SOCKET_STATUS_KIND {
            answer_status(&mut stream, ctx, header.protocol)
        } else {
            let reply = dispatch(ctx, peer, &class, header, points);
            write_response(&mut stream, &reply.header, reply.text.as_bytes())
        };
        if written.is_err() {
            return;
        }
    }
}

fn answer_status<const N: usize>(
    stream: &mut UnixStream,
    ctx: &SocketContext<N>,
    protocol: u32,
) -> std::io::Result<()> {
    if protocol != PROTOCOL_VERSION {
        let reply = Reply::rejected(
            RejectCode::Malformed,
            format!(
                "request speaks armd protocol version {protocol}, this daemon speaks {PROTOCOL_VERSION}"
            ),
        );
        return write_response(stream, &reply.header, reply.text.as_bytes());
    }
    let status = ctx.shared.published.read();
    write_response(
        stream,
        &ControlResponseHeader::accepted(status.trajectory.id),
        status_bytes(&status),
    )
}

/// The client of a socket request: the name it declares, the ids the kernel reports.
fn verified_client(header: &ControlRequestHeader, peer: Peer) -> ClientIdentity {
    ClientIdentity {
        name: header.client.name,
        uid: peer.uid,
        gid: peer.gid,
        pid: peer.pid.max(0) as u32,
        transport: ClientTransport::Socket as u8,
        reserved: [0; 3],
    }
}

fn dispatch<const N: usize>(
    ctx: &SocketContext<N>,
    peer: Peer,
    class: &ClientClass,
    header: ControlRequestHeader,
    points: Vec<armd_core::wire::ControlPoint>,
) -> Reply {
    let kind = match check_request(&header) {
        Ok(k) => k,
        Err(reply) => return reply,
    };
    let client = verified_client(&header, peer);
    let answer = |reply: Reply| {
        ctx.log.note(&client, kind, &reply);
        reply
    };
    if let ClientClass::ReadOnly { group } = class {
        if !read_only_may(kind) {
            return answer(read_only_refusal(kind, peer.uid, group));
        }
    }
    if let Some(command) = SafetyCommand::of(kind) {
        return answer(issue_safety(&ctx.sender, &ctx.shared, command));
    }
    let (reply_to, answered) = mpsc::sync_channel(1);
    let request = SocketRequest {
        header,
        points,
        answer: reply_to,
        client,
    };
    match ctx.control.try_send(request) {
        Ok(()) => {}
        Err(TrySendError::Full(_)) => {
            return answer(Reply::rejected(
                RejectCode::Busy,
                "the control server has too many socket requests waiting; try again",
            ))
        }
        Err(TrySendError::Disconnected(_)) => {
            return answer(Reply::rejected(RejectCode::Busy, "the daemon is stopping"))
        }
    }
    // The control server answers every request it takes, and notes it with its client (at
    // the latest "the daemon is stopping" when it shuts down); dropped unanswered, the daemon
    // is stopping.
    answered
        .recv()
        .unwrap_or_else(|_| Reply::rejected(RejectCode::Busy, "the daemon is stopping"))
}
