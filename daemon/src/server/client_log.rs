//! Who commanded the arm (issue 17 §1.3): every answered commanding request, with its
//! client's identity, becomes the status's last command (`Status::last_command`, filled in by
//! the status thread from [`crate::shared::Shared::last_command`]), a `client_request` event
//! in the recording and a log line. Used by every server that answers commanding requests
//! (control, safety, the operators' socket); never by the loop thread (a lock, strings).

use std::sync::Arc;

use armd_core::record::event_kind;
use armd_core::wire::{ClientIdentity, ClientTransport, LastCommand, RequestKind};

use crate::recorder::RecorderHandle;
use crate::server::reply::Reply;
use crate::shared::Shared;

/// Longest answer text copied into a `client_request` event (a rejection can quote a long
/// path or a JSON document).
const EVENT_TEXT_BYTES: usize = 240;

/// Where answered commands are noted (cheap to clone).
#[derive(Clone)]
pub(crate) struct ClientLog {
    shared: Arc<Shared>,
    recorder: Option<RecorderHandle>,
}

impl ClientLog {
    pub(crate) fn new(shared: Arc<Shared>, recorder: Option<RecorderHandle>) -> Self {
        Self { shared, recorder }
    }

    /// Note the answer `reply` to `kind` from `client` (reads are not noted).
    pub(crate) fn note(&self, client: &ClientIdentity, kind: RequestKind, reply: &Reply) {
        if !kind.is_commanding() {
            return;
        }
        let status = self.shared.status.read();
        let accepted = reply.header.accepted == 1;
        {
            // A server thread that panicked holding the lock left a whole value behind.
            let mut last = self
                .shared
                .last_command
                .lock()
                .unwrap_or_else(|poisoned| poisoned.into_inner());
            *last = LastCommand {
                client: *client,
                kind: kind as u32,
                accepted: accepted as u32,
                code: reply.header.code,
                reserved: 0,
                count: last.count + 1,
                cycle: status.cycles,
                t_ns: status.t_ns,
            };
        }
        let who = client.describe();
        let detail = event_detail(&who, kind, reply);
        tracing::info!(
            request = kind.name(),
            client = %client.name(),
            uid = client.uid,
            pid = client.pid,
            transport = client.transport().name(),
            accepted,
            "{detail}"
        );
        if let Some(r) = &self.recorder {
            r.event(event_kind::CLIENT_REQUEST, detail);
        }
    }
}

/// `hold from armctl (uid 1000, pid 42, socket): accepted (holding)`, or `... rejected
/// (read_only): read-only client ...` (the text cut at [`EVENT_TEXT_BYTES`]).
pub(crate) fn event_detail(who: &str, kind: RequestKind, reply: &Reply) -> String {
    let mut text = reply.text.as_str();
    if text.len() > EVENT_TEXT_BYTES {
        let mut end = EVENT_TEXT_BYTES;
        while !text.is_char_boundary(end) {
            end -= 1;
        }
        text = &text[..end];
    }
    let cut = if text.len() < reply.text.len() {
        "..."
    } else {
        ""
    };
    if reply.header.accepted == 1 {
        format!("{} from {who}: accepted ({text}{cut})", kind.name())
    } else {
        let code = armd_core::trajectory::RejectCode::from_u16(reply.header.code as u16)
            .map_or("unknown", armd_core::trajectory::RejectCode::name);
        format!("{} from {who}: rejected ({code}): {text}{cut}", kind.name())
    }
}

/// The identity of an iceoryx2 request: as declared (only the service user can use that
/// transport), marked so.
pub(crate) fn declared(header_client: &ClientIdentity) -> ClientIdentity {
    ClientIdentity {
        transport: ClientTransport::Iceoryx as u8,
        reserved: [0; 3],
        ..*header_client
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use armd_core::trajectory::RejectCode;

    #[test]
    fn events_name_the_request_the_client_and_the_answer() {
        let mut c = ClientIdentity::new("armctl", 1001, 1001, 77);
        c.transport = ClientTransport::Socket as u8;
        assert_eq!(
            event_detail(
                &c.describe(),
                RequestKind::Hold,
                &Reply::accepted(3, "holding")
            ),
            "hold from armctl (uid 1001, pid 77, socket): accepted (holding)"
        );
        let long = "x".repeat(300);
        let d = event_detail(
            "a",
            RequestKind::SubmitTrajectory,
            &Reply::rejected(RejectCode::ReadOnly, long),
        );
        assert_eq!(
            d,
            format!(
                "submit_trajectory from a: rejected (read_only): {}...",
                "x".repeat(240)
            )
        );
    }

    #[test]
    fn commands_are_noted_in_the_status_slot_and_reads_are_not() {
        let shared = Arc::new(Shared::new());
        let log = ClientLog::new(shared.clone(), None);
        let c = declared(&ClientIdentity::new("tool", 5, 6, 7));
        log.note(&c, RequestKind::GetConfig, &Reply::accepted(0, "{}"));
        assert_eq!(shared.last_command.lock().unwrap().count, 0);
        log.note(
            &c,
            RequestKind::SwitchController,
            &Reply::rejected(RejectCode::UnknownController, "no"),
        );
        let last = *shared.last_command.lock().unwrap();
        assert_eq!(
            (last.kind, last.accepted, last.code, last.count),
            (
                RequestKind::SwitchController as u32,
                0,
                RejectCode::UnknownController as u32,
                1
            )
        );
        assert_eq!(last.client.transport(), ClientTransport::Iceoryx);
        assert_eq!(last.client.name(), "tool");
    }
}
