//! The client side of the daemon's services: a node, opening the status, control and safety
//! services (as defined in [`crate::services`]) and a port on each, with every failure turned
//! into a [`ConnectError`] that says in one line what is wrong and what to do.
//!
//! No iceoryx2 type or variant name, and no `Debug` dump, reaches a user: each iceoryx2 error
//! is matched here and described in our own words (a full service is `busy`, naming the limit
//! and the daemon-config key that sets it; a permission problem names the path, its owner and
//! the user armctl runs as).

use std::os::unix::fs::{MetadataExt, PermissionsExt};

use armd_core::wire::{ControlPoint, ControlRequestHeader, ControlResponseHeader};
use armd_core::wire::{Status, PROTOCOL_VERSION};
use iceoryx2::port::client::Client;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use iceoryx2::service::attribute::AttributeVerifier;
use iceoryx2::service::messaging_pattern::MessagingPattern;

use crate::iceoryx;
use crate::services::{iceoryx_service_name, service_name, ServiceKind, REQUEST};

/// The client port of a request-response service (control or safety).
pub type RequestClient =
    Client<iceoryx::Service, [ControlPoint], ControlRequestHeader, [u8], ControlResponseHeader>;

/// Why a service of an armd instance could not be opened.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum ConnectError {
    #[error(
        "no armd instance {instance:?} is running (service {service} does not exist){}",
        iceoryx::root::service_root_hint().unwrap_or_default()
    )]
    NoDaemon { instance: String, service: String },
    #[error("{}", busy_text(instance, service, slots, *limit, key))]
    Busy {
        instance: String,
        service: String,
        /// What is full: "client slots", "subscriber slots", "process (node) slots".
        slots: &'static str,
        limit: Option<usize>,
        /// The `[control]` key of the daemon's config that sets the limit.
        key: &'static str,
    },
    #[error(
        "armd instance {instance:?} speaks another protocol version than this armctl ({PROTOCOL_VERSION}): use the armctl built with that armd"
    )]
    ProtocolMismatch { instance: String },
    /// One line: what is not accessible, to whom, and what to do.
    #[error("{0}")]
    PermissionDenied(String),
    #[error("{instance:?} is not a valid armd instance name (letters, digits, '-', '_', '.')")]
    BadInstance { instance: String },
    #[error("cannot open {service} of armd instance {instance:?}: {why}")]
    Failed {
        instance: String,
        service: String,
        why: &'static str,
    },
    #[error("cannot use iceoryx2 here: {0}")]
    NoNode(&'static str),
    /// armd's iceoryx2 root directory cannot be used (one line from [`iceoryx::RootError`]).
    #[error("{0}")]
    Root(String),
}

impl From<iceoryx::RootError> for ConnectError {
    fn from(e: iceoryx::RootError) -> Self {
        if let iceoryx::RootError::PermissionDenied { .. } = e {
            return ConnectError::PermissionDenied(e.to_string());
        }
        ConnectError::Root(e.to_string())
    }
}

fn busy_text(
    instance: &str,
    service: &str,
    slots: &str,
    limit: Option<usize>,
    key: &str,
) -> String {
    let all = limit.map_or_else(|| "all its".to_string(), |n| format!("all {n}"));
    format!(
        "armd instance {instance:?} is busy: {service} has {all} {slots} in use (the limit is `{key}` in the [control] section of the daemon's config); try again later"
    )
}

impl ConnectError {
    /// armctl's exit code for this failure (docs/protocol.md).
    pub fn exit_code(&self) -> u8 {
        match self {
            ConnectError::NoDaemon { .. } => 2,
            ConnectError::Busy { .. } => 6,
            _ => 1,
        }
    }

    /// The `code` of armctl's JSON output.
    pub fn code_name(&self) -> &'static str {
        match self {
            ConnectError::NoDaemon { .. } => "no_daemon",
            ConnectError::Busy { .. } => "busy",
            ConnectError::ProtocolMismatch { .. } => "protocol_mismatch",
            ConnectError::PermissionDenied(_) => "permission_denied",
            _ => "error",
        }
    }
}

/// The `[control]` keys that set a service's port and node limits.
fn limit_keys(kind: ServiceKind) -> (&'static str, &'static str) {
    match kind {
        ServiceKind::Safety => ("safety_max_clients", "safety_max_nodes"),
        ServiceKind::Status => ("status_max_subscribers", "status_max_nodes"),
        _ => ("max_clients", "max_nodes"),
    }
}

/// A node for a client process (signals are left to the process).
pub fn client_node() -> Result<Node<iceoryx::Service>, ConnectError> {
    crate::node::anonymous().map_err(|e| {
            use iceoryx2::node::NodeCreationFailure as F;
            let e = match e {
                crate::node::NodeError::Root(root) => return (*root).into(),
                crate::node::NodeError::Create { reason, .. } => reason,
                crate::node::NodeError::BadName { .. } => F::InternalError,
            };
            // iceoryx2 reports a directory it may not write as an internal error: look first.
            if let Some(problem) = permission_problem() {
                return ConnectError::PermissionDenied(problem);
            }
            ConnectError::NoNode(match e {
                F::InsufficientPermissions => {
                    "permission denied creating a node (run armctl as the user armd runs as)"
                }
                F::SystemCorrupted => {
                    "its node registry was removed while in use (another process cleaned armd's iceoryx2 root); try again"
                }
                _ => "creating a node failed (is armd's iceoryx2 root writable?)",
            })
        })
}

/// Why this process may not use the iceoryx2 directories of the daemon, if it may not.
pub fn permission_problem() -> Option<String> {
    let config = iceoryx::config().ok()?;
    let root = config.global.root_path().as_str().to_string();
    let dirs = [
        root.clone(),
        config.global.node_dir().as_str().to_string(),
        config.global.service_dir().as_str().to_string(),
        "/dev/shm".to_string(),
    ];
    for dir in dirs {
        let Ok(c) = std::ffi::CString::new(dir.clone()) else {
            continue;
        };
        // SAFETY: access(2) reads a NUL-terminated path; no memory is written.
        let ok = unsafe { libc::access(c.as_ptr(), libc::R_OK | libc::W_OK | libc::X_OK) } == 0;
        if ok || std::io::Error::last_os_error().raw_os_error() != Some(libc::EACCES) {
            continue;
        }
        let (owner, mode) = std::fs::metadata(&dir)
            .map(|m| (user_name(m.uid()), m.permissions().mode() & 0o7777))
            .unwrap_or_else(|_| ("another user".into(), 0));
        // SAFETY: geteuid has no preconditions.
        let me = user_name(unsafe { libc::geteuid() });
        return Some(format!(
            "permission denied: iceoryx2's directory {dir} (owner {owner}, mode {mode:o}) is not writable by user {me}; run armctl as the user armd runs as ({owner}, e.g. `sudo armctl ...`)"
        ));
    }
    None
}

fn user_name(uid: u32) -> String {
    iceoryx::root::bare_user_name(uid)
}

/// `armd/<instance>/<kind>` as an iceoryx2 service name.
fn iceoryx_name(instance: &str, kind: ServiceKind) -> Result<ServiceName, ConnectError> {
    iceoryx_service_name(instance, kind).ok_or_else(|| ConnectError::BadInstance {
        instance: instance.into(),
    })
}

/// Requires the service to speak this build's protocol version.
fn protocol_verifier() -> Result<AttributeVerifier, ConnectError> {
    crate::services::protocol_verifier()
        .map_err(|_| ConnectError::NoNode("the protocol attribute is not representable"))
}

/// The node limit of an existing service (for the `busy` message), if it can be read.
fn node_limit(name: &ServiceName, pattern: MessagingPattern) -> Option<usize> {
    let details = <iceoryx::Service as iceoryx2::service::Service>::details(
        name,
        iceoryx::config().ok()?,
        pattern,
    )
    .ok()??;
    let s = &details.static_details;
    match pattern {
        MessagingPattern::RequestResponse => Some(s.request_response().max_nodes()),
        MessagingPattern::PublishSubscribe => Some(s.publish_subscribe().max_nodes()),
        _ => None,
    }
}

struct Names {
    instance: String,
    service: String,
    kind: ServiceKind,
}

impl Names {
    fn new(instance: &str, kind: ServiceKind) -> Self {
        Self {
            instance: instance.into(),
            service: service_name(instance, kind),
            kind,
        }
    }

    fn failed(&self, why: &'static str) -> ConnectError {
        ConnectError::Failed {
            instance: self.instance.clone(),
            service: self.service.clone(),
            why,
        }
    }

    fn busy(&self, ports: bool, limit: Option<usize>) -> ConnectError {
        let (port_key, node_key) = limit_keys(self.kind);
        let (slots, key) = match (ports, self.kind) {
            (false, _) => ("process (node) slots", node_key),
            (true, ServiceKind::Status) => ("subscriber slots", port_key),
            (true, _) => ("client slots", port_key),
        };
        ConnectError::Busy {
            instance: self.instance.clone(),
            service: self.service.clone(),
            slots,
            limit,
            key,
        }
    }

    fn no_daemon(&self) -> ConnectError {
        ConnectError::NoDaemon {
            instance: self.instance.clone(),
            service: self.service.clone(),
        }
    }

    fn permission(&self) -> ConnectError {
        ConnectError::PermissionDenied(permission_problem().unwrap_or_else(|| {
            format!(
                "permission denied opening {} (its shared memory belongs to the user armd runs as); run armctl as that user, e.g. `sudo armctl ...`",
                self.service
            )
        }))
    }
}

/// Why opening one of the daemon's services failed: iceoryx2's two open-error types
/// (request-response and publish-subscribe) in one, so that both are described by
/// [`Names::open_failed`].
enum OpenFailure {
    DoesNotExist,
    IncompatibleAttributes,
    ExceedsMaxNumberOfNodes,
    InsufficientPermissions,
    IsMarkedForDestruction,
    HangsInCreation,
    IncompatibleTypes,
    VersionMismatch,
    ServiceInCorruptedState,
    Other,
}

impl From<iceoryx2::service::builder::request_response::RequestResponseOpenError> for OpenFailure {
    fn from(e: iceoryx2::service::builder::request_response::RequestResponseOpenError) -> Self {
        use iceoryx2::service::builder::request_response::RequestResponseOpenError as E;
        match e {
            E::DoesNotExist => OpenFailure::DoesNotExist,
            E::IncompatibleAttributes => OpenFailure::IncompatibleAttributes,
            E::ExceedsMaxNumberOfNodes => OpenFailure::ExceedsMaxNumberOfNodes,
            E::InsufficientPermissions => OpenFailure::InsufficientPermissions,
            E::IsMarkedForDestruction => OpenFailure::IsMarkedForDestruction,
            E::HangsInCreation => OpenFailure::HangsInCreation,
            E::IncompatibleRequestOrResponseType | E::IncompatibleMessagingPattern => {
                OpenFailure::IncompatibleTypes
            }
            E::VersionMismatch => OpenFailure::VersionMismatch,
            E::ServiceInCorruptedState => OpenFailure::ServiceInCorruptedState,
            _ => OpenFailure::Other,
        }
    }
}

impl From<iceoryx2::service::builder::publish_subscribe::PublishSubscribeOpenError>
    for OpenFailure
{
    fn from(e: iceoryx2::service::builder::publish_subscribe::PublishSubscribeOpenError) -> Self {
        use iceoryx2::service::builder::publish_subscribe::PublishSubscribeOpenError as E;
        match e {
            E::DoesNotExist => OpenFailure::DoesNotExist,
            E::IncompatibleAttributes => OpenFailure::IncompatibleAttributes,
            E::ExceedsMaxNumberOfNodes => OpenFailure::ExceedsMaxNumberOfNodes,
            E::InsufficientPermissions => OpenFailure::InsufficientPermissions,
            E::IsMarkedForDestruction => OpenFailure::IsMarkedForDestruction,
            E::HangsInCreation => OpenFailure::HangsInCreation,
            E::IncompatibleTypes | E::IncompatibleMessagingPattern => {
                OpenFailure::IncompatibleTypes
            }
            E::VersionMismatch => OpenFailure::VersionMismatch,
            E::ServiceInCorruptedState => OpenFailure::ServiceInCorruptedState,
            _ => OpenFailure::Other,
        }
    }
}

impl Names {
    /// The error for a failed open of this service.
    fn open_failed(&self, e: OpenFailure, name: &ServiceName) -> ConnectError {
        match e {
            OpenFailure::DoesNotExist => self.no_daemon(),
            OpenFailure::IncompatibleAttributes => ConnectError::ProtocolMismatch {
                instance: self.instance.clone(),
            },
            OpenFailure::ExceedsMaxNumberOfNodes => {
                self.busy(false, node_limit(name, self.kind.pattern()))
            }
            OpenFailure::InsufficientPermissions => self.permission(),
            OpenFailure::IsMarkedForDestruction => self.failed("the daemon is shutting down"),
            OpenFailure::HangsInCreation => {
                self.failed("the service is still being created; try again")
            }
            OpenFailure::IncompatibleTypes => self.failed(
                "it carries other types than this armctl expects (another armd version?)",
            ),
            OpenFailure::VersionMismatch => {
                self.failed("armd was built with another iceoryx2 version")
            }
            OpenFailure::ServiceInCorruptedState => self.failed(
                "its shared-memory files are damaged (stop armd and remove its files under /dev/shm and /tmp/iceoryx2)",
            ),
            OpenFailure::Other => self.failed(
                "the service exists but does not accept this armctl (another armd build?)",
            ),
        }
    }
}

/// Open request-response service `kind` (control or safety) of `instance` and create a
/// client port on it.
pub fn open_request_client(
    node: &Node<iceoryx::Service>,
    instance: &str,
    kind: ServiceKind,
) -> Result<RequestClient, ConnectError> {
    use iceoryx2::service::port_factory::client::ClientCreateError as C;
    let names = Names::new(instance, kind);
    let name = iceoryx_name(instance, kind)?;
    let service = node
        .service_builder(&name)
        .request_response::<[ControlPoint], [u8]>()
        .request_user_header::<ControlRequestHeader>()
        .response_user_header::<ControlResponseHeader>()
        .open_with_attributes(&protocol_verifier()?)
        .map_err(|e| names.open_failed(e.into(), &name))?;
    let max_clients = service.static_config().max_clients();
    service
        .client_builder()
        .initial_max_slice_len(REQUEST.initial_request_points)
        .allocation_strategy(AllocationStrategy::PowerOfTwo)
        .create()
        .map_err(|e| match e {
            C::ExceedsMaxSupportedClients => names.busy(true, Some(max_clients)),
            C::UnableToCreateDataSegment => {
                names.failed("no shared memory for the request buffer (is /dev/shm full?)")
            }
            _ => names.failed("creating a client port failed"),
        })
}

/// Open the status service of `instance` and subscribe to it.
pub fn open_status_subscriber(
    node: &Node<iceoryx::Service>,
    instance: &str,
) -> Result<Subscriber<iceoryx::Service, Status, ()>, ConnectError> {
    use iceoryx2::port::subscriber::SubscriberCreateError as C;
    let names = Names::new(instance, ServiceKind::Status);
    let name = iceoryx_name(instance, ServiceKind::Status)?;
    let service = node
        .service_builder(&name)
        .publish_subscribe::<Status>()
        .open_with_attributes(&protocol_verifier()?)
        .map_err(|e| names.open_failed(e.into(), &name))?;
    let max_subscribers = service.static_config().max_subscribers();
    service.subscriber_builder().create().map_err(|e| match e {
        C::ExceedsMaxSupportedSubscribers => names.busy(true, Some(max_subscribers)),
        _ => names.failed("creating a subscriber failed"),
    })
}

/// Whether `instance` serves `kind` (no port is created, so no capacity is taken).
pub fn service_exists(instance: &str, kind: ServiceKind) -> Result<bool, ConnectError> {
    let name = iceoryx_name(instance, kind)?;
    <iceoryx::Service as iceoryx2::service::Service>::does_exist(
        &name,
        iceoryx::config()?,
        kind.pattern(),
    )
    .map_err(|_| {
        permission_problem().map_or_else(
            || Names::new(instance, kind).failed("its registry entry cannot be read"),
            ConnectError::PermissionDenied,
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn busy_names_the_limit_and_its_key() {
        let n = Names::new("arm0", ServiceKind::Status);
        assert_eq!(
            n.busy(true, Some(16)).to_string(),
            "armd instance \"arm0\" is busy: armd/arm0/status has all 16 subscriber slots in use (the limit is `status_max_subscribers` in the [control] section of the daemon's config); try again later"
        );
        let n = Names::new("arm0", ServiceKind::Control);
        assert_eq!(
            n.busy(false, None).to_string(),
            "armd instance \"arm0\" is busy: armd/arm0/control has all its process (node) slots in use (the limit is `max_nodes` in the [control] section of the daemon's config); try again later"
        );
        assert_eq!(n.busy(true, Some(3)).exit_code(), 6);
        let n = Names::new("arm0", ServiceKind::Safety);
        assert!(n
            .busy(true, Some(8))
            .to_string()
            .contains("all 8 client slots in use (the limit is `safety_max_clients`"));
    }
}
