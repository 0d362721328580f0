//! iceoryx2 nodes: one per role and process, named after the instance.
//!
//! A node name says which process holds it (`armd-<instance>-loop`, `armd-plant-<instance>`,
//! ...), so that a second daemon or plant for the same instance finds the first one alive
//! ([`live_node_pid`]) and refuses to start. Nodes never install iceoryx2's signal handlers:
//! every process handles SIGTERM/SIGINT itself ([`crate::signals`]).

use iceoryx2::node::NodeView;
use iceoryx2::prelude::*;

use crate::iceoryx;
use crate::services::{service_name, ServiceKind};

/// The roles a node is created for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NodeRole {
    /// The daemon's loop thread (the plant link): one live daemon per instance.
    Loop,
    /// The daemon's control server.
    Control,
    /// The daemon's safety server (hold, cancel, resume).
    Safety,
    /// The daemon's status thread.
    Status,
    /// The plant (simulator or robot driver): one live plant per instance.
    Plant,
}

impl NodeRole {
    /// The node name of this role on `instance`.
    pub fn node_name(self, instance: &str) -> String {
        match self {
            NodeRole::Loop => format!("armd-{instance}-loop"),
            NodeRole::Control => format!("armd-{instance}-control"),
            NodeRole::Safety => format!("armd-{instance}-safety"),
            NodeRole::Status => format!("armd-{instance}-status"),
            NodeRole::Plant => format!("armd-plant-{instance}"),
        }
    }
}

/// Why a node could not be created.
#[derive(Debug, thiserror::Error)]
pub enum NodeError {
    #[error("{name:?} cannot name an iceoryx2 node")]
    BadName { name: String },
    /// Boxed: a root error is large, and every link error carries a node error.
    #[error(transparent)]
    Root(Box<iceoryx::RootError>),
    #[error("creating the iceoryx2 node {name:?}: {reason:?}")]
    Create {
        name: String,
        reason: iceoryx2::node::NodeCreationFailure,
    },
}

impl From<iceoryx::RootError> for NodeError {
    fn from(e: iceoryx::RootError) -> Self {
        NodeError::Root(Box::new(e))
    }
}

/// A node named `name` with armd's iceoryx2 configuration.
pub fn named(name: &str) -> Result<Node<iceoryx::Service>, NodeError> {
    let node_name = NodeName::new(name).map_err(|_| NodeError::BadName {
        name: name.to_owned(),
    })?;
    NodeBuilder::new()
        .name(&node_name)
        .config(iceoryx::config()?)
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<iceoryx::Service>()
        .map_err(|reason| NodeError::Create {
            name: name.to_owned(),
            reason,
        })
}

/// The node of `role` on `instance`.
pub fn for_role(role: NodeRole, instance: &str) -> Result<Node<iceoryx::Service>, NodeError> {
    named(&role.node_name(instance))
}

/// An unnamed node with armd's iceoryx2 configuration (client processes).
pub fn anonymous() -> Result<Node<iceoryx::Service>, NodeError> {
    NodeBuilder::new()
        .config(iceoryx::config()?)
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<iceoryx::Service>()
        .map_err(|reason| NodeError::Create {
            name: "(anonymous)".to_owned(),
            reason,
        })
}

/// The pid of a live process (other than this one) holding an iceoryx2 node named `name`.
/// Two daemons commanding one robot, or two plants publishing its state, would fight: each
/// refuses to start while its node name is taken.
pub fn live_node_pid(name: &str) -> Option<u32> {
    let mut found = None;
    let Ok(config) = iceoryx::config() else {
        return None;
    };
    // A node list that cannot be read finds nothing: the services' own one-publisher limits
    // still refuse a second daemon or plant.
    let _ = Node::<iceoryx::Service>::list(config, |state| {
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

/// Why `instance` cannot name the iceoryx2 nodes and services of an armd instance
/// (`armd-<instance>-control`, `armd/<instance>/status`, ...), if it cannot. Shared by the
/// daemon's and the plant's configuration checks.
pub fn instance_problem(instance: &str) -> Option<String> {
    if instance.is_empty() {
        return Some("must not be empty".into());
    }
    // The longest node name any armd process builds from the instance.
    let node = NodeRole::Control.node_name(instance);
    if let Err(e) = NodeName::new(&node) {
        return Some(format!("{instance:?} cannot name an iceoryx2 node ({e:?})"));
    }
    for kind in ServiceKind::ALL {
        if let Err(e) = ServiceName::new(&service_name(instance, kind)) {
            return Some(format!(
                "{instance:?} cannot name an iceoryx2 service ({e:?})"
            ));
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn node_names_follow_the_roles() {
        assert_eq!(NodeRole::Loop.node_name("arm0"), "armd-arm0-loop");
        assert_eq!(NodeRole::Plant.node_name("arm0"), "armd-plant-arm0");
        assert_eq!(NodeRole::Status.node_name("x"), "armd-x-status");
    }

    #[test]
    fn instances_that_cannot_name_the_services_are_described() {
        assert_eq!(instance_problem(""), Some("must not be empty".into()));
        assert_eq!(instance_problem("arm0"), None);
        let e = instance_problem(&"x".repeat(300)).unwrap();
        assert!(e.contains("cannot name an iceoryx2"), "{e}");
    }
}
