//! Submitted trajectories run on a tracking controller.
//!
//! The default controller, `hold`, is a PD about the reference: it follows a trajectory with a
//! lag and Coulomb friction leaves it short of the goal (a 0.3 rad PUMA 560 move ended 0.037
//! rad away, `aborted (goal_tolerance)`, issue 9 §6). So when a trajectory starts and the
//! active controller does not track trajectories (`Controller::tracks_trajectories`), the loop
//! switches bumplessly to the configured tracking controller (`[controllers] tracking`,
//! default `joint`) for that trajectory, and back to the controller it came from when the
//! trajectory ends (succeeded, aborted, cancelled), holding at the measured position. Both
//! switches are ordinary switches: the new controller is reset at the measured state and the
//! cycle record carries its index and the reset flag, so `armctl replay --verify` re-runs
//! them. A switch the user asks for while such a trajectory runs is respected: the loop then
//! does not switch back when it ends. The tracking controller is designated when the table is
//! built (`armd_core::control::registry::select_tracking_controller`).

/// The loop's memory of the automatic switch. Plain data, used inside the loop.
#[derive(Clone, Copy, Debug, Default)]
pub struct TrackingSwitch {
    /// The configured tracking controller (None: trajectories run on the active controller).
    tracking: Option<usize>,
    /// The controller to return to when the trajectory ends (Some: the loop switched itself).
    return_to: Option<usize>,
    /// The trajectory the decision was taken for (a user's switch during it stands).
    decided: Option<u64>,
}

impl TrackingSwitch {
    pub fn new(tracking: Option<usize>) -> Self {
        Self {
            tracking,
            return_to: None,
            decided: None,
        }
    }

    /// The switch to make this cycle, if any, given the executing trajectory's id, the
    /// active controller and whether it tracks trajectories. Called on cycles with a fresh
    /// state, after the commands of the cycle were applied.
    pub fn decide(
        &mut self,
        executing: Option<u64>,
        active: usize,
        active_tracks: bool,
    ) -> Option<usize> {
        match executing {
            Some(id) if self.decided != Some(id) => {
                self.decided = Some(id);
                match self.tracking {
                    Some(t) if !active_tracks && t != active => {
                        // A preempting trajectory keeps the original controller to return to.
                        self.return_to.get_or_insert(active);
                        Some(t)
                    }
                    _ => None,
                }
            }
            Some(_) => None,
            None => {
                self.decided = None;
                self.return_to.take()
            }
        }
    }

    /// The user switched controllers: their choice stands (no switch back).
    pub fn manual_switch(&mut self) {
        self.return_to = None;
    }

    /// The loop switched to the fault-hold controller: nothing to return to.
    pub fn forced_hold(&mut self) {
        self.return_to = None;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const HOLD: usize = 0;
    const JOINT: usize = 1;

    #[test]
    fn switches_for_the_trajectory_and_back() {
        let mut s = TrackingSwitch::new(Some(JOINT));
        assert_eq!(s.decide(None, HOLD, false), None);
        assert_eq!(s.decide(Some(4), HOLD, false), Some(JOINT));
        assert_eq!(s.decide(Some(4), JOINT, true), None);
        // Preempted by another trajectory: stays on the tracking controller.
        assert_eq!(s.decide(Some(5), JOINT, true), None);
        assert_eq!(s.decide(None, JOINT, true), Some(HOLD));
        assert_eq!(s.decide(None, HOLD, false), None);
        // A trajectory under a tracking controller: nothing to do, nothing to return to.
        assert_eq!(s.decide(Some(6), JOINT, true), None);
        assert_eq!(s.decide(None, JOINT, true), None);
    }

    #[test]
    fn a_user_switch_during_the_trajectory_stands() {
        let mut s = TrackingSwitch::new(Some(JOINT));
        assert_eq!(s.decide(Some(1), HOLD, false), Some(JOINT));
        s.manual_switch();
        // The user chose hold for the rest of trajectory 1.
        assert_eq!(s.decide(Some(1), HOLD, false), None);
        assert_eq!(s.decide(None, HOLD, false), None);
        // The next trajectory is decided afresh (even with a reused id).
        assert_eq!(s.decide(Some(1), HOLD, false), Some(JOINT));
    }

    #[test]
    fn off_when_not_configured() {
        let mut s = TrackingSwitch::new(None);
        assert_eq!(s.decide(Some(1), HOLD, false), None);
        assert_eq!(s.decide(None, HOLD, false), None);
    }
}
