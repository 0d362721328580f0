//! What the two request-response servers (control and safety) share: the answer to a
//! request, checking a request's protocol and kind, and issuing a safety command so that
//! "accepted" means the loop has taken it.

use std::sync::Arc;
use std::time::{Duration, Instant};

use armd_core::trajectory::{RejectCode, TrajectoryError};
use armd_core::wire::{
    ClientIdentity, ControlPoint, ControlRequestHeader, ControlResponseHeader, DaemonState, Fault,
    Faults, RequestKind, PROTOCOL_VERSION,
};
use iceoryx2::active_request::ActiveRequest;

use crate::commands::{CommandSender, LoopCommand};
use crate::control_loop::wrench_guard::RELEASE_FRACTION;
use crate::server::client_log::{declared, ClientLog};
use crate::shared::Shared;

/// How long a hold, cancel or resume waits for the loop to take it before it is answered
/// (then as queued): the loop takes commands every cycle while it controls a plant.
const TAKE_WAIT: Duration = Duration::from_millis(100);

/// A request being answered (control or safety service).
pub(crate) type Active = ActiveRequest<
    armd_ipc::iceoryx::Service,
    [ControlPoint],
    ControlRequestHeader,
    [u8],
    ControlResponseHeader,
>;

/// A request that came over the operators' socket ([`crate::server::socket`]): its header,
/// its points (owned: the validation worker reads them, as it reads an iceoryx2 request's
/// shared memory), and where its one answer goes.
pub(crate) struct SocketRequest {
    pub(crate) header: ControlRequestHeader,
    pub(crate) points: Vec<ControlPoint>,
    pub(crate) answer: std::sync::mpsc::SyncSender<Reply>,
    /// The connection's client: its declared name, uid/gid/pid from `SO_PEERCRED`.
    pub(crate) client: ClientIdentity,
}

/// A request for the control server, from either transport: every request is handled by the
/// same code whichever way it came, and its answer noted with its client ([`ClientLog`]).
pub(crate) enum Incoming {
    Iceoryx(Active, Arc<ClientLog>),
    // Boxed: a header and an identity are far larger than an iceoryx2 request handle.
    Socket(Box<SocketRequest>, Arc<ClientLog>),
}

impl Incoming {
    pub(crate) fn header(&self) -> ControlRequestHeader {
        match self {
            Incoming::Iceoryx(a, _) => *a.user_header(),
            Incoming::Socket(r, _) => r.header,
        }
    }

    /// Who sent it: declared over iceoryx2, verified over the socket.
    pub(crate) fn client(&self) -> ClientIdentity {
        match self {
            Incoming::Iceoryx(a, _) => declared(&a.user_header().client),
            Incoming::Socket(r, _) => r.client,
        }
    }

    /// The request's points (their memory lives as long as `self`, and does not move when
    /// `self` does).
    pub(crate) fn points(&self) -> &[ControlPoint] {
        match self {
            Incoming::Iceoryx(a, _) => a.payload(),
            Incoming::Socket(r, _) => &r.points,
        }
    }

    /// Answer the request (see [`respond`]; a socket client that has gone is not an error),
    /// and note a commanding one with its client.
    pub(crate) fn respond(&self, reply: &Reply) {
        let log = match self {
            Incoming::Iceoryx(a, log) => {
                respond(a, reply);
                log
            }
            Incoming::Socket(r, log) => {
                if r.answer.try_send(reply.clone()).is_err() {
                    tracing::debug!("socket client gone before its answer");
                }
                log
            }
        };
        if let Some(kind) = RequestKind::from_u32(self.header().kind) {
            log.note(&self.client(), kind, reply);
        }
    }
}

/// An answer to one request.
#[derive(Clone, Debug)]
pub(crate) struct Reply {
    pub(crate) header: ControlResponseHeader,
    pub(crate) text: String,
}

impl Reply {
    pub(crate) fn accepted(id: u64, text: impl Into<String>) -> Self {
        Self {
            header: ControlResponseHeader::accepted(id),
            text: text.into(),
        }
    }

    pub(crate) fn rejected(code: RejectCode, text: impl Into<String>) -> Self {
        Self {
            header: ControlResponseHeader::rejected(code, None, None),
            text: text.into(),
        }
    }

    pub(crate) fn from_error(e: &TrajectoryError) -> Self {
        Self {
            header: ControlResponseHeader::from_error(e),
            text: e.to_string(),
        }
    }
}

/// Answer `active` (logged, not returned, on failure: the client then times out, and says
/// so).
pub(crate) fn respond(active: &Active, reply: &Reply) {
    let bytes = reply.text.as_bytes();
    let mut response = match active.loan_slice_uninit(bytes.len()) {
        Ok(r) => r,
        Err(e) => {
            tracing::warn!("could not answer a request (no memory for the answer): {e:?}");
            return;
        }
    };
    *response.user_header_mut() = reply.header;
    if let Err(e) = response.write_from_slice(bytes).send() {
        tracing::warn!("could not answer a request (the client is gone?): {e:?}");
    }
}

/// The rejection for a request that speaks another protocol version or kind, if any.
pub(crate) fn check_request(h: &ControlRequestHeader) -> Result<RequestKind, Reply> {
    if h.protocol != PROTOCOL_VERSION {
        return Err(Reply::rejected(
            RejectCode::Malformed,
            format!(
                "request speaks armd protocol version {}, this daemon speaks {PROTOCOL_VERSION}",
                h.protocol
            ),
        ));
    }
    RequestKind::from_u32(h.kind).ok_or_else(|| {
        Reply::rejected(
            RejectCode::Malformed,
            format!("unknown request kind {}", h.kind),
        )
    })
}

/// The three safety commands (hold, cancel, resume).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum SafetyCommand {
    Hold,
    Cancel,
    Resume,
}

impl SafetyCommand {
    /// The safety command a request asks for, if it asks for one.
    pub(crate) fn of(kind: RequestKind) -> Option<Self> {
        match kind {
            RequestKind::Hold => Some(SafetyCommand::Hold),
            RequestKind::Cancel => Some(SafetyCommand::Cancel),
            RequestKind::Resume => Some(SafetyCommand::Resume),
            _ => None,
        }
    }
}

/// Issue a hold, cancel or resume and wait (at most [`TAKE_WAIT`]) until the loop has taken it,
/// so that "accepted" means applied. Shared by the safety server and, for older clients, the
/// control server.
pub(crate) fn issue_safety<const N: usize>(
    sender: &CommandSender<N>,
    shared: &Shared,
    command: SafetyCommand,
) -> Reply {
    let is_resume = matches!(command, SafetyCommand::Resume);
    let (command, name, doing) = match command {
        SafetyCommand::Hold => (LoopCommand::Hold, "hold", "holding"),
        SafetyCommand::Cancel => (LoopCommand::Cancel, "cancel", "cancelling"),
        SafetyCommand::Resume => (LoopCommand::Resume, "resume", "resuming"),
    };
    let stamp = match sender.send(command) {
        Ok(stamp) => stamp,
        Err(_) => {
            tracing::warn!("{name}: the loop's command ring is full, safety slots included");
            return Reply::rejected(
                RejectCode::Busy,
                "the loop's command ring is full, its slots reserved for hold/cancel/resume included: the loop is not taking commands",
            );
        }
    };
    let deadline = Instant::now() + TAKE_WAIT;
    while sender.taken() < stamp && Instant::now() < deadline {
        std::thread::sleep(Duration::from_micros(100));
    }
    let mut status = shared.status.read();
    if sender.taken() >= stamp && is_resume {
        // The loop writes the status after the cycle that took the command: wait for one
        // written after this one, then see whether the compliant stop was released.
        let seen = status.cycles;
        while status.cycles <= seen && Instant::now() < deadline + TAKE_WAIT {
            std::thread::sleep(Duration::from_micros(100));
            status = shared.status.read();
        }
        if Faults(status.faults).contains(Fault::WrenchLimit) {
            tracing::info!(
                cycle = status.cycles,
                "resume: refused, the measured wrench is above the release level"
            );
            return Reply::rejected(
                RejectCode::FaultHold,
                format!(
                    "wrench_limit: the measured end-effector wrench is still above {:.0} % of \
                     [guard] wrench_max; the compliant stop stays (gravity compensation and \
                     damping); resume again once the load is below that",
                    100.0 * RELEASE_FRACTION
                ),
            );
        }
    }
    let id = status.trajectory.id;
    if sender.taken() >= stamp {
        tracing::info!(
            command = name,
            cycle = status.cycles,
            "{name}: taken by the loop"
        );
        Reply::accepted(id, doing)
    } else {
        let state = DaemonState::from_u8(status.state).map_or("unknown", DaemonState::name);
        tracing::info!(
            command = name,
            state,
            "{name}: queued, not yet taken by the loop"
        );
        Reply::accepted(
            id,
            format!("{doing}: queued; the loop has not taken it yet (state {state})"),
        )
    }
}
