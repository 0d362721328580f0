//! The plant link: `armd/<i>/state` (plant -> daemon, [`JointState`]) and `armd/<i>/command`
//! (daemon -> plant, [`TorqueCommand`]), each a publish-subscribe service with an event service
//! of the same name that wakes the peer. Both sides open every service with the same settings
//! ([`crate::services::STATE`], [`crate::services::COMMAND`], [`LINK_EVENT`]); whichever
//! comes first creates it.
//!
//! The services carry the robot's name and joint count as attributes besides the protocol,
//! so that a daemon and a plant for different robots cannot connect: whichever comes second
//! fails to open them, with [`LinkError::RobotMismatch`] naming both robots. Each side admits
//! one live process per instance (its node name, [`crate::node::live_node_pid`]) and each
//! service one publisher (a second plant or daemon that raced past the node check is refused
//! its publisher).
//!
//! This module opens the ports of each side ([`PlantPorts`], [`LoopPorts`]); what a side does
//! with them (the plant's waits, the loop's drains) lives with that side.

use armd_core::wire::{JointState, TorqueCommand, PROTOCOL_VERSION};
use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::{Publisher, PublisherCreateError};
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use iceoryx2::service::attribute::AttributeVerifier;
use iceoryx2::service::port_factory::{event, publish_subscribe};

use crate::iceoryx;
use crate::node::{self, NodeError, NodeRole};
use crate::services::{
    attribute, iceoryx_service_name, service_name, verifier, AttributeError, PubSubQos,
    ServiceKind, COMMAND, DOF_ATTRIBUTE_KEY, LINK_EVENT, PROTOCOL_ATTRIBUTE_KEY,
    ROBOT_ATTRIBUTE_KEY, STATE,
};

/// Why the plant link could not be set up, in words a user can act on.
#[derive(Debug, thiserror::Error)]
pub enum LinkError {
    #[error("another armd-plant is already running as instance {instance:?} (pid {pid})")]
    AnotherPlant { instance: String, pid: u32 },
    #[error("another armd is already running as instance {instance:?} (pid {pid})")]
    AnotherDaemon { instance: String, pid: u32 },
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
    #[error(transparent)]
    Node(#[from] NodeError),
    #[error(transparent)]
    Attribute(#[from] AttributeError),
    #[error("{instance:?} cannot name the service {service}")]
    BadName { instance: String, service: String },
    #[error("opening service {service}: {reason}")]
    Open { service: String, reason: String },
    #[error("creating the {port} of {service}: {reason}")]
    Port {
        service: String,
        port: &'static str,
        reason: String,
    },
}

/// The robot one end of the plant link works with, and how errors name that end.
#[derive(Clone, Copy, Debug)]
pub struct LinkRobot<'a> {
    pub instance: &'a str,
    pub name: &'a str,
    pub dof: usize,
    /// How the error names this side: "this armd controls" / "this armd-plant simulates".
    pub this: &'static str,
}

/// The requirement of the plant-link services: the protocol, the robot's name and joint count.
pub fn link_verifier(robot: &LinkRobot) -> Result<AttributeVerifier, AttributeError> {
    verifier(&[
        (PROTOCOL_ATTRIBUTE_KEY, &PROTOCOL_VERSION.to_string()),
        (ROBOT_ATTRIBUTE_KEY, robot.name),
        (DOF_ATTRIBUTE_KEY, &robot.dof.to_string()),
    ])
}

/// After a failed open of a plant-link service: when the service exists with another
/// protocol, robot or joint count, the error that says so (None: something else went wrong).
fn diagnose(name: &ServiceName, pattern: MessagingPattern, robot: &LinkRobot) -> Option<LinkError> {
    let details = iceoryx::Service::details(name, iceoryx::config().ok()?, pattern).ok()??;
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
) -> LinkError {
    diagnose(name, pattern, robot).unwrap_or_else(|| LinkError::Open {
        service: name.to_string(),
        reason: format!("{e:?}"),
    })
}

/// Everything needed to open one of the two link services.
struct LinkService<'a> {
    node: &'a Node<iceoryx::Service>,
    name: ServiceName,
    verifier: &'a AttributeVerifier,
    robot: &'a LinkRobot<'a>,
}

impl<'a> LinkService<'a> {
    fn new(
        node: &'a Node<iceoryx::Service>,
        kind: ServiceKind,
        verifier: &'a AttributeVerifier,
        robot: &'a LinkRobot<'a>,
    ) -> Result<Self, LinkError> {
        let name =
            iceoryx_service_name(robot.instance, kind).ok_or_else(|| LinkError::BadName {
                instance: robot.instance.into(),
                service: service_name(robot.instance, kind),
            })?;
        Ok(Self {
            node,
            name,
            verifier,
            robot,
        })
    }

    /// The pub/sub service carrying `T`, with `qos` (the same on both sides).
    fn pubsub<T: std::fmt::Debug + ZeroCopySend + Copy + 'static>(
        &self,
        qos: PubSubQos,
    ) -> Result<publish_subscribe::PortFactory<iceoryx::Service, T, ()>, LinkError> {
        self.node
            .service_builder(&self.name)
            .publish_subscribe::<T>()
            .max_publishers(qos.max_publishers)
            .max_subscribers(qos.max_subscribers)
            .max_nodes(qos.max_nodes)
            .subscriber_max_buffer_size(qos.subscriber_buffer)
            .history_size(qos.history)
            .enable_safe_overflow(true)
            .open_or_create_with_attributes(self.verifier)
            .map_err(|e| {
                open_error(
                    e,
                    &self.name,
                    MessagingPattern::PublishSubscribe,
                    self.robot,
                )
            })
    }

    /// The event service of the same name.
    fn event(&self) -> Result<event::PortFactory<iceoryx::Service>, LinkError> {
        self.node
            .service_builder(&self.name)
            .event()
            .max_notifiers(LINK_EVENT.max_notifiers)
            .max_listeners(LINK_EVENT.max_listeners)
            .max_nodes(LINK_EVENT.max_nodes)
            .open_or_create_with_attributes(self.verifier)
            .map_err(|e| open_error(e, &self.name, MessagingPattern::Event, self.robot))
    }

    fn port<E: std::fmt::Display>(&self, port: &'static str) -> impl Fn(E) -> LinkError + '_ {
        move |e| LinkError::Port {
            service: self.name.to_string(),
            port,
            reason: e.to_string(),
        }
    }

    /// A publisher that never blocks (DiscardData); `taken` is the error when the service's
    /// one publisher slot is in use.
    fn publisher<T: std::fmt::Debug + ZeroCopySend + Copy + 'static>(
        &self,
        service: &publish_subscribe::PortFactory<iceoryx::Service, T, ()>,
        taken: impl FnOnce(String) -> LinkError,
    ) -> Result<Publisher<iceoryx::Service, T, ()>, LinkError> {
        service
            .publisher_builder()
            .backpressure_strategy(BackpressureStrategy::DiscardData)
            .create()
            .map_err(|e| match e {
                PublisherCreateError::ExceedsMaxSupportedPublishers => taken(self.name.to_string()),
                e => self.port("publisher")(e),
            })
    }
}

/// The plant's ports: publish joint states (and wake the daemon), receive torque commands
/// (and be woken by the daemon). Fields are dropped in order: the ports before the node.
pub struct PlantPorts {
    pub state_publisher: Publisher<iceoryx::Service, JointState, ()>,
    pub state_notifier: Notifier<iceoryx::Service>,
    pub command_subscriber: Subscriber<iceoryx::Service, TorqueCommand, ()>,
    pub command_listener: Listener<iceoryx::Service>,
    pub node: Node<iceoryx::Service>,
}

impl PlantPorts {
    /// Open the plant's ends of instance `robot.instance`. Refuses when another plant of the
    /// instance is alive (its node name is taken) and, should two plants start at the same
    /// moment, when the state service already has its one publisher.
    pub fn open(robot: &LinkRobot) -> Result<Self, LinkError> {
        let instance = robot.instance;
        let name = NodeRole::Plant.node_name(instance);
        if let Some(pid) = node::live_node_pid(&name) {
            return Err(LinkError::AnotherPlant {
                instance: instance.into(),
                pid,
            });
        }
        let node = node::named(&name)?;
        let verifier = link_verifier(robot)?;
        let state = LinkService::new(&node, ServiceKind::State, &verifier, robot)?;
        let command = LinkService::new(&node, ServiceKind::Command, &verifier, robot)?;
        let state_service = state.pubsub::<JointState>(STATE)?;
        let state_publisher =
            state.publisher(&state_service, |service| LinkError::StatePublisherTaken {
                instance: instance.into(),
                service,
            })?;
        let state_notifier = state
            .event()?
            .notifier_builder()
            .create()
            .map_err(state.port("notifier"))?;
        let command_subscriber = command
            .pubsub::<TorqueCommand>(COMMAND)?
            .subscriber_builder()
            .create()
            .map_err(command.port("subscriber"))?;
        let command_listener = command
            .event()?
            .listener_builder()
            .create()
            .map_err(command.port("listener"))?;
        Ok(Self {
            state_publisher,
            state_notifier,
            command_subscriber,
            command_listener,
            node,
        })
    }
}

/// The daemon loop's ports: receive joint states (and be woken by the plant), publish torque
/// commands (and wake the plant). Created on the loop thread (iceoryx2 ports are not `Send`).
pub struct LoopPorts {
    pub command_publisher: Publisher<iceoryx::Service, TorqueCommand, ()>,
    pub command_notifier: Notifier<iceoryx::Service>,
    pub state_subscriber: Subscriber<iceoryx::Service, JointState, ()>,
    pub state_listener: Listener<iceoryx::Service>,
    pub node: Node<iceoryx::Service>,
}

impl LoopPorts {
    /// Open the daemon's ends of instance `robot.instance` for robot `robot.name`. Refuses
    /// to be a second daemon of the instance.
    pub fn open(robot: &LinkRobot) -> Result<Self, LinkError> {
        let instance = robot.instance;
        let name = NodeRole::Loop.node_name(instance);
        if let Some(pid) = node::live_node_pid(&name) {
            return Err(LinkError::AnotherDaemon {
                instance: instance.into(),
                pid,
            });
        }
        let node = node::named(&name)?;
        let verifier = link_verifier(robot)?;
        let state = LinkService::new(&node, ServiceKind::State, &verifier, robot)?;
        let command = LinkService::new(&node, ServiceKind::Command, &verifier, robot)?;
        let state_subscriber = state
            .pubsub::<JointState>(STATE)?
            .subscriber_builder()
            .create()
            .map_err(state.port("subscriber"))?;
        let state_listener = state
            .event()?
            .listener_builder()
            .create()
            .map_err(state.port("listener"))?;
        let command_service = command.pubsub::<TorqueCommand>(COMMAND)?;
        let command_publisher = command.publisher(&command_service, |service| {
            LinkError::CommandPublisherTaken {
                instance: instance.into(),
                service,
            }
        })?;
        let command_notifier = command
            .event()?
            .notifier_builder()
            .create()
            .map_err(command.port("notifier"))?;
        Ok(Self {
            command_publisher,
            command_notifier,
            state_subscriber,
            state_listener,
            node,
        })
    }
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
        let first = PlantPorts::open(&robot(&instance, "puma560", 6)).unwrap();
        let second = PlantPorts::open(&robot(&instance, "puma560", 6));
        let err = second
            .err()
            .expect("a second publisher was admitted")
            .to_string();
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
        PlantPorts::open(&robot(&instance, "puma560", 6)).unwrap();
    }

    #[test]
    fn a_plant_for_another_robot_is_refused_naming_both() {
        let instance = format!("link-robot-{}", std::process::id());
        let _puma = PlantPorts::open(&robot(&instance, "puma560", 6)).unwrap();
        let err = PlantPorts::open(&robot(&instance, "elbow2", 2))
            .err()
            .unwrap();
        assert_eq!(
            err.to_string(),
            format!(
                "instance \"{instance}\" is running robot \"puma560\" (6 joints) but this \
                 armd-plant simulates \"elbow2\" (2 joints): start armd and armd-plant with \
                 the same --robot"
            )
        );
    }

    #[test]
    fn a_second_daemon_cannot_publish_commands() {
        let instance = format!("link-daemon-{}", std::process::id());
        let r = LinkRobot {
            this: "this armd controls",
            ..robot(&instance, "elbow2", 2)
        };
        let _first = LoopPorts::open(&r).unwrap();
        let err = LoopPorts::open(&r).err().unwrap();
        assert!(
            matches!(err, LinkError::CommandPublisherTaken { .. }),
            "{err}"
        );
    }
}
