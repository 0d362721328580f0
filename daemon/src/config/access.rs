//! `[access]`: who reaches the daemon without the service account — the operators' Unix
//! socket (issue 17 §1.2, docs/protocol.md "The socket transport").
//!
//! armd's iceoryx2 root is the service user's alone (owner-only files, docs/runtime.md "The
//! private IPC root"); the socket is how members of `group` command the arm.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

/// Largest `max_connections` (each connection is a thread of its own while it lasts).
pub const MAX_CONNECTIONS: usize = 256;

#[derive(Clone, Debug, PartialEq, Deserialize, Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct AccessConfig {
    /// Serve the control protocol on the socket at all.
    pub socket_enabled: bool,
    /// Path of the socket (absolute). Unset: `<instance>.sock` in the directory that holds
    /// the iceoryx2 root (`/run/armd/arm0.sock` under systemd's `RuntimeDirectory=armd`).
    pub socket: Option<PathBuf>,
    /// Group whose members may connect (socket mode 0660, this group). If it does not exist
    /// or the daemon may not give the socket to it: a warning, and the socket stays 0600.
    pub group: String,
    /// Connections served at once; one beyond is answered `busy` and closed.
    pub max_connections: usize,
    /// How long a frame may take to arrive or to be written, ms: a client that sends half a
    /// frame or stops reading is dropped after this (it never blocks another client).
    pub io_timeout_ms: u64,
    /// How long a connection may stay idle between requests, ms.
    pub idle_timeout_ms: u64,
    /// Groups whose members are read-only on the socket (issue 17 §1.3): a client whose uid
    /// is in one of them (primary or supplementary group, resolved when it connects) gets
    /// status, config and recording status, and `hold` (anyone who can see the arm may stop
    /// it); every other commanding request is refused `read_only`. Each must exist.
    pub read_only_groups: Vec<String>,
    /// Connections one uid may hold at once (unset: 4, or `max_connections` when that is
    /// smaller): one beyond is answered `busy` and closed, so that one operator cannot take
    /// every connection and lock the others out. At most `max_connections`.
    pub max_connections_per_uid: Option<usize>,
}

impl Default for AccessConfig {
    fn default() -> Self {
        Self {
            socket_enabled: true,
            socket: None,
            group: "armd".into(),
            max_connections: 16,
            io_timeout_ms: 2000,
            idle_timeout_ms: 10_000,
            read_only_groups: Vec::new(),
            max_connections_per_uid: None,
        }
    }
}

/// An `[access]` section that cannot be used.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum AccessConfigError {
    #[error("[access]: {0}")]
    Parse(String),
    #[error("access.{key}: must be in {range}, got {value}")]
    OutOfRange {
        key: &'static str,
        range: String,
        value: String,
    },
    #[error("access.socket: must be an absolute path, got {0:?}")]
    NotAbsolute(PathBuf),
    #[error("access.read_only_groups: there is no group {0:?} on this host")]
    UnknownGroup(String),
}

/// `max_connections_per_uid` when unset (capped at `max_connections`).
pub const DEFAULT_MAX_CONNECTIONS_PER_UID: usize = 4;

impl AccessConfig {
    /// The section as configured (`None`: the defaults), checked.
    pub fn from_section(section: Option<&toml::Value>) -> Result<Self, AccessConfigError> {
        let c: AccessConfig = match section {
            None => AccessConfig::default(),
            Some(v) => v
                .clone()
                .try_into()
                .map_err(|e: toml::de::Error| AccessConfigError::Parse(e.message().to_string()))?,
        };
        if !(1..=MAX_CONNECTIONS).contains(&c.max_connections) {
            return Err(AccessConfigError::OutOfRange {
                key: "max_connections",
                range: format!("1..={MAX_CONNECTIONS}"),
                value: c.max_connections.to_string(),
            });
        }
        for (key, value) in [
            ("io_timeout_ms", c.io_timeout_ms),
            ("idle_timeout_ms", c.idle_timeout_ms),
        ] {
            if !(10..=600_000).contains(&value) {
                return Err(AccessConfigError::OutOfRange {
                    key,
                    range: "10..=600000".into(),
                    value: value.to_string(),
                });
            }
        }
        if let Some(p) = &c.socket {
            if !p.is_absolute() {
                return Err(AccessConfigError::NotAbsolute(p.clone()));
            }
        }
        if let Some(n) = c.max_connections_per_uid {
            if !(1..=c.max_connections).contains(&n) {
                return Err(AccessConfigError::OutOfRange {
                    key: "max_connections_per_uid",
                    range: format!("1..={} (max_connections)", c.max_connections),
                    value: n.to_string(),
                });
            }
        }
        c.read_only_gids()?;
        Ok(c)
    }

    /// Connections one uid may hold at once.
    pub fn per_uid_limit(&self) -> usize {
        self.max_connections_per_uid
            .unwrap_or(DEFAULT_MAX_CONNECTIONS_PER_UID.min(self.max_connections))
    }

    /// The read-only groups with their gids (an unknown group is an error naming the key).
    pub fn read_only_gids(&self) -> Result<Vec<(String, u32)>, AccessConfigError> {
        self.read_only_groups
            .iter()
            .map(|g| {
                crate::server::socket::group_id(g)
                    .map(|gid| (g.clone(), gid))
                    .ok_or_else(|| AccessConfigError::UnknownGroup(g.clone()))
            })
            .collect()
    }

    /// The socket's path for `instance` whose iceoryx2 root is `root`.
    pub fn socket_path(&self, instance: &str, root: &Path) -> PathBuf {
        self.socket
            .clone()
            .unwrap_or_else(|| default_socket_path(instance, root))
    }
}

/// `<instance>.sock` next to the iceoryx2 root (the root itself is 0700, so the socket
/// cannot be inside it). armctl looks for the socket at the same place.
pub fn default_socket_path(instance: &str, root: &Path) -> PathBuf {
    root.parent()
        .unwrap_or(Path::new("/"))
        .join(format!("{instance}.sock"))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn section(text: &str) -> Result<AccessConfig, AccessConfigError> {
        let t: toml::Table = toml::from_str(text).unwrap();
        AccessConfig::from_section(t.get("access"))
    }

    #[test]
    fn defaults_put_the_socket_next_to_the_root() {
        let c = section("").unwrap();
        assert_eq!(c.group, "armd");
        assert_eq!(c.max_connections, 16);
        assert_eq!(c.per_uid_limit(), 4);
        assert_eq!(
            section("[access]\nmax_connections = 3")
                .unwrap()
                .per_uid_limit(),
            3
        );
        assert_eq!(
            c.socket_path("arm0", Path::new("/run/armd/iceoryx2")),
            PathBuf::from("/run/armd/arm0.sock")
        );
    }

    #[test]
    fn bad_values_are_refused_with_their_key() {
        assert_eq!(
            section("[access]\nmax_connections = 0")
                .unwrap_err()
                .to_string(),
            "access.max_connections: must be in 1..=256, got 0"
        );
        assert_eq!(
            section("[access]\nsocket = \"rel.sock\"")
                .unwrap_err()
                .to_string(),
            "access.socket: must be an absolute path, got \"rel.sock\""
        );
        assert_eq!(
            section("[access]\nmax_connections = 8\nmax_connections_per_uid = 9")
                .unwrap_err()
                .to_string(),
            "access.max_connections_per_uid: must be in 1..=8 (max_connections), got 9"
        );
        assert_eq!(
            section("[access]\nread_only_groups = [\"no-such-group-armd\"]")
                .unwrap_err()
                .to_string(),
            "access.read_only_groups: there is no group \"no-such-group-armd\" on this host"
        );
        // root's group exists on every host.
        let c = section("[access]\nread_only_groups = [\"root\"]").unwrap();
        assert_eq!(c.read_only_gids().unwrap(), vec![("root".to_string(), 0)]);
        assert!(section("[access]\ngroupp = \"x\"")
            .unwrap_err()
            .to_string()
            .contains("unknown field `groupp`"));
    }
}
