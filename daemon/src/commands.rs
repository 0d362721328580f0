//! Work handed to the loop by non-real-time threads (the control server), and the boxes handed
//! back so that they are freed outside the loop.
//!
//! Two `rtrb` single-producer single-consumer rings: `commands` (server -> loop) and `returns`
//! (loop -> server). The loop pops a command only while `returns` has room, so it never has
//! to drop (free) a box itself: when the server stops draining `returns`, commands wait in
//! their ring instead.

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
}

/// Something the loop no longer needs; the server drops it.
pub enum Returned<const N: usize> {
    Trajectory(Box<Trajectory<N>>),
}

/// The control server's ends.
pub struct ServerEnds<const N: usize> {
    pub commands: rtrb::Producer<LoopCommand<N>>,
    pub returns: rtrb::Consumer<Returned<N>>,
}

impl<const N: usize> ServerEnds<N> {
    /// Send a command; gives it back when the ring is full.
    pub fn send(&mut self, cmd: LoopCommand<N>) -> Result<(), LoopCommand<N>> {
        self.commands
            .push(cmd)
            .map_err(|rtrb::PushError::Full(c)| c)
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
    pub commands: rtrb::Consumer<LoopCommand<N>>,
    pub returns: rtrb::Producer<Returned<N>>,
}

impl<const N: usize> LoopEnds<N> {
    /// The next command, if any, and only while a returned box is guaranteed to fit.
    pub fn next_command(&mut self) -> Option<LoopCommand<N>> {
        if self.returns.slots() == 0 {
            return None;
        }
        self.commands.pop().ok()
    }

    /// Hand a box back. `next_command` guaranteed room; should the server have vanished the box is
    /// leaked rather than freed inside the loop.
    pub fn give_back(&mut self, r: Returned<N>) {
        if let Err(rtrb::PushError::Full(r)) = self.returns.push(r) {
            std::mem::forget(r);
        }
    }
}

/// Both rings, `capacity` entries each.
pub fn command_channel<const N: usize>(capacity: usize) -> (ServerEnds<N>, LoopEnds<N>) {
    let (cp, cc) = rtrb::RingBuffer::new(capacity);
    let (rp, rc) = rtrb::RingBuffer::new(capacity);
    (
        ServerEnds {
            commands: cp,
            returns: rc,
        },
        LoopEnds {
            commands: cc,
            returns: rp,
        },
    )
}
