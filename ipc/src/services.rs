//! The services of an armd instance, each defined once: its name, payload type, QoS and the
//! protocol attribute; and the opening helpers of the side that creates each one (the daemon
//! for status, control and safety; the plant link in [`crate::link`]; clients in
//! [`crate::client`]).
//!
//! | service | pattern | payload | created by | QoS |
//! |---|---|---|---|---|
//! | `armd/<i>/state` | pub/sub + event | [`JointState`](armd_core::wire::JointState) | plant or daemon, whichever comes first | [`STATE`] |
//! | `armd/<i>/command` | pub/sub + event | [`TorqueCommand`](armd_core::wire::TorqueCommand) | plant or daemon | [`COMMAND`] |
//! | `armd/<i>/status` | pub/sub | [`Status`] | daemon | [`STATUS`], limits from `[control]` |
//! | `armd/<i>/control` | request-response | [`ControlPoint`] slices / bytes | daemon | [`REQUEST`], limits from `[control]` |
//! | `armd/<i>/safety` | request-response | same as control | daemon | [`REQUEST`], limits from `[control]` |
//!
//! Every service is created and opened with the attribute `armd.protocol =`
//! [`PROTOCOL_VERSION`](armd_core::wire::PROTOCOL_VERSION) ([`protocol_verifier`]); the plant
//! link adds the robot's name and joint count ([`crate::link`]).

use armd_core::wire::{
    ControlPoint, ControlRequestHeader, ControlResponseHeader, Status, PROTOCOL_VERSION,
};
use iceoryx2::prelude::*;

use crate::iceoryx;
use iceoryx2::service::attribute::{AttributeKey, AttributeValue, AttributeVerifier};
use iceoryx2::service::port_factory::{publish_subscribe, request_response};

/// The services of one armd instance.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ServiceKind {
    /// Plant -> daemon: `JointState` (publish-subscribe, plus an event service of the same
    /// name that wakes the daemon).
    State,
    /// Daemon -> plant: `TorqueCommand` (publish-subscribe, plus an event service of the same
    /// name that wakes the plant).
    Command,
    /// Daemon -> clients: [`Status`] at about 50 Hz (publish-subscribe).
    Status,
    /// Clients <-> daemon: request-response (trajectories, switch, recording, config; also
    /// hold, cancel and resume for older clients).
    Control,
    /// Clients <-> daemon: request-response for hold, cancel and resume only. Its own service,
    /// server thread, client and node limits and ring slots, so that a safety command never
    /// waits behind a validation or for capacity taken by other requests (docs/protocol.md).
    Safety,
}

impl ServiceKind {
    /// Every service of an instance.
    pub const ALL: [ServiceKind; 5] = [
        ServiceKind::State,
        ServiceKind::Command,
        ServiceKind::Status,
        ServiceKind::Control,
        ServiceKind::Safety,
    ];

    pub fn suffix(self) -> &'static str {
        match self {
            ServiceKind::State => "state",
            ServiceKind::Command => "command",
            ServiceKind::Status => "status",
            ServiceKind::Control => "control",
            ServiceKind::Safety => "safety",
        }
    }

    /// The iceoryx2 messaging pattern of the service's main port (the plant link's event
    /// services share their pub/sub service's name).
    pub fn pattern(self) -> MessagingPattern {
        match self {
            ServiceKind::Control | ServiceKind::Safety => MessagingPattern::RequestResponse,
            _ => MessagingPattern::PublishSubscribe,
        }
    }
}

/// `armd/<instance>/<kind>`.
pub fn service_name(instance: &str, kind: ServiceKind) -> String {
    format!("armd/{instance}/{}", kind.suffix())
}

/// `armd/<instance>/<kind>` as an iceoryx2 service name (`None`: the instance cannot name a
/// service; configurations are checked for that at start, see
/// [`crate::node::instance_problem`]).
pub fn iceoryx_service_name(instance: &str, kind: ServiceKind) -> Option<ServiceName> {
    ServiceName::new(&service_name(instance, kind)).ok()
}

/// iceoryx2 service attribute every armd service is created and opened with; its value is
/// [`PROTOCOL_VERSION`] in decimal.
pub const PROTOCOL_ATTRIBUTE_KEY: &str = "armd.protocol";

/// iceoryx2 service attributes of the plant-link services (state, command and their events):
/// the robot's registry name and its joint count in decimal. A daemon and a plant for
/// different robots cannot open each other's services.
pub const ROBOT_ATTRIBUTE_KEY: &str = "armd.robot";
pub const DOF_ATTRIBUTE_KEY: &str = "armd.dof";

/// Settings of a publish-subscribe service, the same on every side that creates it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PubSubQos {
    pub max_publishers: usize,
    pub max_subscribers: usize,
    /// Processes (iceoryx2 nodes) that may have the service open at once.
    pub max_nodes: usize,
    /// Samples a subscriber buffers; with safe overflow the oldest is overwritten, so a
    /// publisher never blocks on a slow reader.
    pub subscriber_buffer: usize,
    /// Samples a new subscriber receives on connecting.
    pub history: usize,
}

/// Subscribers per plant-link service (the peer, plus monitoring tools).
const LINK_MAX_SUBSCRIBERS: usize = 8;

/// `armd/<i>/state`: one publisher (the plant). A second plant cannot attach (its publisher is
/// refused) even if it raced past the plant's live-node check; a restarted plant attaches
/// because iceoryx2 removes a dead node's ports when the next node is created. Node limit:
/// every publisher and subscriber slot, plus two so that a process whose port creation fails
/// still gets a clear error from its port, not from the node limit.
pub const STATE: PubSubQos = PubSubQos {
    max_publishers: 1,
    max_subscribers: LINK_MAX_SUBSCRIBERS,
    max_nodes: 1 + LINK_MAX_SUBSCRIBERS + 2,
    subscriber_buffer: 4,
    history: 0,
};

/// `armd/<i>/command`: one publisher (the daemon), as the state service.
pub const COMMAND: PubSubQos = STATE;

/// `armd/<i>/status`: the daemon publishes (two publishers leave room for a restart's
/// overlap), a new subscriber gets the latest status at once. The subscriber and node limits
/// here are the defaults of the daemon's `[control] status_max_subscribers` and
/// `status_max_nodes`, which set them ([`ServiceLimits`]).
pub const STATUS: PubSubQos = PubSubQos {
    max_publishers: 2,
    max_subscribers: 16,
    max_nodes: 20,
    subscriber_buffer: 4,
    history: 1,
};

/// Settings of the event services of the plant link (one per pub/sub service, same name).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct EventQos {
    pub max_notifiers: usize,
    pub max_listeners: usize,
    pub max_nodes: usize,
}

/// The plant link's event services: a few notifiers and listeners; every one may be its own
/// process.
pub const LINK_EVENT: EventQos = EventQos {
    max_notifiers: 4,
    max_listeners: 4,
    max_nodes: 8,
};

/// Settings of the request-response services (control and safety).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RequestQos {
    /// One server: the daemon.
    pub max_servers: usize,
    /// Requests one client may have in flight.
    pub max_active_requests_per_client: usize,
    /// Responses buffered per request.
    pub max_response_buffer_size: usize,
    /// Response bytes a server port preallocates; longer answers (the GetConfig JSON) grow
    /// its segment (power-of-two strategy).
    pub initial_response_bytes: usize,
    /// Request points a client port preallocates; larger requests grow its segment.
    pub initial_request_points: usize,
}

/// `armd/<i>/control` and `armd/<i>/safety`. Client and node limits come from `[control]`
/// ([`ServiceLimits`]).
pub const REQUEST: RequestQos = RequestQos {
    max_servers: 1,
    max_active_requests_per_client: 2,
    max_response_buffer_size: 2,
    initial_response_bytes: 4096,
    initial_request_points: 1024,
};

/// The configurable capacity of a service the daemon creates: ports (subscribers of the
/// status, clients of control and safety) and processes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ServiceLimits {
    pub max_ports: usize,
    pub max_nodes: usize,
}

/// An attribute iceoryx2 does not accept (a key or value too long or with characters it
/// refuses).
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("service attribute {key} = {value:?} is not accepted by iceoryx2")]
pub struct AttributeError {
    pub key: String,
    pub value: String,
}

/// The requirement every armd service is created and opened with: this build's protocol.
pub fn protocol_verifier() -> Result<AttributeVerifier, AttributeError> {
    verifier(&[(PROTOCOL_ATTRIBUTE_KEY, &PROTOCOL_VERSION.to_string())])
}

/// A verifier requiring every `(key, value)`.
pub(crate) fn verifier(pairs: &[(&str, &str)]) -> Result<AttributeVerifier, AttributeError> {
    let mut v = AttributeVerifier::new();
    for (k, value) in pairs {
        let refused = || AttributeError {
            key: (*k).to_owned(),
            value: (*value).to_owned(),
        };
        let key = AttributeKey::try_from(*k).map_err(|_| refused())?;
        let val = AttributeValue::try_from(*value).map_err(|_| refused())?;
        v = v.require(&key, &val).map_err(|_| refused())?;
    }
    Ok(v)
}

/// The value of attribute `key` of an existing service, if it has one.
pub(crate) fn attribute(
    set: &iceoryx2::service::attribute::AttributeSet,
    key: &str,
) -> Option<String> {
    let k = AttributeKey::try_from(key).ok()?;
    set.key_value(&k, 0).map(|v| v.to_string())
}

/// Why the daemon could not create one of its client-facing services.
#[derive(Debug, thiserror::Error)]
pub enum CreateError {
    #[error(transparent)]
    Attribute(#[from] AttributeError),
    #[error("{instance:?} cannot name the service {service}")]
    BadName { instance: String, service: String },
    #[error(
        "opening service {service}: it still exists with smaller limits than [control] asks for, held open by clients of a previous armd{hint}; stop them (or keep the previous [control] limits) and start again"
    )]
    SmallerLimits { service: String, hint: &'static str },
    #[error("opening service {service} (is another armd running as this instance?): {reason}")]
    Open { service: String, reason: String },
    #[error("creating the {port} of {service}: {reason}")]
    Port {
        service: String,
        port: &'static str,
        reason: String,
    },
}

fn name_of(instance: &str, kind: ServiceKind) -> Result<ServiceName, CreateError> {
    iceoryx_service_name(instance, kind).ok_or_else(|| CreateError::BadName {
        instance: instance.to_owned(),
        service: service_name(instance, kind),
    })
}

/// The status service's factory.
pub type StatusService = publish_subscribe::PortFactory<iceoryx::Service, Status, ()>;

/// The daemon's status publisher on `armd/<instance>/status` (the service is created with
/// [`STATUS`] and `limits`, or opened if it exists). Never blocks: DiscardData.
pub fn create_status_publisher(
    node: &Node<iceoryx::Service>,
    instance: &str,
    limits: ServiceLimits,
) -> Result<iceoryx2::port::publisher::Publisher<iceoryx::Service, Status, ()>, CreateError> {
    use iceoryx2::service::builder::publish_subscribe::PublishSubscribeOpenError as O;
    use iceoryx2::service::builder::publish_subscribe::PublishSubscribeOpenOrCreateError as E;
    let name = name_of(instance, ServiceKind::Status)?;
    let service: StatusService = node
        .service_builder(&name)
        .publish_subscribe::<Status>()
        .max_publishers(STATUS.max_publishers)
        .max_subscribers(limits.max_ports)
        .max_nodes(limits.max_nodes)
        .history_size(STATUS.history)
        .subscriber_max_buffer_size(STATUS.subscriber_buffer)
        .enable_safe_overflow(true)
        .open_or_create_with_attributes(&protocol_verifier()?)
        .map_err(|e| match e {
            E::PublishSubscribeOpenError(
                O::DoesNotSupportRequestedAmountOfSubscribers
                | O::DoesNotSupportRequestedAmountOfNodes
                | O::DoesNotSupportRequestedAmountOfPublishers,
            ) => CreateError::SmallerLimits {
                service: name.to_string(),
                hint: " (`armctl status --watch`?)",
            },
            e => CreateError::Open {
                service: name.to_string(),
                reason: e.to_string(),
            },
        })?;
    service
        .publisher_builder()
        .backpressure_strategy(BackpressureStrategy::DiscardData)
        .create()
        .map_err(|e| CreateError::Port {
            service: name.to_string(),
            port: "status publisher",
            reason: e.to_string(),
        })
}

/// The factory of a request-response service (control or safety).
pub type RequestService = request_response::PortFactory<
    iceoryx::Service,
    [ControlPoint],
    ControlRequestHeader,
    [u8],
    ControlResponseHeader,
>;

/// The server port of a request-response service.
pub type RequestServer = iceoryx2::port::server::Server<
    iceoryx::Service,
    [ControlPoint],
    ControlRequestHeader,
    [u8],
    ControlResponseHeader,
>;

/// The daemon's server port on `armd/<instance>/control` or `.../safety` (the service is
/// created with [`REQUEST`] and `limits`, or opened if it exists).
pub fn create_request_server(
    node: &Node<iceoryx::Service>,
    instance: &str,
    kind: ServiceKind,
    limits: ServiceLimits,
) -> Result<RequestServer, CreateError> {
    use iceoryx2::service::builder::request_response::RequestResponseOpenError as O;
    use iceoryx2::service::builder::request_response::RequestResponseOpenOrCreateError as E;
    let name = name_of(instance, kind)?;
    let service: RequestService = node
        .service_builder(&name)
        .request_response::<[ControlPoint], [u8]>()
        .request_user_header::<ControlRequestHeader>()
        .response_user_header::<ControlResponseHeader>()
        .max_servers(REQUEST.max_servers)
        .max_clients(limits.max_ports)
        .max_nodes(limits.max_nodes)
        .max_active_requests_per_client(REQUEST.max_active_requests_per_client)
        .max_response_buffer_size(REQUEST.max_response_buffer_size)
        .open_or_create_with_attributes(&protocol_verifier()?)
        .map_err(|e| match e {
            E::RequestResponseOpenError(
                O::DoesNotSupportRequestedAmountOfClients
                | O::DoesNotSupportRequestedAmountOfNodes
                | O::DoesNotSupportRequestedAmountOfServers,
            ) => CreateError::SmallerLimits {
                service: name.to_string(),
                hint: "",
            },
            e => CreateError::Open {
                service: name.to_string(),
                reason: e.to_string(),
            },
        })?;
    service
        .server_builder()
        .initial_max_slice_len(REQUEST.initial_response_bytes)
        .allocation_strategy(AllocationStrategy::PowerOfTwo)
        .create()
        .map_err(|e| CreateError::Port {
            service: name.to_string(),
            port: "server port",
            reason: e.to_string(),
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_follow_the_design() {
        assert_eq!(service_name("arm0", ServiceKind::State), "armd/arm0/state");
        assert_eq!(service_name("x", ServiceKind::Command), "armd/x/command");
        assert_eq!(service_name("x", ServiceKind::Status), "armd/x/status");
        assert_eq!(service_name("x", ServiceKind::Control), "armd/x/control");
        assert_eq!(service_name("x", ServiceKind::Safety), "armd/x/safety");
    }

    #[test]
    fn the_protocol_verifier_requires_this_builds_version() {
        let v = protocol_verifier().unwrap();
        let key = AttributeKey::try_from(PROTOCOL_ATTRIBUTE_KEY).unwrap();
        assert_eq!(
            v.required_attributes()
                .key_value(&key, 0)
                .map(|v| v.to_string()),
            Some(PROTOCOL_VERSION.to_string())
        );
    }
}
