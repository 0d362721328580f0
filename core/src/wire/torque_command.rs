//! Daemon -> plant: the torque to apply for the next period.

use iceoryx2::prelude::ZeroCopySend;

use super::{check_header, WireError, PROTOCOL_VERSION};
use crate::MAX_DOF;

/// Joint torques the plant holds (zero-order hold) until the next command.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, ZeroCopySend)]
#[type_name("armd::wire::TorqueCommand")]
pub struct TorqueCommand {
    /// [`PROTOCOL_VERSION`] of the sender.
    pub protocol: u32,
    /// Number of joints used in `tau`.
    pub dof: u32,
    /// Cycle number of the daemon that computed it.
    pub seq: u64,
    /// The daemon's cycle time, ns (CLOCK_MONOTONIC in realtime mode, simulated in fast mode).
    pub t_ns: u64,
    /// Sequence number of the [`super::JointState`] this command was computed from.
    pub state_seq: u64,
    /// `armd_core::control::ControlMode` as `u8`.
    pub mode: u8,
    pub _reserved: [u8; 3],
    /// `FLAG_*` bits.
    pub flags: u32,
    /// Joint torques, N m (N for prismatic joints), after the daemon's torque guard.
    pub tau: [f64; MAX_DOF],
}

const _: () = assert!(core::mem::size_of::<TorqueCommand>() == 104);

impl TorqueCommand {
    /// The daemon is in a fault hold (non-finite controller output or lost plant).
    pub const FLAG_FAULT_HOLD: u32 = 1 << 0;
    /// The command repeats the previous torque because no fresh state arrived.
    pub const FLAG_STALE: u32 = 1 << 1;
    /// A link hint, not part of the command: the daemon spins for the answer to this command
    /// (fast mode), so the plant need not wake it through the state event. The daemon's
    /// blocking wait after its spin is bounded, so an answer published without a wake-up is
    /// still read.
    pub const FLAG_DAEMON_SPINNING: u32 = 1 << 2;

    pub fn zeroed(dof: usize) -> Self {
        Self {
            protocol: PROTOCOL_VERSION,
            dof: dof as u32,
            seq: 0,
            t_ns: 0,
            state_seq: 0,
            mode: 0,
            _reserved: [0; 3],
            flags: 0,
            tau: [0.0; MAX_DOF],
        }
    }

    /// Checks version, joint count and that every used torque is finite.
    pub fn validate(&self, expected_dof: usize) -> Result<(), WireError> {
        check_header(self.protocol, self.dof, expected_dof)?;
        if self.tau[..self.dof as usize].iter().all(|v| v.is_finite()) {
            Ok(())
        } else {
            Err(WireError::NonFinite)
        }
    }
}
