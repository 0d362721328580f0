//! The daemon's side of the plant connection: receive `JointState`, publish `TorqueCommand`,
//! wake each other through iceoryx2 events. Created on the loop thread (ipc ports are not
//! `Send`) before the loop starts; nothing here allocates in steady state.

use std::time::Duration;

use anyhow::{Context, Result};
use armd_core::wire::{JointState, ServiceKind, TorqueCommand};
use armd_plant::link::{
    link_verifier, open_command_service, open_event, open_state_service, LinkError,
};
/// The live-node check lives with the plant link (the plant refuses a second plant the same
/// way); re-exported for the daemon's start-up.
pub use armd_plant::link::{live_node_pid, service_name, LinkRobot};
use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::{Publisher, PublisherCreateError};
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;

/// What one drain of the state subscriber found.
#[derive(Clone, Copy, Debug, Default)]
pub struct Drain {
    pub newest: Option<JointState>,
    /// Samples received (more than one: the plant ran ahead and older ones were skipped).
    pub count: u32,
    /// The session of a sample of this drain that came from another plant session than
    /// `newest`: two plants publish on the instance (`ControlLoop::note_mixed_drain`).
    pub other_session: Option<u64>,
}

pub struct DaemonLink {
    command_pub: Publisher<ipc::Service, TorqueCommand, ()>,
    command_notifier: Notifier<ipc::Service>,
    state_sub: Subscriber<ipc::Service, JointState, ()>,
    state_listener: Listener<ipc::Service>,
    node: Node<ipc::Service>,
}

pub fn node(name: &str) -> Result<Node<ipc::Service>> {
    let node_name =
        NodeName::new(name).map_err(|e| anyhow::anyhow!("node name {name:?}: {e:?}"))?;
    NodeBuilder::new()
        .name(&node_name)
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<ipc::Service>()
        .context("creating the iceoryx2 node")
}

/// Fast mode spins this long for the plant's answer before blocking on its event.
const FAST_SPIN_NS: u64 = 200_000;

impl DaemonLink {
    /// Open the daemon's ends of instance `robot.instance` for robot `robot.name`.
    pub fn open(robot: &LinkRobot) -> Result<Self> {
        let instance = robot.instance;
        let name = format!("armd-{instance}-loop");
        // Two daemons commanding one robot would fight: refuse to be the second.
        if let Some(pid) = live_node_pid(&name) {
            anyhow::bail!("another armd is already running as instance {instance:?} (pid {pid})");
        }
        let node = node(&name)?;
        let verifier = link_verifier(robot)?;
        let state_name = service_name(instance, ServiceKind::State)?;
        let command_name = service_name(instance, ServiceKind::Command)?;
        let state = open_state_service(&node, &state_name, &verifier, robot)?;
        let state_sub = state
            .subscriber_builder()
            .create()
            .context("creating the state subscriber")?;
        let state_event = open_event(&node, &state_name, &verifier, robot)?;
        let state_listener = state_event
            .listener_builder()
            .create()
            .context("creating the state listener")?;
        let command = open_command_service(&node, &command_name, &verifier, robot)?;
        let command_pub = command
            .publisher_builder()
            .backpressure_strategy(BackpressureStrategy::DiscardData)
            .create()
            .map_err(|e| match e {
                PublisherCreateError::ExceedsMaxSupportedPublishers => {
                    anyhow::Error::new(LinkError::CommandPublisherTaken {
                        instance: instance.into(),
                        service: command_name.to_string(),
                    })
                }
                e => anyhow::anyhow!("creating the command publisher: {e}"),
            })?;
        let command_event = open_event(&node, &command_name, &verifier, robot)?;
        let command_notifier = command_event
            .notifier_builder()
            .create()
            .context("creating the command notifier")?;
        Ok(Self {
            command_pub,
            command_notifier,
            state_sub,
            state_listener,
            node,
        })
    }

    /// Everything received since the last drain; keeps the newest. Receive errors count as
    /// nothing received (the cycle then runs on stale data and says so).
    pub fn drain(&self) -> Drain {
        // Consume pending wake-ups *before* receiving: the plant publishes a sample and then
        // notifies, so every wake-up consumed here belongs to a sample the receive below sees.
        // (Consuming after receiving loses the wake-up of a sample published in between, and
        // fast mode then sleeps until its timeout.)
        let _ = self.state_listener.try_wait(|_| {});
        let mut d = Drain::default();
        while let Ok(Some(sample)) = self.state_sub.receive() {
            let s = *sample.payload();
            if let Some(n) = d.newest.filter(|n| n.session != s.session) {
                d.other_session = Some(n.session);
            }
            d.newest = Some(s);
            d.count += 1;
        }
        d
    }

    /// Fast mode: wait up to `timeout` for the sample answering command `seq` (older samples,
    /// e.g. published by a plant on its own clock, are skipped). Returns the newest sample seen
    /// if the answer does not come.
    pub fn wait_for_answer(
        &self,
        seq: Option<u64>,
        timeout: Duration,
        now_ns: impl Fn() -> u64,
    ) -> Drain {
        let start = now_ns();
        let deadline = start + timeout.as_nanos() as u64;
        let mut total = Drain::default();
        loop {
            let d = self.drain();
            if d.count > 0 {
                if let (Some(a), Some(b)) = (total.newest, d.newest) {
                    if a.session != b.session {
                        total.other_session = Some(a.session);
                    }
                }
                total.count += d.count;
                total.other_session = d.other_session.or(total.other_session);
                total.newest = d.newest;
                let answered = match (seq, d.newest) {
                    (None, Some(_)) => true,
                    (Some(k), Some(s)) => s.command_seq == k,
                    _ => false,
                };
                if answered {
                    return total;
                }
            }
            let now = now_ns();
            if now >= deadline {
                // No answer: report nothing fresh (a sample not answering our command is not
                // the state after our command).
                return Drain {
                    newest: None,
                    count: total.count,
                    other_session: total.other_session,
                };
            }
            if now - start < FAST_SPIN_NS {
                // Spin before blocking: the plant answers within tens of microseconds, and a
                // blocking wait adds a scheduler wake-up per simulated period (fast mode ran
                // at ~11x real time with blocking waits alone on an idle 2-core VM).
                if !self.state_sub.has_samples().unwrap_or(true) {
                    std::hint::spin_loop();
                }
                continue;
            }
            // SAFETY: the descriptor belongs to the listener, which outlives this call.
            let fd = unsafe { self.state_listener.file_descriptor().native_handle() };
            armd_plant::clock::wait_readable(fd, deadline - now);
        }
    }

    /// Publish a command and wake the plant. Never blocks (DiscardData, safe overflow).
    pub fn publish(&self, cmd: &TorqueCommand) -> bool {
        let Ok(sample) = self.command_pub.loan_uninit() else {
            return false;
        };
        let ok = sample.write_payload(*cmd).send().is_ok();
        let _ = self.command_notifier.notify();
        ok
    }

    pub fn node(&self) -> &Node<ipc::Service> {
        &self.node
    }
}
