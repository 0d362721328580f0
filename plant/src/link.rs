//! The plant's iceoryx2 ports: publish `JointState` (+ wake the daemon), receive
//! `TorqueCommand` (+ be woken by the daemon).

use std::time::Duration;

use anyhow::{Context, Result};
use armd_core::wire::{
    self, JointState, ServiceKind, TorqueCommand, PROTOCOL_ATTRIBUTE_KEY, PROTOCOL_VERSION,
};
use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use iceoryx2::service::attribute::{AttributeKey, AttributeValue, AttributeVerifier};

/// The attribute requirement every armd service is created and opened with.
pub fn protocol_verifier() -> Result<AttributeVerifier> {
    let key = AttributeKey::try_from(PROTOCOL_ATTRIBUTE_KEY)
        .map_err(|e| anyhow::anyhow!("attribute key: {e:?}"))?;
    let version = PROTOCOL_VERSION.to_string();
    let value = AttributeValue::try_from(version.as_str())
        .map_err(|e| anyhow::anyhow!("attribute value: {e:?}"))?;
    AttributeVerifier::new()
        .require(&key, &value)
        .map_err(|e| anyhow::anyhow!("attribute: {e:?}"))
}

pub struct PlantLink {
    // Ports before the node: they are dropped first.
    state_pub: Publisher<ipc::Service, JointState, ()>,
    state_notifier: Notifier<ipc::Service>,
    command_sub: Subscriber<ipc::Service, TorqueCommand, ()>,
    command_listener: Listener<ipc::Service>,
    _node: Node<ipc::Service>,
}

impl PlantLink {
    pub fn open(instance: &str) -> Result<Self> {
        let node_name = NodeName::new(&format!("armd-plant-{instance}"))
            .map_err(|e| anyhow::anyhow!("node name: {e:?}"))?;
        // Our own SIGTERM/SIGINT handling (crate::signals) decides when to stop.
        let node = NodeBuilder::new()
            .name(&node_name)
            .signal_handling_mode(SignalHandlingMode::Disabled)
            .create::<ipc::Service>()
            .context("creating the iceoryx2 node")?;
        let verifier = protocol_verifier()?;
        let state_name = service_name(instance, ServiceKind::State)?;
        let command_name = service_name(instance, ServiceKind::Command)?;

        let state = open_state_service(&node, &state_name, &verifier)?;
        let state_pub = state
            .publisher_builder()
            .backpressure_strategy(BackpressureStrategy::DiscardData)
            .create()
            .context("creating the state publisher")?;
        let state_event = open_event(&node, &state_name, &verifier)?;
        let state_notifier = state_event
            .notifier_builder()
            .create()
            .context("creating the state notifier")?;

        let command = open_command_service(&node, &command_name, &verifier)?;
        let command_sub = command
            .subscriber_builder()
            .create()
            .context("creating the command subscriber")?;
        let command_event = open_event(&node, &command_name, &verifier)?;
        let command_listener = command_event
            .listener_builder()
            .create()
            .context("creating the command listener")?;
        Ok(Self {
            state_pub,
            state_notifier,
            command_sub,
            command_listener,
            _node: node,
        })
    }

    /// Publish a sample and wake the daemon. Never blocks: a full subscriber buffer overwrites
    /// its oldest sample.
    pub fn publish(&self, s: &JointState) -> Result<()> {
        let sample = self
            .state_pub
            .loan_uninit()
            .context("loaning a state sample")?;
        sample
            .write_payload(*s)
            .send()
            .context("sending a state sample")?;
        // A missing listener (no daemon yet) is not an error.
        let _ = self.state_notifier.notify();
        Ok(())
    }

    /// Wait up to `timeout` for a command event (consumed).
    pub fn wait_for_command(&self, timeout: Duration, spin: Duration) -> Result<()> {
        // Spin first when the daemon answers fast (fast mode): a blocking wait costs two
        // scheduler wake-ups per simulated period, which bounded fast mode at ~11x real time on
        // an idle 2-core VM. The spin is bounded, and the caller only asks for it when the
        // previous command came within the spin window.
        let spin_ns = spin.min(timeout).as_nanos() as u64;
        if spin_ns > 0 {
            let start = crate::clock::monotonic_ns();
            while crate::clock::monotonic_ns() - start < spin_ns {
                if self.command_sub.has_samples().unwrap_or(false) {
                    let _ = self.command_listener.try_wait(|_| {});
                    return Ok(());
                }
                std::hint::spin_loop();
            }
        }
        let rest = timeout.as_nanos() as u64 - spin_ns;
        // SAFETY: the descriptor belongs to the listener, which outlives this call.
        let fd = unsafe { self.command_listener.file_descriptor().native_handle() };
        if crate::clock::wait_readable(fd, rest) {
            self.command_listener
                .try_wait(|_| {})
                .context("consuming a command event")?;
        }
        Ok(())
    }

    /// The newest pending command, discarding older ones.
    pub fn newest_command(&self) -> Result<Option<TorqueCommand>> {
        let mut newest = None;
        while let Some(sample) = self.command_sub.receive().context("receiving a command")? {
            newest = Some(*sample.payload());
        }
        Ok(newest)
    }
}

fn service_name(instance: &str, kind: ServiceKind) -> Result<ServiceName> {
    let name = wire::service_name(instance, kind);
    ServiceName::new(&name).map_err(|e| anyhow::anyhow!("service name {name:?}: {e:?}"))
}

/// Settings of the state service. Plant and daemon open it with identical settings (whoever
/// comes first creates it); see docs/runtime.md.
pub fn open_state_service(
    node: &Node<ipc::Service>,
    name: &ServiceName,
    verifier: &AttributeVerifier,
) -> Result<
    iceoryx2::service::port_factory::publish_subscribe::PortFactory<ipc::Service, JointState, ()>,
> {
    node.service_builder(name)
        .publish_subscribe::<JointState>()
        .max_publishers(wire::services::STATE_MAX_PUBLISHERS)
        .max_subscribers(wire::services::MAX_SUBSCRIBERS)
        .max_nodes(wire::services::PEER_MAX_NODES)
        .subscriber_max_buffer_size(wire::services::SUBSCRIBER_BUFFER)
        .history_size(0)
        .enable_safe_overflow(true)
        .open_or_create_with_attributes(verifier)
        .with_context(|| {
            format!("opening service {name} (another armd protocol version or robot running?)")
        })
}

pub fn open_command_service(
    node: &Node<ipc::Service>,
    name: &ServiceName,
    verifier: &AttributeVerifier,
) -> Result<
    iceoryx2::service::port_factory::publish_subscribe::PortFactory<
        ipc::Service,
        TorqueCommand,
        (),
    >,
> {
    node.service_builder(name)
        .publish_subscribe::<TorqueCommand>()
        .max_publishers(wire::services::COMMAND_MAX_PUBLISHERS)
        .max_subscribers(wire::services::MAX_SUBSCRIBERS)
        .max_nodes(wire::services::PEER_MAX_NODES)
        .subscriber_max_buffer_size(wire::services::SUBSCRIBER_BUFFER)
        .history_size(0)
        .enable_safe_overflow(true)
        .open_or_create_with_attributes(verifier)
        .with_context(|| format!("opening service {name} (another armd protocol version running?)"))
}

pub fn open_event(
    node: &Node<ipc::Service>,
    name: &ServiceName,
    verifier: &AttributeVerifier,
) -> Result<iceoryx2::service::port_factory::event::PortFactory<ipc::Service>> {
    node.service_builder(name)
        .event()
        .max_notifiers(wire::services::EVENT_MAX_PORTS)
        .max_listeners(wire::services::EVENT_MAX_PORTS)
        .max_nodes(wire::services::EVENT_MAX_NODES)
        .open_or_create_with_attributes(verifier)
        .with_context(|| format!("opening event service {name}"))
}
