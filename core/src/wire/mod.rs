//! Wire payloads shared by every armd process, and the protocol version.
//!
//! Every payload is `#[repr(C)]`, `Copy`, made of fixed-size arrays (`MAX_DOF` entries, `dof`
//! of them used) and implements iceoryx2's `ZeroCopySend`, so it can live in shared memory and
//! be read by a process built from another compilation unit. Each payload's size is asserted at
//! compile time: a change of layout must come with a bump of [`PROTOCOL_VERSION`].
//!
//! The version is checked twice when peers connect: every service is opened with the iceoryx2
//! attribute `armd.protocol = PROTOCOL_VERSION` (an old peer fails to open the service with a
//! clear error; the services are defined in the `armd-ipc` crate), and every payload carries
//! the version in its first field (a receiver drops and reports samples whose version
//! differs).

mod client;
mod control;
mod faults;
mod joint_state;
mod obstacles;
pub mod socket;
mod status;
mod torque_command;

pub use client::{
    check_client_name, printable_name, ClientIdentity, ClientNameError, ClientTransport,
    LastCommand, CLIENT_NAME_BYTES,
};
pub use control::{
    check_encodable, decode_reach, decode_trajectory, encode_header, encode_point,
    encode_trajectory, ControlPoint, ControlRequestHeader, ControlResponseHeader, RequestKind,
    NO_COMPLIANCE_MARGIN,
};
pub use faults::{Fault, Faults};
pub use joint_state::JointState;
pub use obstacles::{
    decode_obstacles, encode_obstacle, encode_obstacles_header, parse_obstacle, Obstacle,
    ObstacleError, ObstacleSet, MAX_OBSTACLES, OBSTACLE_FIELDS, OBSTACLE_VALUES,
};
pub use status::{
    AbortReason, DaemonState, Percentiles, Status, StatusWarnings, TimingMode, TimingStats,
    TrajectoryProgress, TrajectoryState, STATUS_CONTROLLER_NAME,
};
pub use torque_command::TorqueCommand;

use crate::MAX_DOF;

/// Version of the wire protocol. Bump on any change of a payload's layout or meaning.
///
/// 2: `TrajectoryProgress::held` (a reserved byte before), the `armd/<i>/safety` service for
/// hold/cancel/resume, rejection codes 23..=25 (`plant_lost`, `fault_hold`, `superseded`).
/// Also in 2: `JointState::session` (the publishing plant's session id).
/// 3: `Status::controller` 32 bytes (was 16), `Status::contact_margin` and
/// `Status::warnings` (the compliance controller's stability margin and its warning bit).
/// 4: `ControlRequestHeader::client` (the client's identity, 312 bytes, was 264) and
/// `Status::last_command` (544 bytes, was 456); the reject code `read_only` (35).
pub const PROTOCOL_VERSION: u32 = 4;

/// Why a received payload was refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
pub enum WireError {
    #[error("peer speaks armd protocol version {got}, this build speaks {expected}")]
    ProtocolMismatch { got: u32, expected: u32 },
    #[error("payload carries {got} joints, expected {expected}")]
    DofMismatch { got: u32, expected: u32 },
    #[error("payload carries {got} joints, more than MAX_DOF = {max}")]
    DofTooLarge { got: u32, max: u32 },
    #[error("payload holds a non-finite value")]
    NonFinite,
}

/// Checks the protocol version and joint count shared by every payload.
pub(crate) fn check_header(protocol: u32, dof: u32, expected_dof: usize) -> Result<(), WireError> {
    if protocol != PROTOCOL_VERSION {
        return Err(WireError::ProtocolMismatch {
            got: protocol,
            expected: PROTOCOL_VERSION,
        });
    }
    if dof as usize > MAX_DOF {
        return Err(WireError::DofTooLarge {
            got: dof,
            max: MAX_DOF as u32,
        });
    }
    if dof as usize != expected_dof {
        return Err(WireError::DofMismatch {
            got: dof,
            expected: expected_dof as u32,
        });
    }
    Ok(())
}

/// Copies `src` into the first entries of a `MAX_DOF` array, zeroing the rest.
pub fn to_wire_array(src: &[f64]) -> [f64; MAX_DOF] {
    let mut out = [0.0; MAX_DOF];
    let n = src.len().min(MAX_DOF);
    out[..n].copy_from_slice(&src[..n]);
    out
}

/// Fixed-size, NUL-padded ASCII name (controller and robot names in [`Status`]).
pub fn to_wire_name<const L: usize>(name: &str) -> [u8; L] {
    let mut out = [0u8; L];
    let bytes = name.as_bytes();
    let n = bytes.len().min(L);
    out[..n].copy_from_slice(&bytes[..n]);
    out
}

/// The text of a name written by [`to_wire_name`] (up to the first NUL; invalid UTF-8 yields
/// `"?"`).
pub fn from_wire_name(name: &[u8]) -> &str {
    let end = name.iter().position(|&b| b == 0).unwrap_or(name.len());
    core::str::from_utf8(&name[..end]).unwrap_or("?")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_truncate() {
        let n: [u8; 8] = to_wire_name("joint");
        assert_eq!(from_wire_name(&n), "joint");
        let n: [u8; 4] = to_wire_name("hybrid");
        assert_eq!(from_wire_name(&n), "hybr");
    }

    #[test]
    fn header_check_names_the_problem() {
        assert_eq!(check_header(PROTOCOL_VERSION, 6, 6), Ok(()));
        assert_eq!(
            check_header(99, 6, 6).unwrap_err().to_string(),
            format!("peer speaks armd protocol version 99, this build speaks {PROTOCOL_VERSION}")
        );
        assert_eq!(
            check_header(PROTOCOL_VERSION, 2, 6),
            Err(WireError::DofMismatch {
                got: 2,
                expected: 6
            })
        );
        assert_eq!(
            check_header(PROTOCOL_VERSION, 9, 9),
            Err(WireError::DofTooLarge { got: 9, max: 8 })
        );
    }
}
