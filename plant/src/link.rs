//! What the plant does with its ports of the plant link (opened by `armd_ipc::link`):
//! publish a joint state and wake the daemon, wait for the next command (spinning briefly
//! when the daemon answers fast), take the newest command.

use std::cell::Cell;
use std::time::Duration;

use armd_core::wire::{JointState, TorqueCommand};
use armd_ipc::clock::{monotonic_ns, wait_readable};
use armd_ipc::link::{LinkError, LinkRobot, PlantPorts};
use iceoryx2::prelude::FileDescriptorBased;

/// A failure on an open link (the shared memory of a port went away). The iceoryx2 error is
/// part of the message, not also a `source()` (so that `{:#}` prints it once).
#[derive(Debug, thiserror::Error)]
pub enum PlantLinkError {
    #[error("loaning a state sample: {0:?}")]
    Loan(iceoryx2::port::LoanError),
    #[error("sending a state sample: {0:?}")]
    Send(iceoryx2::port::SendError),
    #[error("consuming a command event: {0:?}")]
    Wait(iceoryx2::port::listener::ListenerWaitError),
    #[error("receiving a command: {0:?}")]
    Receive(iceoryx2::port::ReceiveError),
}

pub struct PlantLink {
    ports: PlantPorts,
    /// The newest command said the daemon spins for the answer
    /// ([`TorqueCommand::FLAG_DAEMON_SPINNING`]): publish without waking it.
    daemon_spinning: Cell<bool>,
}

impl PlantLink {
    /// Open the plant's ends of instance `robot.instance` (see [`PlantPorts::open`]).
    pub fn open(robot: &LinkRobot) -> Result<Self, LinkError> {
        Ok(Self {
            ports: PlantPorts::open(robot)?,
            daemon_spinning: Cell::new(false),
        })
    }

    /// Publish a sample and wake the daemon (unless the daemon said it spins for it: then the
    /// wake-up is a system call per simulated period on the critical path of fast mode, and
    /// the daemon's bounded blocking wait still finds the sample). Never blocks: a full
    /// subscriber buffer overwrites its oldest sample.
    pub fn publish(&self, s: &JointState) -> Result<(), PlantLinkError> {
        let p = &self.ports;
        let sample = p
            .state_publisher
            .loan_uninit()
            .map_err(PlantLinkError::Loan)?;
        sample
            .write_payload(*s)
            .send()
            .map_err(PlantLinkError::Send)?;
        if self.daemon_spinning.get() {
            return Ok(());
        }
        // A missing listener (no daemon yet) is not an error: the daemon drains what is
        // published when it starts.
        let _ = p.state_notifier.notify();
        Ok(())
    }

    /// Wait up to `timeout` for a command event (consumed).
    pub fn wait_for_command(
        &self,
        timeout: Duration,
        spin: Duration,
    ) -> Result<(), PlantLinkError> {
        let p = &self.ports;
        // Spin first when the daemon answers fast (fast mode): a blocking wait costs two
        // scheduler wake-ups per simulated period, which bounded fast mode at ~11x real time on
        // an idle 2-core VM. The spin is bounded, and the caller only asks for it when the
        // previous command came within the spin window.
        let spin_ns = spin.min(timeout).as_nanos() as u64;
        if spin_ns > 0 {
            let start = monotonic_ns();
            while monotonic_ns() - start < spin_ns {
                if p.command_subscriber.has_samples().unwrap_or(false) {
                    // The sample is there. No wake-up to consume: a daemon told that we spin
                    // sends none (and consuming costs a system call per period); one sent
                    // anyway is consumed by the next blocking wait, which then returns at once
                    // and finds no new sample.
                    return Ok(());
                }
                std::hint::spin_loop();
            }
        }
        let rest = timeout.as_nanos() as u64 - spin_ns;
        // SAFETY: the descriptor belongs to the listener, which outlives this call.
        let fd = unsafe { p.command_listener.file_descriptor().native_handle() };
        if wait_readable(fd, rest) {
            p.command_listener
                .try_wait(|_| {})
                .map_err(PlantLinkError::Wait)?;
        }
        Ok(())
    }

    /// The newest pending command, discarding older ones.
    pub fn newest_command(&self) -> Result<Option<TorqueCommand>, PlantLinkError> {
        let mut newest = None;
        while let Some(sample) = self
            .ports
            .command_subscriber
            .receive()
            .map_err(PlantLinkError::Receive)?
        {
            newest = Some(*sample.payload());
        }
        if let Some(c) = newest {
            self.daemon_spinning
                .set(c.flags & TorqueCommand::FLAG_DAEMON_SPINNING != 0);
        }
        Ok(newest)
    }
}
