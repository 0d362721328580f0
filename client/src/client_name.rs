//! The name armctl (or a program using [`crate::client::ArmClient`]) declares in every
//! request (issue 17 §1.3): `armctl` unless `--client-name NAME` (or [`set_client_name`])
//! says otherwise. The daemon shows it with the request's uid and pid in its status, its
//! log and the recording; over the operators' socket the ids are the kernel's, the name is
//! the client's word (docs/security.md "Client identity").

use std::sync::OnceLock;

use armd_core::wire::{check_client_name, ClientIdentity, ClientNameError};

/// The name declared when none is set.
pub const DEFAULT_CLIENT_NAME: &str = "armctl";

static NAME: OnceLock<String> = OnceLock::new();

/// Declare `name` for every client this process connects from now on (checked: 1 to 32
/// bytes of printable ASCII without spaces). The first name set stays.
pub fn set_client_name(name: &str) -> Result<(), ClientNameError> {
    check_client_name(name)?;
    let _ = NAME.set(name.to_owned());
    Ok(())
}

/// The name this process declares.
pub fn client_name() -> &'static str {
    NAME.get().map_or(DEFAULT_CLIENT_NAME, String::as_str)
}

/// This process as a client named `name`: its uid, effective gid and pid.
pub fn this_process(name: &str) -> ClientIdentity {
    // SAFETY: getuid and getgid cannot fail and touch no memory.
    let (uid, gid) = unsafe { (libc::getuid(), libc::getgid()) };
    ClientIdentity::new(name, uid, gid, std::process::id())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn this_process_carries_its_pid_and_a_checked_name() {
        let me = this_process("cell-3");
        assert_eq!(me.pid, std::process::id());
        assert_eq!(me.name(), "cell-3");
        assert_eq!(
            set_client_name("two words").unwrap_err().to_string(),
            "client name \"two words\": only printable ASCII without spaces (letters, digits, punctuation)"
        );
    }
}
