//! Work handed to the loop by non-real-time threads (the control server and the safety server),
//! and the boxes handed back so that they are freed outside the loop.
//!
//! Two `rtrb` single-producer single-consumer rings: `commands` (servers -> loop) and `returns`
//! (loop -> control server). The two producing threads share the command ring's producer
//! behind a mutex ([`CommandSender`]): only non-real-time threads ever take it, for the few
//! nanoseconds of a push, and the loop's end stays lock-free. One ring keeps the order in which
//! commands were issued (a hold issued after a trajectory was handed over is applied after it).
//!
//! Safety commands (hold, cancel, resume) have slots of their own: other commands may not use
//! the last [`CommandSender::reserve`] slots, so a flood of submissions or controller switches
//! cannot make a hold wait for room. A hold or a cancel also bumps the *stop generation*:
//! the control server hands a validated trajectory over only if no hold or cancel was issued
//! since the submission arrived ([`CommandSender::execute_if_current`], under the same lock, so
//! that no hold can slip in between the check and the push).
//!
//! The loop pops every command it finds (no gating on room in `returns`): a box it must give
//! back while the control server has stopped draining `returns` is leaked rather than freed in
//! the loop. Such a server has stopped; hold and cancel must not wait for it.

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};

use armd_core::trajectory::Trajectory;

/// A request for the loop. Built (and validated) outside the loop; moving it through the ring
/// is a pointer copy.
pub enum LoopCommand<const N: usize> {
    /// Execute this trajectory now, preempting any running one. `t = 0` of the trajectory is
    /// the cycle that takes the command.
    Execute(Box<Trajectory<N>>),
    /// Pause the running trajectory: decelerate along the path and wait on it (see
    /// `armd_core::trajectory::Executor`).
    Hold,
    /// Cancel the running trajectory: decelerate along the path, stop, hold there.
    Cancel,
    /// Continue a paused trajectory; after a fault hold: clear latched faults, re-anchor at the
    /// measured position.
    Resume,
    /// New trajectory-executor settings (`[executor]` of the config; sent once by the control
    /// server at start). `Copy` data, nothing to free.
    ConfigureExecutor(armd_core::trajectory::ExecutorConfig),
    /// Make controller `index` (in the daemon's table) active, bumplessly.
    SwitchController(usize),
    /// Replace the point obstacles of every controller with an obstacle subtask (issue 13;
    /// checked by the control server). `Copy` data, nothing to free.
    SetObstacles(armd_core::wire::ObstacleSet),
}

impl<const N: usize> LoopCommand<N> {
    /// Hold, cancel and resume: may use the reserved slots.
    pub fn is_safety(&self) -> bool {
        matches!(
            self,
            LoopCommand::Hold | LoopCommand::Cancel | LoopCommand::Resume
        )
    }

    fn stop_kind(&self) -> Option<StopKind> {
        match self {
            LoopCommand::Hold => Some(StopKind::Hold),
            LoopCommand::Cancel => Some(StopKind::Cancel),
            _ => None,
        }
    }
}

/// What stopped the motion last (and supersedes submissions still being validated).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StopKind {
    Hold,
    Cancel,
}

impl StopKind {
    pub fn name(self) -> &'static str {
        match self {
            StopKind::Hold => "hold",
            StopKind::Cancel => "cancel",
        }
    }
}

/// Something the loop no longer needs; the server drops it.
pub enum Returned<const N: usize> {
    Trajectory(Box<Trajectory<N>>),
}

/// A command with the number it was issued under (1, 2, ... in issue order).
struct Stamped<const N: usize> {
    stamp: u64,
    command: LoopCommand<N>,
}

/// Why a command was not handed to the loop. Carries the command back (a trajectory must be
/// freed by the caller, outside the loop). Large (a `LoopCommand` holds an obstacle set inline,
/// 264 B) on purpose: boxing the set would make the loop free memory when it takes it.
pub enum SendError<const N: usize> {
    /// No room in the ring (for a non-safety command: none outside the reserved slots).
    Full(LoopCommand<N>),
    /// A hold or cancel was issued after the submission arrived.
    Superseded(LoopCommand<N>, StopKind),
}

impl<const N: usize> SendError<N> {
    pub fn into_command(self) -> LoopCommand<N> {
        match self {
            SendError::Full(c) | SendError::Superseded(c, _) => c,
        }
    }
}

struct SenderState<const N: usize> {
    producer: rtrb::Producer<Stamped<N>>,
    next_stamp: u64,
    stop_generation: u64,
    last_stop: Option<StopKind>,
}

/// The producing end of the command ring, shared by the control server and the safety server.
pub struct CommandSender<const N: usize> {
    state: Arc<Mutex<SenderState<N>>>,
    /// Stamp of the newest command the loop has taken (0 = none yet).
    taken: Arc<AtomicU64>,
    reserve: usize,
}

impl<const N: usize> Clone for CommandSender<N> {
    fn clone(&self) -> Self {
        Self {
            state: self.state.clone(),
            taken: self.taken.clone(),
            reserve: self.reserve,
        }
    }
}

impl<const N: usize> CommandSender<N> {
    fn lock(&self) -> MutexGuard<'_, SenderState<N>> {
        // A panicking holder cannot leave the ring inconsistent (a push is one call).
        self.state.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Slots kept for safety commands.
    pub fn reserve(&self) -> usize {
        self.reserve
    }

    #[allow(clippy::result_large_err)] // see SendError: the command comes back by value
    fn push(
        state: &mut SenderState<N>,
        reserve: usize,
        command: LoopCommand<N>,
    ) -> Result<u64, SendError<N>> {
        let needed = if command.is_safety() { 1 } else { reserve + 1 };
        if state.producer.slots() < needed {
            return Err(SendError::Full(command));
        }
        if let Some(kind) = command.stop_kind() {
            state.stop_generation += 1;
            state.last_stop = Some(kind);
        }
        state.next_stamp += 1;
        let stamp = state.next_stamp;
        match state.producer.push(Stamped { stamp, command }) {
            Ok(()) => Ok(stamp),
            // Cannot happen (room checked under the lock, one producer).
            Err(rtrb::PushError::Full(s)) => Err(SendError::Full(s.command)),
        }
    }

    /// Issue `command`; returns its stamp (see [`CommandSender::taken`]). Hold and cancel bump
    /// the stop generation.
    #[allow(clippy::result_large_err)] // see SendError: the command comes back by value
    pub fn send(&self, command: LoopCommand<N>) -> Result<u64, SendError<N>> {
        let mut state = self.lock();
        Self::push(&mut state, self.reserve, command)
    }

    /// Hand a validated trajectory to the loop unless a hold or cancel was issued since
    /// `generation` was read ([`CommandSender::stop_generation`] when the submission arrived).
    #[allow(clippy::result_large_err)] // see SendError: the command comes back by value
    pub fn execute_if_current(
        &self,
        traj: Box<Trajectory<N>>,
        generation: u64,
    ) -> Result<u64, SendError<N>> {
        let mut state = self.lock();
        if state.stop_generation != generation {
            let kind = state.last_stop.unwrap_or(StopKind::Hold);
            return Err(SendError::Superseded(LoopCommand::Execute(traj), kind));
        }
        Self::push(&mut state, self.reserve, LoopCommand::Execute(traj))
    }

    /// The number of holds and cancels issued so far, and the kind of the last one.
    pub fn stop_generation(&self) -> (u64, Option<StopKind>) {
        let state = self.lock();
        (state.stop_generation, state.last_stop)
    }

    /// Stamp of the newest command the loop has taken: a command with stamp `s` has been
    /// applied by the loop once `taken() >= s`.
    pub fn taken(&self) -> u64 {
        self.taken.load(Ordering::Acquire)
    }
}

/// The control server's ends.
pub struct ServerEnds<const N: usize> {
    pub commands: CommandSender<N>,
    pub returns: rtrb::Consumer<Returned<N>>,
}

impl<const N: usize> ServerEnds<N> {
    /// Send a command; gives it back when the ring is full (or, for a trajectory, when a hold
    /// or cancel was issued meanwhile: never for this plain form, which does not check).
    #[allow(clippy::result_large_err)] // see SendError: the command comes back by value
    pub fn send(&mut self, cmd: LoopCommand<N>) -> Result<(), LoopCommand<N>> {
        self.commands
            .send(cmd)
            .map(|_| ())
            .map_err(SendError::into_command)
    }

    /// Free whatever the loop handed back. Call regularly (every request and on a timer).
    pub fn collect_returns(&mut self) -> usize {
        let mut n = 0;
        while let Ok(r) = self.returns.pop() {
            drop(r);
            n += 1;
        }
        n
    }
}

/// The loop's ends.
pub struct LoopEnds<const N: usize> {
    commands: rtrb::Consumer<Stamped<N>>,
    returns: rtrb::Producer<Returned<N>>,
    taken: Arc<AtomicU64>,
}

impl<const N: usize> LoopEnds<N> {
    /// The next command, in issue order. The caller applies it in the same cycle; its stamp is
    /// published as taken (lock-free, allocation-free).
    pub fn next_command(&mut self) -> Option<LoopCommand<N>> {
        let s = self.commands.pop().ok()?;
        self.taken.store(s.stamp, Ordering::Release);
        Some(s.command)
    }

    /// Hand a box back. Should the server have stopped draining, the box is leaked rather than
    /// freed inside the loop.
    pub fn give_back(&mut self, r: Returned<N>) {
        if let Err(rtrb::PushError::Full(r)) = self.returns.push(r) {
            std::mem::forget(r);
        }
    }
}

/// Both rings, `capacity` entries each; `min(8, capacity / 2)` command slots are reserved
/// for safety commands.
pub fn command_channel<const N: usize>(capacity: usize) -> (ServerEnds<N>, LoopEnds<N>) {
    let (cp, cc) = rtrb::RingBuffer::new(capacity);
    let (rp, rc) = rtrb::RingBuffer::new(capacity);
    let taken = Arc::new(AtomicU64::new(0));
    let sender = CommandSender {
        state: Arc::new(Mutex::new(SenderState {
            producer: cp,
            next_stamp: 0,
            stop_generation: 0,
            last_stop: None,
        })),
        taken: taken.clone(),
        reserve: (capacity / 2).min(8),
    };
    (
        ServerEnds {
            commands: sender,
            returns: rc,
        },
        LoopEnds {
            commands: cc,
            returns: rp,
            taken,
        },
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use armd_core::model::JVec;

    fn traj() -> Box<Trajectory<2>> {
        Box::new(Trajectory::hold(1, JVec::<2>::zeros()))
    }

    #[test]
    fn safety_commands_have_reserved_slots() {
        let (server, mut ends) = command_channel::<2>(8);
        assert_eq!(server.commands.reserve(), 4);
        for i in 0..4 {
            assert!(
                server
                    .commands
                    .send(LoopCommand::SwitchController(i))
                    .is_ok(),
                "{i}"
            );
        }
        // The other slots are reserved: a switch is refused, a hold is not.
        assert!(matches!(
            server.commands.send(LoopCommand::SwitchController(9)),
            Err(SendError::Full(_))
        ));
        assert!(server.commands.send(LoopCommand::Hold).is_ok());
        // Issue order is kept.
        for i in 0..4 {
            assert!(
                matches!(ends.next_command(), Some(LoopCommand::SwitchController(j)) if j == i)
            );
        }
        assert!(matches!(ends.next_command(), Some(LoopCommand::Hold)));
        assert!(ends.next_command().is_none());
    }

    #[test]
    fn a_hold_supersedes_a_submission_that_arrived_before_it() {
        let (server, mut ends) = command_channel::<2>(8);
        let (g0, _) = server.commands.stop_generation();
        let hold = server.commands.send(LoopCommand::Hold).ok().unwrap();
        assert!(matches!(
            server.commands.execute_if_current(traj(), g0),
            Err(SendError::Superseded(
                LoopCommand::Execute(_),
                StopKind::Hold
            ))
        ));
        // Resume does not supersede.
        let (g1, last) = server.commands.stop_generation();
        assert_eq!(last, Some(StopKind::Hold));
        server.commands.send(LoopCommand::Resume).ok().unwrap();
        let exec = server.commands.execute_if_current(traj(), g1).ok().unwrap();
        assert!(exec > hold);
        assert_eq!(server.commands.taken(), 0);
        assert!(matches!(ends.next_command(), Some(LoopCommand::Hold)));
        assert_eq!(server.commands.taken(), hold);
        assert!(matches!(ends.next_command(), Some(LoopCommand::Resume)));
        assert!(matches!(ends.next_command(), Some(LoopCommand::Execute(_))));
        assert_eq!(server.commands.taken(), exec);
    }
}
