//! The safety server: hold, cancel and resume on `armd/<instance>/safety`, a request-response
//! service of their own.
//!
//! Everything on this path is reserved for the three safety commands, so that none of them
//! ever waits behind a validation or for capacity other requests took: its own thread (which
//! only forwards commands), its own iceoryx2 node, service, client and node limits
//! (`[control] safety_max_clients`, `safety_max_nodes`), and command-ring slots that other
//! commands may not use ([`crate::commands::CommandSender`]). It answers once the loop has
//! taken the command (within a cycle while a plant answers; see `issue_safety`). A hold or
//! cancel supersedes the submissions not yet handed to the loop (the control server answers
//! them `superseded`).

use std::sync::atomic::Ordering;
use std::sync::Arc;
use std::time::Duration;

use armd_core::trajectory::RejectCode;
use armd_ipc::node::{self, NodeRole};
use armd_ipc::services::{create_request_server, service_name, ServiceKind, ServiceLimits};

use armd_core::wire::RequestKind;

use crate::commands::CommandSender;
use crate::server::client_log::{declared, ClientLog};
use crate::server::reply::{check_request, issue_safety, respond, Reply, SafetyCommand};
use crate::server::{spawn_thread, ServerError};
use crate::shared::Shared;

/// How often the server looks for requests while idle (iceoryx2 request-response has no
/// wake-up of its own): a safety command waits at most this long (plus a scheduler wake-up)
/// before it is forwarded. 1 ms costs ~1.5 % of a core when idle (docs/runtime.md).
const POLL: Duration = Duration::from_millis(1);

pub struct SafetyContext<const N: usize> {
    pub instance: String,
    pub sender: CommandSender<N>,
    pub shared: Arc<Shared>,
    pub limits: ServiceLimits,
    pub housekeeping_cpu: i32,
    /// Where answered commands are noted with their (declared) client.
    pub(crate) log: Arc<ClientLog>,
}

/// Open the service and start the thread; it ends once the loop is done.
pub fn spawn<const N: usize>(
    setup: SafetyContext<N>,
) -> Result<std::thread::JoinHandle<()>, ServerError> {
    spawn_thread("armd-safety", move || {
        if let Err(e) = run(setup) {
            tracing::error!("safety server stopped: {e}");
        }
    })
}

fn run<const N: usize>(setup: SafetyContext<N>) -> Result<(), ServerError> {
    if let Err(e) = armd_ipc::rt::pin_current_thread(setup.housekeeping_cpu) {
        tracing::debug!("safety server not pinned: {e}");
    }
    let node = node::for_role(NodeRole::Safety, &setup.instance)?;
    let server = create_request_server(&node, &setup.instance, ServiceKind::Safety, setup.limits)?;
    let name = service_name(&setup.instance, ServiceKind::Safety);
    tracing::info!(
        service = %name,
        max_clients = setup.limits.max_ports,
        max_nodes = setup.limits.max_nodes,
        "safety server ready (hold, cancel, resume)"
    );
    while !setup.shared.loop_done.load(Ordering::Acquire) {
        let mut busy = false;
        loop {
            match server.receive() {
                Ok(Some(active)) => {
                    busy = true;
                    let h = *active.user_header();
                    let reply = match check_request(&h).map(|k| (k, SafetyCommand::of(k))) {
                        Err(reply) => reply,
                        Ok((_, Some(command))) => {
                            issue_safety(&setup.sender, &setup.shared, command)
                        }
                        Ok((kind, None)) => Reply::rejected(
                            RejectCode::Malformed,
                            format!(
                                "{name} takes hold, cancel and resume only; send {} to {}",
                                kind.name(),
                                service_name(&setup.instance, ServiceKind::Control)
                            ),
                        ),
                    };
                    respond(&active, &reply);
                    if let Some(kind) = RequestKind::from_u32(h.kind) {
                        setup.log.note(&declared(&h.client), kind, &reply);
                    }
                }
                Ok(None) => break,
                Err(e) => {
                    tracing::warn!("safety: receiving a request: {e}");
                    break;
                }
            }
        }
        if !busy {
            std::thread::sleep(POLL);
        }
    }
    Ok(())
}
