//! The daemon's side of the plant connection: receive `JointState`, publish `TorqueCommand`,
//! wake each other through iceoryx2 events. The ports are opened by `armd_ipc::link` on the
//! loop thread (iceoryx2 ports are not `Send`) before the loop starts; nothing here allocates
//! in steady state.

use std::cell::Cell;
use std::time::Duration;

use armd_core::wire::{JointState, TorqueCommand};
use armd_ipc::clock::wait_readable;
use armd_ipc::link::{LinkError, LinkRobot, LoopPorts};
use iceoryx2::prelude::FileDescriptorBased;

/// What one drain of the state subscriber found.
#[derive(Clone, Copy, Debug, Default)]
pub struct Drain {
    pub newest: Option<JointState>,
    /// Samples received (more than one: the plant ran ahead and older ones were skipped).
    pub count: u32,
    /// The session of a sample of this drain that came from another plant session than
    /// `newest`: two plants publish on the instance (`ControlLoop::note_mixed_drain`).
    pub other_session: Option<u64>,
}

pub struct DaemonLink {
    ports: LoopPorts,
    /// Fast mode: commands carry [`TorqueCommand::FLAG_DAEMON_SPINNING`] and the plant's
    /// [`JointState::FLAG_PLANT_SPINNING`] is honoured (no command wake-up while it spins).
    fast: bool,
    /// The newest sample said the plant spins for the next command.
    plant_spinning: Cell<bool>,
}

/// Fast mode spins this long for the plant's answer before blocking on its event.
const FAST_SPIN_NS: u64 = 200_000;

/// Fast mode's blocking wait for the answer re-checks the subscriber at least this often: a
/// plant told that the daemon spins publishes without a wake-up, and the daemon may have
/// stopped spinning (the answer took longer than [`FAST_SPIN_NS`]).
const FAST_BLOCK_SLICE_NS: u64 = 1_000_000;

impl DaemonLink {
    /// Open the daemon's ends of instance `robot.instance` for robot `robot.name` (see
    /// [`LoopPorts::open`]).
    pub fn open(robot: &LinkRobot) -> Result<Self, LinkError> {
        Ok(Self {
            ports: LoopPorts::open(robot)?,
            fast: false,
            plant_spinning: Cell::new(false),
        })
    }

    /// Drive the plant in fast mode: no wake-ups either way while the other side spins (see
    /// [`TorqueCommand::FLAG_DAEMON_SPINNING`], [`JointState::FLAG_PLANT_SPINNING`]).
    pub fn set_fast(&mut self, fast: bool) {
        self.fast = fast;
    }

    /// Everything received since the last drain; keeps the newest. Receive errors count as
    /// nothing received (the cycle then runs on stale data and says so).
    ///
    /// The plant's wake-ups are not consumed here: the realtime loop wakes on its own clock
    /// and never waits on the state event, and iceoryx2 (0.10) coalesces notifications: while
    /// one is pending, the plant's next `notify` is an atomic operation without a system
    /// call. Consuming it every cycle cost a `recvfrom` here and re-armed a `sendto` in the
    /// plant, two system calls per period for a wake-up nobody waits for. Fast mode consumes
    /// right before it blocks ([`Self::wait_for_answer`]).
    pub fn drain(&self) -> Drain {
        let mut d = Drain::default();
        while let Ok(Some(sample)) = self.ports.state_subscriber.receive() {
            let s = *sample.payload();
            if let Some(n) = d.newest.filter(|n| n.session != s.session) {
                d.other_session = Some(n.session);
            }
            d.newest = Some(s);
            d.count += 1;
        }
        if let Some(s) = d.newest {
            self.plant_spinning
                .set(s.flags & JointState::FLAG_PLANT_SPINNING != 0);
        }
        d
    }

    /// Fast mode: wait up to `timeout` for the sample answering command `seq` (older samples,
    /// e.g. published by a plant on its own clock, are skipped). Returns the newest sample seen
    /// if the answer does not come.
    pub fn wait_for_answer(
        &self,
        seq: Option<u64>,
        timeout: Duration,
        now_ns: impl Fn() -> u64,
    ) -> Drain {
        let start = now_ns();
        let deadline = start + timeout.as_nanos() as u64;
        let mut total = Drain::default();
        loop {
            // Receive only: the wake-ups are consumed right before blocking (below), so the
            // spin makes no system call (the plant does not even send them while we spin).
            let d = self.drain();
            if d.count > 0 {
                if let (Some(a), Some(b)) = (total.newest, d.newest) {
                    if a.session != b.session {
                        total.other_session = Some(a.session);
                    }
                }
                total.count += d.count;
                total.other_session = d.other_session.or(total.other_session);
                total.newest = d.newest;
                let answered = match (seq, d.newest) {
                    (None, Some(_)) => true,
                    (Some(k), Some(s)) => s.command_seq == k,
                    _ => false,
                };
                if answered {
                    return total;
                }
            }
            let now = now_ns();
            if now >= deadline {
                // No answer: report nothing fresh (a sample not answering our command is not
                // the state after our command).
                return Drain {
                    newest: None,
                    count: total.count,
                    other_session: total.other_session,
                };
            }
            if now - start < FAST_SPIN_NS {
                // Spin before blocking: the plant answers within tens of microseconds, and a
                // blocking wait adds a scheduler wake-up per simulated period (fast mode ran
                // at ~11x real time with blocking waits alone on an idle 2-core VM). The spin
                // reads the subscriber's shared memory only and drains once a sample is there:
                // draining on every turn made a system call per turn (the listener's
                // `try_wait`, a `recvfrom`): 31-49 system calls per simulated period.
                while !self.ports.state_subscriber.has_samples().unwrap_or(true)
                    && now_ns() - start < FAST_SPIN_NS
                {
                    std::hint::spin_loop();
                }
                continue;
            }
            // Block: consume the pending wake-ups first, then look once more (a sample
            // published before the consumption is found here, one after it wakes us), and wait
            // in slices, for a plant told we spin publishes without waking us.
            let _ = self.ports.state_listener.try_wait(|_| {});
            if self.ports.state_subscriber.has_samples().unwrap_or(true) {
                continue;
            }
            // SAFETY: the descriptor belongs to the listener, which outlives this call.
            let fd = unsafe { self.ports.state_listener.file_descriptor().native_handle() };
            wait_readable(fd, (deadline - now).min(FAST_BLOCK_SLICE_NS));
        }
    }

    /// Publish a command and wake the plant (unless, in fast mode, the plant said it spins for
    /// it). Never blocks (DiscardData, safe overflow).
    pub fn publish(&self, cmd: &TorqueCommand) -> Result<(), PublishError> {
        let p = &self.ports;
        let sample = p
            .command_publisher
            .loan_uninit()
            .map_err(PublishError::Loan)?;
        let mut sent = *cmd;
        if self.fast {
            sent.flags |= TorqueCommand::FLAG_DAEMON_SPINNING;
        }
        sample
            .write_payload(sent)
            .send()
            .map_err(PublishError::Send)?;
        // A spinning plant reads the command from shared memory; the wake-up would be a
        // system call per simulated period on the critical path. Realtime mode always wakes
        // the plant (it sleeps between periods).
        if self.fast && self.plant_spinning.get() {
            return Ok(());
        }
        // No listener (no plant yet, or it is gone): the plant reads the newest command when
        // it comes back; nothing to wake.
        let _ = p.command_notifier.notify();
        Ok(())
    }
}

/// A command that could not be published (the loop counts it; the plant then misses one
/// command and holds the previous torque, as when the command arrives late).
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
pub enum PublishError {
    #[error("loaning a command sample: {0:?}")]
    Loan(iceoryx2::port::LoanError),
    #[error("sending a command: {0:?}")]
    Send(iceoryx2::port::SendError),
}
