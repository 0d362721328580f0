//! `[control]`: capacity of the client-facing services and the validation worker's priority.
//!
//! Every limit here is set explicitly on the service it belongs to when the daemon creates it
//! (iceoryx2 would otherwise apply its own defaults: 8 subscribers, 20 nodes, ...). A client
//! that finds a service full gets a `busy` error naming the key below that sets the limit.
//!
//! Nodes are processes: each armctl (or library user) holds one node per service it opens,
//! and the daemon holds one node on each of its own services. A node limit must therefore be
//! at least the port limit + 1 (the daemon's node); the defaults leave a few spare so that a
//! process turned away gets the clearer port-limit error.

use armd_ipc::services::ServiceLimits;
use serde::{Deserialize, Serialize};

/// Largest accepted port or node limit (iceoryx2 preallocates per slot; beyond this a typo
/// costs memory and says nothing useful).
pub const MAX_SLOTS: usize = 1024;

#[derive(Clone, Debug, PartialEq, Deserialize, Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct ControlConfig {
    /// Clients connected to `armd/<i>/control` (send, switch, recording, config) at once.
    pub max_clients: usize,
    /// Processes that may have `armd/<i>/control` open at once (including the daemon).
    pub max_nodes: usize,
    /// Clients connected to `armd/<i>/safety` (hold, cancel, resume) at once: capacity
    /// reserved for safety commands, never taken by submissions or status readers.
    pub safety_max_clients: usize,
    /// Processes that may have `armd/<i>/safety` open at once (including the daemon).
    pub safety_max_nodes: usize,
    /// Subscribers of `armd/<i>/status` at once (`armctl status --watch`, `send --wait`).
    pub status_max_subscribers: usize,
    /// Processes that may have `armd/<i>/status` open at once (including the daemon).
    pub status_max_nodes: usize,
    /// Nice value (0..=19) of the validation worker thread, which also runs SCHED_BATCH on
    /// the housekeeping CPU: validation takes the CPU only when nothing else wants it.
    pub validation_nice: i32,
}

impl Default for ControlConfig {
    fn default() -> Self {
        Self {
            max_clients: 16,
            max_nodes: 20,
            safety_max_clients: 8,
            safety_max_nodes: 12,
            status_max_subscribers: armd_ipc::services::STATUS.max_subscribers,
            status_max_nodes: armd_ipc::services::STATUS.max_nodes,
            validation_nice: 19,
        }
    }
}

/// A `[control]` setting out of range.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum ControlConfigError {
    #[error("control.{key}: must be in 1..={max}, got {value}")]
    PortLimit {
        key: &'static str,
        value: usize,
        max: usize,
    },
    #[error(
        "control.{key}: must be in {min}..={max} (at least control.{ports} + 1 for the daemon's own node), got {value}"
    )]
    NodeLimit {
        key: &'static str,
        ports: &'static str,
        value: usize,
        min: usize,
        max: usize,
    },
    #[error("control.validation_nice: must be in 0..=19, got {0}")]
    Nice(i32),
}

impl ControlConfig {
    /// Capacity of `armd/<i>/control`.
    pub fn control_limits(&self) -> ServiceLimits {
        ServiceLimits {
            max_ports: self.max_clients,
            max_nodes: self.max_nodes,
        }
    }

    /// Capacity of `armd/<i>/safety`.
    pub fn safety_limits(&self) -> ServiceLimits {
        ServiceLimits {
            max_ports: self.safety_max_clients,
            max_nodes: self.safety_max_nodes,
        }
    }

    /// Capacity of `armd/<i>/status`.
    pub fn status_limits(&self) -> ServiceLimits {
        ServiceLimits {
            max_ports: self.status_max_subscribers,
            max_nodes: self.status_max_nodes,
        }
    }

    pub fn validate(&self) -> Result<(), ControlConfigError> {
        let pairs = [
            ("max_clients", self.max_clients, "max_nodes", self.max_nodes),
            (
                "safety_max_clients",
                self.safety_max_clients,
                "safety_max_nodes",
                self.safety_max_nodes,
            ),
            (
                "status_max_subscribers",
                self.status_max_subscribers,
                "status_max_nodes",
                self.status_max_nodes,
            ),
        ];
        for (ports_key, ports, nodes_key, nodes) in pairs {
            if !(1..=MAX_SLOTS).contains(&ports) {
                return Err(ControlConfigError::PortLimit {
                    key: ports_key,
                    value: ports,
                    max: MAX_SLOTS,
                });
            }
            if !(ports + 1..=MAX_SLOTS + 1).contains(&nodes) {
                return Err(ControlConfigError::NodeLimit {
                    key: nodes_key,
                    ports: ports_key,
                    value: nodes,
                    min: ports + 1,
                    max: MAX_SLOTS + 1,
                });
            }
        }
        if !(0..=19).contains(&self.validation_nice) {
            return Err(ControlConfigError::Nice(self.validation_nice));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid_and_match_the_embedded_file() {
        ControlConfig::default().validate().unwrap();
        let file =
            crate::config::DaemonConfig::from_toml(crate::config::DEFAULT_CONFIG_TOML).unwrap();
        assert_eq!(file.control, ControlConfig::default());
    }

    #[test]
    fn limits_are_range_checked_with_the_range_in_the_message() {
        let c = ControlConfig {
            max_clients: 0,
            ..Default::default()
        };
        assert_eq!(
            c.validate().unwrap_err().to_string(),
            "control.max_clients: must be in 1..=1024, got 0"
        );
        let c = ControlConfig {
            status_max_subscribers: 16,
            status_max_nodes: 16,
            ..Default::default()
        };
        assert_eq!(
            c.validate().unwrap_err().to_string(),
            "control.status_max_nodes: must be in 17..=1025 (at least control.status_max_subscribers + 1 for the daemon's own node), got 16"
        );
        let c = ControlConfig {
            validation_nice: -5,
            ..Default::default()
        };
        assert_eq!(
            c.validate().unwrap_err().to_string(),
            "control.validation_nice: must be in 0..=19, got -5"
        );
    }

    #[test]
    fn unknown_keys_are_refused() {
        let e = toml::from_str::<ControlConfig>("max_client = 3\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("max_client"), "{e}");
    }
}
