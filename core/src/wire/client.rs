//! Who sent a control request (issue 17 §1.3): the client identity a request carries, and
//! the last commanding request the daemon answered, as the status shows it.
//!
//! What is verified and what is declared: over the operators' socket the daemon overwrites
//! `uid`, `gid` and `pid` with the kernel's `SO_PEERCRED` of the connection (a client cannot
//! claim another's); over iceoryx2 (the service user's alone) they are what the client
//! declares, since iceoryx2 gives no peer credentials. The `name` is always declared (a label
//! such as `armctl`, checked by [`check_client_name`] in armctl; the daemon shows received
//! names through [`printable_name`]).

use iceoryx2::prelude::ZeroCopySend;

/// Bytes of [`ClientIdentity::name`] (NUL-padded; a name may fill all of them).
pub const CLIENT_NAME_BYTES: usize = 32;

/// How the daemon learned a client's uid and pid ([`ClientIdentity::transport`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
pub enum ClientTransport {
    /// Nothing known (no commanding request yet, or a header as a client builds it).
    Unknown = 0,
    /// iceoryx2: uid and pid as the client declared them.
    Iceoryx = 1,
    /// The operators' socket: uid, gid and pid from `SO_PEERCRED` (kernel-verified).
    Socket = 2,
}

impl ClientTransport {
    /// The transport of a wire byte (an unknown value reads as `Unknown`).
    pub fn from_u8(v: u8) -> Self {
        match v {
            1 => ClientTransport::Iceoryx,
            2 => ClientTransport::Socket,
            _ => ClientTransport::Unknown,
        }
    }

    /// `iceoryx2` (declared) or `socket` (verified), `unknown`.
    pub fn name(self) -> &'static str {
        match self {
            ClientTransport::Unknown => "unknown",
            ClientTransport::Iceoryx => "iceoryx2",
            ClientTransport::Socket => "socket",
        }
    }

    /// Whether uid and pid were checked by the kernel.
    pub fn verified(self) -> bool {
        self == ClientTransport::Socket
    }
}

/// A client's identity, in every request header and in the status's [`LastCommand`].
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq, ZeroCopySend)]
pub struct ClientIdentity {
    /// The name the client declares (`armctl`, `--client-name`), UTF-8, NUL-padded.
    pub name: [u8; CLIENT_NAME_BYTES],
    pub uid: u32,
    pub gid: u32,
    pub pid: u32,
    /// [`ClientTransport`] as `u8`: set by the daemon, whatever a client sends.
    pub transport: u8,
    pub reserved: [u8; 3],
}

const _: () = assert!(core::mem::size_of::<ClientIdentity>() == 48);

impl Default for ClientIdentity {
    fn default() -> Self {
        Self {
            name: [0; CLIENT_NAME_BYTES],
            uid: 0,
            gid: 0,
            pid: 0,
            transport: ClientTransport::Unknown as u8,
            reserved: [0; 3],
        }
    }
}

impl ClientIdentity {
    /// A client named `name` (truncated to [`CLIENT_NAME_BYTES`]) with these ids.
    pub fn new(name: &str, uid: u32, gid: u32, pid: u32) -> Self {
        Self {
            name: super::to_wire_name(name),
            uid,
            gid,
            pid,
            ..Self::default()
        }
    }

    /// The name as received, made printable ([`printable_name`]).
    pub fn name(&self) -> String {
        printable_name(&self.name)
    }

    pub fn transport(&self) -> ClientTransport {
        ClientTransport::from_u8(self.transport)
    }

    /// `armctl (uid 1000, pid 4242, socket)`: for logs, events and `armctl status`.
    pub fn describe(&self) -> String {
        let name = self.name();
        let name = if name.is_empty() { "unnamed" } else { &name };
        format!(
            "{name} (uid {}, pid {}, {})",
            self.uid,
            self.pid,
            self.transport().name()
        )
    }
}

/// A received name as text: up to the first NUL, every byte that is not printable ASCII
/// replaced by `?` (a socket client is an operator, not the service user: what it declares
/// must not write control characters into a log or a terminal).
pub fn printable_name(bytes: &[u8]) -> String {
    let end = bytes.iter().position(|&b| b == 0).unwrap_or(bytes.len());
    bytes[..end]
        .iter()
        .map(|&b| {
            if b.is_ascii_graphic() || b == b' ' {
                b as char
            } else {
                '?'
            }
        })
        .collect()
}

/// Why a client name cannot be used.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum ClientNameError {
    #[error("client name is empty")]
    Empty,
    #[error("client name {0:?} is longer than {CLIENT_NAME_BYTES} bytes")]
    TooLong(String),
    #[error(
        "client name {0:?}: only printable ASCII without spaces (letters, digits, punctuation)"
    )]
    NotPrintable(String),
}

/// A client name armctl may declare: 1 to [`CLIENT_NAME_BYTES`] bytes of printable ASCII
/// without spaces.
pub fn check_client_name(name: &str) -> Result<(), ClientNameError> {
    if name.is_empty() {
        return Err(ClientNameError::Empty);
    }
    if !name.bytes().all(|b| b.is_ascii_graphic()) {
        return Err(ClientNameError::NotPrintable(name.into()));
    }
    if name.len() > CLIENT_NAME_BYTES {
        return Err(ClientNameError::TooLong(name.into()));
    }
    Ok(())
}

/// The last commanding request the daemon answered (`Status::last_command`; `kind` 0: none
/// yet). Reads (status, config, recording status) are not commands.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, ZeroCopySend)]
pub struct LastCommand {
    pub client: ClientIdentity,
    /// [`super::RequestKind`] as `u32` (0 = no command yet).
    pub kind: u32,
    /// 1 accepted, 0 rejected.
    pub accepted: u32,
    /// [`crate::trajectory::RejectCode`] as `u32` when rejected (0 when accepted).
    pub code: u32,
    pub reserved: u32,
    /// Commanding requests answered since the daemon started (this one included).
    pub count: u64,
    /// The loop's cycle and time (ns) when it was answered.
    pub cycle: u64,
    pub t_ns: u64,
}

const _: () = assert!(core::mem::size_of::<LastCommand>() == 88);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_checked_and_received_ones_made_printable() {
        assert_eq!(check_client_name("armctl"), Ok(()));
        assert_eq!(check_client_name(&"a".repeat(32)), Ok(()));
        assert_eq!(
            check_client_name(&"a".repeat(33)).unwrap_err().to_string(),
            format!("client name {:?} is longer than 32 bytes", "a".repeat(33))
        );
        assert_eq!(
            check_client_name("cell 3").unwrap_err().to_string(),
            "client name \"cell 3\": only printable ASCII without spaces (letters, digits, punctuation)"
        );
        assert_eq!(check_client_name("").unwrap_err(), ClientNameError::Empty);
        assert_eq!(printable_name(b"ok\x1b[2Jx\0junk"), "ok?[2Jx");
        assert_eq!(printable_name(&[0xff, b'a']), "?a");
    }

    #[test]
    fn this_process_is_described_with_its_transport() {
        let mut me = ClientIdentity::new("tool", 1000, 100, 4242);
        me.transport = ClientTransport::Socket as u8;
        assert_eq!(me.describe(), "tool (uid 1000, pid 4242, socket)");
        assert_eq!(
            ClientIdentity::default().describe(),
            "unnamed (uid 0, pid 0, unknown)"
        );
        assert!(me.transport().verified());
        assert!(!ClientTransport::from_u8(1).verified());
        assert_eq!(ClientTransport::from_u8(9), ClientTransport::Unknown);
    }
}
