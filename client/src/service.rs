//! What every client-side iceoryx2 connection starts with: a node, a service name and the
//! protocol-version requirement (shared by the control client and the status reader).

use anyhow::{anyhow, Context, Result};
use armd_core::wire::{self, ServiceKind, PROTOCOL_ATTRIBUTE_KEY, PROTOCOL_VERSION};
use iceoryx2::prelude::*;
use iceoryx2::service::attribute::{AttributeKey, AttributeValue, AttributeVerifier};

/// A node for a client process (signals are left to the process).
pub fn client_node() -> Result<Node<ipc::Service>> {
    NodeBuilder::new()
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<ipc::Service>()
        .context("creating the iceoryx2 node")
}

/// `armd/<instance>/<kind>` as an iceoryx2 service name.
pub fn service_name(instance: &str, kind: ServiceKind) -> Result<ServiceName> {
    let name = wire::service_name(instance, kind);
    ServiceName::new(&name).map_err(|e| anyhow!("service name {name:?}: {e:?}"))
}

/// Requires the service to speak this build's protocol version.
pub fn protocol_verifier() -> Result<AttributeVerifier> {
    let key = AttributeKey::try_from(PROTOCOL_ATTRIBUTE_KEY).map_err(|e| anyhow!("{e:?}"))?;
    let value = AttributeValue::try_from(PROTOCOL_VERSION.to_string().as_str())
        .map_err(|e| anyhow!("{e:?}"))?;
    AttributeVerifier::new()
        .require(&key, &value)
        .map_err(|e| anyhow!("{e:?}"))
}
