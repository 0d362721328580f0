//! Plant -> daemon: one measured joint state.

use iceoryx2::prelude::ZeroCopySend;

use super::{check_header, WireError, PROTOCOL_VERSION};
use crate::MAX_DOF;

/// One sample of the robot's measured state, published by the plant once per period.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, ZeroCopySend)]
#[type_name("armd::wire::JointState")]
pub struct JointState {
    /// [`PROTOCOL_VERSION`] of the sender.
    pub protocol: u32,
    /// Number of joints used in the arrays.
    pub dof: u32,
    /// Sample number since the plant process started (restarts at 0 with a new plant).
    pub seq: u64,
    /// The publishing plant's session: a random non-zero number drawn once when the plant
    /// starts (`armd_plant::sim_plant::new_session_id`), carried by every sample it publishes.
    /// A restarted plant has another session. The daemon follows one session at a time: a
    /// sample of another session is adopted only after the followed one was declared lost
    /// (`plant_lost`, a restart); while the followed session still publishes, it means a second
    /// plant is mixed into the state stream (`bad_state`). 0: unknown (never drawn).
    pub session: u64,
    /// Plant time of the sample, ns: simulated time for a stepped plant, CLOCK_MONOTONIC for a
    /// free-running one.
    pub t_ns: u64,
    /// Sequence number of the last [`super::TorqueCommand`] applied before this sample
    /// (`u64::MAX` before the first command). The daemon's fast mode waits for the sample
    /// answering its own command.
    pub command_seq: u64,
    /// `FLAG_*` bits.
    pub flags: u32,
    /// Periods since the last command arrived (saturating), counted on the plant's clock.
    pub periods_without_command: u32,
    /// Joint positions, rad (m for prismatic joints).
    pub q: [f64; MAX_DOF],
    /// Joint velocities, rad/s.
    pub qd: [f64; MAX_DOF],
    /// Measured joint torques (the torque applied by the actuators), N m.
    pub tau: [f64; MAX_DOF],
    /// Wrench the environment applies to the end effector, as the force sensor measures it:
    /// `[f; n]` in base coordinates, N and N m.
    pub wrench: [f64; 6],
}

const _: () = assert!(core::mem::size_of::<JointState>() == 288);

impl JointState {
    /// The plant is braking (no command for longer than its timeout, or not yet started).
    pub const FLAG_BRAKING: u32 = 1 << 0;
    /// The end effector touches the environment (wall contact force non-zero).
    pub const FLAG_CONTACT: u32 = 1 << 1;
    /// The plant runs on its own clock (freerun mode, or stepped mode waiting for commands).
    pub const FLAG_FREERUN: u32 = 1 << 2;
    /// Fault injection is active (noise, delay or drops).
    pub const FLAG_FAULT_INJECTION: u32 = 1 << 3;
    /// A link hint, not a measurement: the plant spins for the next command (a daemon driving
    /// it in fast mode), so the daemon need not wake it through the command event (a system
    /// call per period on the critical path). A daemon that notifies anyway is harmless; one
    /// that does not while the plant has stopped spinning costs the plant at most one period
    /// of its own clock, after which it reads the command.
    pub const FLAG_PLANT_SPINNING: u32 = 1 << 4;

    /// A zeroed sample of `dof` joints.
    pub fn zeroed(dof: usize) -> Self {
        Self {
            protocol: PROTOCOL_VERSION,
            dof: dof as u32,
            seq: 0,
            session: 0,
            t_ns: 0,
            command_seq: u64::MAX,
            flags: 0,
            periods_without_command: 0,
            q: [0.0; MAX_DOF],
            qd: [0.0; MAX_DOF],
            tau: [0.0; MAX_DOF],
            wrench: [0.0; 6],
        }
    }

    /// Checks version, joint count and that every used value is finite.
    pub fn validate(&self, expected_dof: usize) -> Result<(), WireError> {
        check_header(self.protocol, self.dof, expected_dof)?;
        let n = self.dof as usize;
        let finite = self.q[..n]
            .iter()
            .chain(&self.qd[..n])
            .chain(&self.tau[..n])
            .chain(&self.wrench)
            .all(|v| v.is_finite());
        if finite {
            Ok(())
        } else {
            Err(WireError::NonFinite)
        }
    }

    pub fn braking(&self) -> bool {
        self.flags & Self::FLAG_BRAKING != 0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn validate_rejects_bad_samples() {
        let mut s = JointState::zeroed(6);
        assert_eq!(s.validate(6), Ok(()));
        s.qd[2] = f64::NAN;
        assert_eq!(s.validate(6), Err(WireError::NonFinite));
        s.qd[2] = 0.0;
        // Unused entries are not looked at.
        s.q[7] = f64::INFINITY;
        assert_eq!(s.validate(6), Ok(()));
        s.protocol = PROTOCOL_VERSION + 1;
        assert!(matches!(
            s.validate(6),
            Err(WireError::ProtocolMismatch { .. })
        ));
    }
}
