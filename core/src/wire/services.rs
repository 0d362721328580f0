//! Service names and the protocol attribute.

/// The services of one armd instance.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ServiceKind {
    /// Plant -> daemon: [`super::JointState`] (publish-subscribe, plus an event service of the
    /// same name that wakes the daemon).
    State,
    /// Daemon -> plant: [`super::TorqueCommand`] (publish-subscribe, plus an event service of
    /// the same name that wakes the plant).
    Command,
    /// Daemon -> clients: [`super::Status`] at about 50 Hz (publish-subscribe).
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
    pub fn suffix(self) -> &'static str {
        match self {
            ServiceKind::State => "state",
            ServiceKind::Command => "command",
            ServiceKind::Status => "status",
            ServiceKind::Control => "control",
            ServiceKind::Safety => "safety",
        }
    }
}

/// `armd/<instance>/<kind>`.
pub fn service_name(instance: &str, kind: ServiceKind) -> String {
    format!("armd/{instance}/{}", kind.suffix())
}

/// Publishers allowed on the state service: one plant. A second plant cannot attach (its
/// publisher is refused) even if it raced past the plant's live-node check; a restarted plant
/// attaches because iceoryx2 removes a dead node's ports when the next node is created.
pub const STATE_MAX_PUBLISHERS: usize = 1;
/// Publishers allowed on the command service: one daemon (same reasoning as the state service).
pub const COMMAND_MAX_PUBLISHERS: usize = 1;
/// Subscribers per pub/sub service (peer, plus monitoring tools).
pub const MAX_SUBSCRIBERS: usize = 8;
/// Samples a subscriber buffers; with safe overflow the oldest is overwritten, so a publisher
/// never blocks on a slow reader.
pub const SUBSCRIBER_BUFFER: usize = 4;
/// Notifiers and listeners per event service.
pub const EVENT_MAX_PORTS: usize = 4;
/// Processes (iceoryx2 nodes) that may have the state or command pub/sub service open at
/// once: every publisher and subscriber slot, plus two so that a process whose port creation
/// fails still gets a clear error from its port, not from the node limit.
pub const PEER_MAX_NODES: usize = STATE_MAX_PUBLISHERS + MAX_SUBSCRIBERS + 2;
/// Processes that may have an event service open at once (every notifier and listener).
pub const EVENT_MAX_NODES: usize = 2 * EVENT_MAX_PORTS;

/// iceoryx2 service attribute every armd service is created and opened with; its value is
/// [`super::PROTOCOL_VERSION`] in decimal.
pub const PROTOCOL_ATTRIBUTE_KEY: &str = "armd.protocol";

/// iceoryx2 service attributes of the plant-link services (state, command and their events):
/// the robot's registry name and its joint count in decimal. A daemon and a plant for
/// different robots cannot open each other's services.
pub const ROBOT_ATTRIBUTE_KEY: &str = "armd.robot";
pub const DOF_ATTRIBUTE_KEY: &str = "armd.dof";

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
}
