//! The plant's iceoryx2 ports: publish `JointState` (+ wake the daemon), receive
//! `TorqueCommand` (+ be woken by the daemon). Also what both ends of the plant link share:
//! the service settings, the attributes naming the robot, and the one-process-per-role check
//! (`live_node_pid`), used by the daemon as well.

use std::time::Duration;

use anyhow::{Context, Result};
use armd_core::wire::{
    self, JointState, ServiceKind, TorqueCommand, DOF_ATTRIBUTE_KEY, PROTOCOL_ATTRIBUTE_KEY,
    PROTOCOL_VERSION, ROBOT_ATTRIBUTE_KEY,
};
use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::{Publisher, PublisherCreateError};
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use iceoryx2::service::attribute::{AttributeKey, AttributeSet, AttributeValue, AttributeVerifier};

/// Why the plant link could not be set up, in words a user can act on.
#[derive(Debug, thiserror::Error)]
pub enum LinkError {
    #[error("another armd-plant is already running as instance {instance:?} (pid {pid})")]
    AnotherPlant { instance: String, pid: u32 },
    #[error(
        "instance {instance:?} already has a plant publishing joint states on {service} \
         (the state service admits one publisher): another armd-plant is running"
    )]
    StatePublisherTaken { instance: String, service: String },
    #[error(
        "instance {instance:?} already has a daemon publishing torque commands on {service} \
         (the command service admits one publisher): another armd is running"
    )]
    CommandPublisherTaken { instance: String, service: String },
    #[error(
        "instance {instance:?} is running robot {theirs:?} ({their_dof} joints) but {this} \
         {ours:?} ({our_dof} joints): start armd and armd-plant with the same --robot"
    )]
    RobotMismatch {
        instance: String,
        theirs: String,
        their_dof: String,
        /// "this armd controls" / "this armd-plant simulates".
        this: &'static str,
        ours: String,
        our_dof: usize,
    },
    #[error(
        "instance {instance:?} speaks armd protocol version {theirs}, this build speaks \
         {PROTOCOL_VERSION}: run armd and armd-plant from the same build"
    )]
    ProtocolMismatch { instance: String, theirs: String },
}

/// The robot one end of the plant link works with. The state and command services (and their
/// events) carry its name and joint count as attributes, so that a daemon and a plant for
/// different robots cannot connect: whichever comes second fails to open the services, with
/// [`LinkError::RobotMismatch`] naming both robots.
#[derive(Clone, Copy, Debug)]
pub struct LinkRobot<'a> {
    pub instance: &'a str,
    pub name: &'a str,
    pub dof: usize,
    /// How the error names this side: "this armd controls" / "this armd-plant simulates".
    pub this: &'static str,
}

fn key(k: &str) -> Result<AttributeKey> {
    AttributeKey::try_from(k).map_err(|e| anyhow::anyhow!("attribute key {k:?}: {e:?}"))
}

fn value(v: &str) -> Result<AttributeValue> {
    AttributeValue::try_from(v).map_err(|e| anyhow::anyhow!("attribute value {v:?}: {e:?}"))
}

/// The attribute requirement every armd service is created and opened with.
pub fn protocol_verifier() -> Result<AttributeVerifier> {
    let version = PROTOCOL_VERSION.to_string();
    AttributeVerifier::new()
        .require(&key(PROTOCOL_ATTRIBUTE_KEY)?, &value(&version)?)
        .map_err(|e| anyhow::anyhow!("attribute: {e:?}"))
}

/// The requirement of the plant-link services: the protocol, the robot's name and joint count.
pub fn link_verifier(robot: &LinkRobot) -> Result<AttributeVerifier> {
    let dof = robot.dof.to_string();
    let attribute = |e| anyhow::anyhow!("attribute: {e:?}");
    protocol_verifier()?
        .require(&key(ROBOT_ATTRIBUTE_KEY)?, &value(robot.name)?)
        .map_err(attribute)?
        .require(&key(DOF_ATTRIBUTE_KEY)?, &value(&dof)?)
        .map_err(attribute)
}

/// The pid of a live process (other than this one) holding an iceoryx2 node named `name`.
/// Two daemons commanding one robot, or two plants publishing its state, would fight: each
/// refuses to start while its node name is taken.
pub fn live_node_pid(name: &str) -> Option<u32> {
    use iceoryx2::node::NodeView;
    let mut found = None;
    let _ = Node::<ipc::Service>::list(Config::global_config(), |state| {
        if let NodeState::Alive(view) = &state {
            if let Some(d) = view.details() {
                if d.name().as_str() == name && d.process_id().value() as u32 != std::process::id()
                {
                    found = Some(d.process_id().value() as u32);
                    return CallbackProgression::Stop;
                }
            }
        }
        CallbackProgression::Continue
    });
    found
}

/// Name of the plant's iceoryx2 node on `instance` (one live plant per instance).
pub fn plant_node_name(instance: &str) -> String {
    format!("armd-plant-{instance}")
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
    /// Open the plant's ends of instance `robot.instance`. Refuses when another plant of the
    /// instance is alive (its node name is taken) and, should two plants start at the same
    /// moment, when the state service already has its one publisher.
    pub fn open(robot: &LinkRobot) -> Result<Self> {
        let instance = robot.instance;
        let name = plant_node_name(instance);
        if let Some(pid) = live_node_pid(&name) {
            return Err(LinkError::AnotherPlant {
                instance: instance.into(),
                pid,
            }
            .into());
        }
        let node_name =
            NodeName::new(&name).map_err(|e| anyhow::anyhow!("node name {name:?}: {e:?}"))?;
        // Our own SIGTERM/SIGINT handling (crate::signals) decides when to stop.
        let node = NodeBuilder::new()
            .name(&node_name)
            .signal_handling_mode(SignalHandlingMode::Disabled)
            .create::<ipc::Service>()
            .context("creating the iceoryx2 node")?;
        let verifier = link_verifier(robot)?;
        let state_name = service_name(instance, ServiceKind::State)?;
        let command_name = service_name(instance, ServiceKind::Command)?;

        let state = open_state_service(&node, &state_name, &verifier, robot)?;
        let state_pub = state
            .publisher_builder()
            .backpressure_strategy(BackpressureStrategy::DiscardData)
            .create()
            .map_err(|e| match e {
                PublisherCreateError::ExceedsMaxSupportedPublishers => {
                    anyhow::Error::new(LinkError::StatePublisherTaken {
                        instance: instance.into(),
                        service: state_name.to_string(),
                    })
                }
                e => anyhow::anyhow!("creating the state publisher: {e}"),
            })?;
        let state_event = open_event(&node, &state_name, &verifier, robot)?;
        let state_notifier = state_event
            .notifier_builder()
            .create()
            .context("creating the state notifier")?;

        let command = open_command_service(&node, &command_name, &verifier, robot)?;
        let command_sub = command
            .subscriber_builder()
            .create()
            .context("creating the command subscriber")?;
        let command_event = open_event(&node, &command_name, &verifier, robot)?;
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

/// `armd/<instance>/<kind>` as an iceoryx2 service name.
pub fn service_name(instance: &str, kind: ServiceKind) -> Result<ServiceName> {
    let name = wire::service_name(instance, kind);
    ServiceName::new(&name).map_err(|e| anyhow::anyhow!("service name {name:?}: {e:?}"))
}

fn attribute(set: &AttributeSet, k: &str) -> Option<String> {
    let k = AttributeKey::try_from(k).ok()?;
    set.key_value(&k, 0).map(|v| v.to_string())
}

/// After a failed open of a plant-link service: when the service exists with another
/// protocol, robot or joint count, the error that says so (None: something else went wrong).
fn diagnose(name: &ServiceName, pattern: MessagingPattern, robot: &LinkRobot) -> Option<LinkError> {
    let details = ipc::Service::details(name, Config::global_config(), pattern).ok()??;
    let set = details.static_details.attributes();
    let protocol = attribute(set, PROTOCOL_ATTRIBUTE_KEY).unwrap_or_else(|| "?".into());
    if protocol != PROTOCOL_VERSION.to_string() {
        return Some(LinkError::ProtocolMismatch {
            instance: robot.instance.into(),
            theirs: protocol,
        });
    }
    let theirs = attribute(set, ROBOT_ATTRIBUTE_KEY).unwrap_or_else(|| "?".into());
    let their_dof = attribute(set, DOF_ATTRIBUTE_KEY).unwrap_or_else(|| "?".into());
    if theirs != robot.name || their_dof != robot.dof.to_string() {
        return Some(LinkError::RobotMismatch {
            instance: robot.instance.into(),
            theirs,
            their_dof,
            this: robot.this,
            ours: robot.name.into(),
            our_dof: robot.dof,
        });
    }
    None
}

fn open_error<E: std::fmt::Debug>(
    e: E,
    name: &ServiceName,
    pattern: MessagingPattern,
    robot: &LinkRobot,
) -> anyhow::Error {
    match diagnose(name, pattern, robot) {
        Some(clear) => clear.into(),
        None => anyhow::anyhow!("opening service {name}: {e:?}"),
    }
}

/// The state service. Plant and daemon open it with identical settings (whoever comes first
/// creates it, with the attributes of `verifier`); see docs/runtime.md.
pub fn open_state_service(
    node: &Node<ipc::Service>,
    name: &ServiceName,
    verifier: &AttributeVerifier,
    robot: &LinkRobot,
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
        .map_err(|e| open_error(e, name, MessagingPattern::PublishSubscribe, robot))
}

/// The command service (same settings on both sides).
pub fn open_command_service(
    node: &Node<ipc::Service>,
    name: &ServiceName,
    verifier: &AttributeVerifier,
    robot: &LinkRobot,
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
        .map_err(|e| open_error(e, name, MessagingPattern::PublishSubscribe, robot))
}

/// The event service of the same name as a plant-link pub/sub service.
pub fn open_event(
    node: &Node<ipc::Service>,
    name: &ServiceName,
    verifier: &AttributeVerifier,
    robot: &LinkRobot,
) -> Result<iceoryx2::service::port_factory::event::PortFactory<ipc::Service>> {
    node.service_builder(name)
        .event()
        .max_notifiers(wire::services::EVENT_MAX_PORTS)
        .max_listeners(wire::services::EVENT_MAX_PORTS)
        .max_nodes(wire::services::EVENT_MAX_NODES)
        .open_or_create_with_attributes(verifier)
        .map_err(|e| open_error(e, name, MessagingPattern::Event, robot))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn robot<'a>(instance: &'a str, name: &'a str, dof: usize) -> LinkRobot<'a> {
        LinkRobot {
            instance,
            name,
            dof,
            this: "this armd-plant simulates",
        }
    }

    #[test]
    fn regression_second_plant_cannot_attach_to_the_state_service_even_past_the_node_check() {
        // Both links in this process: the live-node check skips its own pid, as a second
        // plant starting at the same moment as the first would slip past it.
        let instance = format!("link-race-{}", std::process::id());
        let first = PlantLink::open(&robot(&instance, "puma560", 6)).unwrap();
        let second = PlantLink::open(&robot(&instance, "puma560", 6));
        let err = format!(
            "{:#}",
            second.err().expect("a second publisher was admitted")
        );
        assert_eq!(
            err,
            format!(
                "instance \"{instance}\" already has a plant publishing joint states on \
                 armd/{instance}/state (the state service admits one publisher): another \
                 armd-plant is running"
            )
        );
        drop(first);
        // Gone: the next plant attaches.
        PlantLink::open(&robot(&instance, "puma560", 6)).unwrap();
    }

    #[test]
    fn a_plant_for_another_robot_is_refused_naming_both() {
        let instance = format!("link-robot-{}", std::process::id());
        let _puma = PlantLink::open(&robot(&instance, "puma560", 6)).unwrap();
        let err = PlantLink::open(&robot(&instance, "elbow2", 2))
            .err()
            .unwrap();
        assert_eq!(
            format!("{err:#}"),
            format!(
                "instance \"{instance}\" is running robot \"puma560\" (6 joints) but this \
                 armd-plant simulates \"elbow2\" (2 joints): start armd and armd-plant with \
                 the same --robot"
            )
        );
    }
}
