//! Which received joint states the loop may control on.
//!
//! A sample is *good* when it is valid (protocol, joint count, finite values), comes from the
//! plant session the loop follows, moves the sequence forward, and moves no joint further
//! than the robot can move in the time since the last good sample. Otherwise it is refused
//! with a [`BadStateReason`] and the loop raises `bad_state` (docs/runtime.md, "Joint states
//! the loop refuses"). A sample of another session is neither: it is not used, and it becomes
//! the followed session only when the followed one has been declared lost (a restarted plant).
//!
//! Everything here is `Copy` arithmetic: it runs inside the loop.

use std::fmt;

use armd_core::model::{JVec, JointLimits};
use armd_core::wire::{JointState, WireError};

/// Safety factor on the joint motion allowed between two good samples (see [`jump_bound`]).
pub const JUMP_MARGIN: f64 = 4.0;

/// Joint position change always allowed between two samples, rad (m for prismatic joints):
/// sensor noise and quantisation. An encoder resolves ~1e-5 rad; the plant's noise injection
/// in the tests is 1e-5 rad (1 sigma). 1 mrad is far above both and far below a jump worth
/// refusing (the second plant jumped 0.5 rad).
pub const POSITION_NOISE_FLOOR: f64 = 1e-3;

/// Why a joint state was refused.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum BadStateReason {
    #[default]
    None,
    /// Wrong protocol version, joint count, or a non-finite value.
    Invalid(WireError),
    /// The sequence number or the plant time went backwards within the followed session.
    Backwards {
        seq: u64,
        last_seq: u64,
        t_ns: u64,
        last_t_ns: u64,
    },
    /// Samples of two plant sessions arrive while the followed one is alive: a second plant
    /// publishes on the instance.
    TwoSources { followed: u64, other: u64 },
    /// A joint moved further than the robot can in the time since the last good sample.
    Jump {
        /// 0-based joint index.
        joint: usize,
        delta: f64,
        bound: f64,
        /// Time since the last good sample, s (plus one period of slack).
        elapsed: f64,
    },
}

impl fmt::Display for BadStateReason {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            BadStateReason::None => write!(f, "no reason"),
            BadStateReason::Invalid(e) => write!(f, "{e}"),
            BadStateReason::Backwards {
                seq,
                last_seq,
                t_ns,
                last_t_ns,
            } => write!(
                f,
                "the sample sequence went backwards (seq {seq} at plant time {t_ns} ns after seq \
                 {last_seq} at {last_t_ns} ns)"
            ),
            BadStateReason::TwoSources { followed, other } => write!(
                f,
                "samples of two plants arrive (sessions {followed:016x} and {other:016x}): \
                 another plant publishes on this instance"
            ),
            BadStateReason::Jump {
                joint,
                delta,
                bound,
                elapsed,
            } => write!(
                f,
                "joint {} moved {delta:.4} in {:.1} ms, more than the robot can ({bound:.4})",
                joint + 1,
                elapsed * 1e3
            ),
        }
    }
}

/// What the loop does with a received sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Verdict {
    /// Control on it.
    Good,
    /// Adopt it as the (new) plant: first sample, or a plant returning after `plant_lost`.
    Adopt,
    /// The same sample again (same session and sequence number): counted, not used.
    Duplicate,
    /// Another session while the followed one has not been declared lost: not used (counts as
    /// missing). If the followed session publishes again, two plants are proven.
    Foreign,
    /// Refused: `bad_state`.
    Bad(BadStateReason),
}

/// The largest change of joint `i` the robot can make in `elapsed` seconds, given the
/// velocities measured at both ends and its rated limits:
///
/// `JUMP_MARGIN * (v * elapsed + a * elapsed^2 / 4) + POSITION_NOISE_FLOOR`, with
/// `v = max(|qd_last|, |qd_new|, qd_max)` and `a = qdd_max` (0 when the robot has no rated
/// acceleration).
///
/// Why: with acceleration bounded by `a`, a joint moving from velocity `v0` to `v1` in time
/// `e` covers at most `max(|v0|, |v1|) e + a e^2 / 4` (accelerate, then decelerate). The
/// rated limits are planning limits, not physics (a joint can exceed them falling under
/// gravity on the brake, pushed by a contact, under a clamped torque), so the measured end
/// velocities enter too, and the margin of 4 covers what the end velocities do not show:
/// for `a e^2 / 4` to exceed `3 qd_max e` the velocity would have to change by `12 qd_max`
/// within the interval (36 rad/s on a PUMA 560 base joint within a few milliseconds). At 1 ms
/// from rest the PUMA's base joint may move 13 mrad; a 0.5 rad jump is 38 times that.
pub fn jump_bound(qd_last: f64, qd_new: f64, qd_max: f64, qdd_max: f64, elapsed: f64) -> f64 {
    let v = qd_last.abs().max(qd_new.abs()).max(qd_max);
    let a = if qdd_max.is_finite() { qdd_max } else { 0.0 };
    JUMP_MARGIN * (v * elapsed + 0.25 * a * elapsed * elapsed) + POSITION_NOISE_FLOOR
}

/// The screen's memory: the rated limits and when the last good sample arrived.
#[derive(Clone, Copy, Debug)]
pub struct StateScreen<const N: usize> {
    qd_max: JVec<N>,
    qdd_max: JVec<N>,
    period: f64,
    /// Loop time of the last good (or adopted) sample, ns.
    last_good_t_ns: u64,
    /// A sample of another session arrived since the followed session's last good sample.
    foreign_seen: Option<u64>,
}

impl<const N: usize> StateScreen<N> {
    pub fn new(limits: &JointLimits<N>, period: f64) -> Self {
        Self {
            qd_max: limits.qd_max,
            qdd_max: limits.qdd_max,
            period,
            last_good_t_ns: 0,
            foreign_seen: None,
        }
    }

    /// Judge `s`, received at loop time `t_ns`. `last` is the last good sample and `adopting`
    /// says whether the loop has no plant to follow (none yet, or declared lost): then any
    /// valid sample is adopted.
    pub fn judge(
        &mut self,
        s: &JointState,
        last: &JointState,
        adopting: bool,
        t_ns: u64,
    ) -> Verdict {
        if let Err(e) = s.validate(N) {
            return Verdict::Bad(BadStateReason::Invalid(e));
        }
        if adopting {
            return Verdict::Adopt;
        }
        if s.session != last.session {
            self.foreign_seen = Some(s.session);
            return Verdict::Foreign;
        }
        if let Some(other) = self.foreign_seen {
            return Verdict::Bad(BadStateReason::TwoSources {
                followed: last.session,
                other,
            });
        }
        if s.seq < last.seq || s.t_ns < last.t_ns {
            return Verdict::Bad(BadStateReason::Backwards {
                seq: s.seq,
                last_seq: last.seq,
                t_ns: s.t_ns,
                last_t_ns: last.t_ns,
            });
        }
        if s.seq == last.seq {
            return Verdict::Duplicate;
        }
        // Loop time since the last good sample, plus one period: a free-running plant's newest
        // sample can be up to a period younger than the loop's tick suggests.
        let elapsed = t_ns.saturating_sub(self.last_good_t_ns) as f64 * 1e-9 + self.period;
        for i in 0..N {
            let delta = (s.q[i] - last.q[i]).abs();
            let bound = jump_bound(
                last.qd[i],
                s.qd[i],
                self.qd_max[i],
                self.qdd_max[i],
                elapsed,
            );
            // False for NaN, which refuses (unreachable after validate, but a NaN limit could
            // make the bound NaN).
            let within = delta <= bound;
            if !within {
                return Verdict::Bad(BadStateReason::Jump {
                    joint: i,
                    delta,
                    bound,
                    elapsed,
                });
            }
        }
        Verdict::Good
    }

    /// Another session's sample was seen where `judge` did not see it (a drain that held
    /// samples of two sessions): the next sample of the followed session proves two plants.
    pub fn note_other_session(&mut self, other: u64) {
        self.foreign_seen = Some(other);
    }

    /// `s` was used (good or adopted) at loop time `t_ns`.
    pub fn accepted(&mut self, t_ns: u64) {
        self.last_good_t_ns = t_ns;
        self.foreign_seen = None;
    }
}

/// The latest refusal, shared with the non-real-time thread that logs it
/// (`Shared::bad_state`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BadStateNote {
    /// Samples refused since the daemon started.
    pub count: u64,
    /// Loop cycle of the latest refusal.
    pub cycle: u64,
    /// Sequence number of the refused sample.
    pub seq: u64,
    pub reason: BadStateReason,
    /// The loop controls a plant and holds at its last good state (else: no plant yet).
    pub holding: bool,
}

/// Logs refused joint states from outside the loop: the first refusal at once, then at most
/// one line per `interval` summarising the refusals since.
pub struct BadStateLog {
    robot: String,
    dof: usize,
    logged_count: u64,
    last_log: Option<std::time::Instant>,
    interval: std::time::Duration,
}

impl BadStateLog {
    pub fn new(robot: &str, dof: usize) -> Self {
        Self {
            robot: robot.into(),
            dof,
            logged_count: 0,
            last_log: None,
            interval: std::time::Duration::from_secs(1),
        }
    }

    /// Call regularly with the latest note; returns the line it logged, if any.
    pub fn poll(&mut self, note: &BadStateNote) -> Option<String> {
        if note.count == self.logged_count {
            return None;
        }
        if self.last_log.is_some_and(|t| t.elapsed() < self.interval) {
            return None;
        }
        let new = note.count - self.logged_count;
        let mut line = format!(
            "bad_state: refused the joint state seq {} at cycle {}: {}",
            note.seq, note.cycle, note.reason
        );
        if let BadStateReason::Invalid(WireError::DofMismatch { got, .. }) = note.reason {
            line.push_str(&format!(
                " (this armd controls robot {:?} with {} joints; the plant sends {got})",
                self.robot, self.dof
            ));
        }
        if new > 1 {
            line.push_str(&format!("; {new} refused since the last report"));
        }
        if note.holding {
            line.push_str("; holding at the last good state until `armctl resume`");
        }
        line.push_str(&format!(" ({} refused in total)", note.count));
        tracing::warn!("{line}");
        self.logged_count = note.count;
        self.last_log = Some(std::time::Instant::now());
        Some(line)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use armd_core::model::{puma560, RobotModel};

    fn state(seq: u64, q0: f64) -> JointState {
        let mut s = JointState::zeroed(6);
        s.session = 7;
        s.seq = seq;
        s.t_ns = seq * 1_000_000;
        s.q[0] = q0;
        s
    }

    #[test]
    fn the_bound_at_rest_is_a_dozen_milliradians_per_period_on_the_puma_base() {
        let m = puma560();
        let l = m.limits();
        let b = jump_bound(0.0, 0.0, l.qd_max[0], l.qdd_max[0], 2e-3);
        // 4 * (3 rad/s * 2 ms + 10/4 * 4e-6) + 1e-3
        assert!((b - (4.0 * (3.0 * 2e-3 + 2.5 * 4e-6) + 1e-3)).abs() < 1e-15);
        // A measured velocity above the rating widens it.
        let fast = jump_bound(10.0, 0.0, 3.0, 10.0, 1e-3);
        assert!((fast - (4.0 * (10.0 * 1e-3 + 2.5 * 1e-6) + 1e-3)).abs() < 1e-15);
        // Without a rated acceleration the velocity term alone.
        let no_a = jump_bound(0.0, 0.0, 3.0, f64::INFINITY, 1e-3);
        assert!((no_a - (4.0 * 3.0 * 1e-3 + 1e-3)).abs() < 1e-15);
    }

    #[test]
    fn sequence_rules() {
        let m = puma560();
        let l = m.limits();
        let mut sc = StateScreen::<6>::new(l, 1e-3);
        let last = state(10, 0.0);
        assert_eq!(
            sc.judge(&last, &JointState::zeroed(6), true, 0),
            Verdict::Adopt
        );
        sc.accepted(0);
        assert_eq!(
            sc.judge(&state(11, 1e-3), &last, false, 1_000_000),
            Verdict::Good
        );
        assert_eq!(
            sc.judge(&state(10, 0.0), &last, false, 1_000_000),
            Verdict::Duplicate
        );
        assert!(matches!(
            sc.judge(&state(9, 0.0), &last, false, 1_000_000),
            Verdict::Bad(BadStateReason::Backwards {
                seq: 9,
                last_seq: 10,
                ..
            })
        ));
        assert!(matches!(
            sc.judge(&state(11, 0.5), &last, false, 1_000_000),
            Verdict::Bad(BadStateReason::Jump { joint: 0, .. })
        ));
        // Another session: not used; the followed session publishing again proves two plants.
        let mut other = state(3, 0.5);
        other.session = 9;
        assert_eq!(sc.judge(&other, &last, false, 1_000_000), Verdict::Foreign);
        assert_eq!(
            sc.judge(&state(11, 0.0), &last, false, 2_000_000),
            Verdict::Bad(BadStateReason::TwoSources {
                followed: 7,
                other: 9
            })
        );
        // Declared lost: the other session is adopted (a restarted plant).
        assert_eq!(sc.judge(&other, &last, true, 9_000_000), Verdict::Adopt);
        let mut bad = state(12, f64::NAN);
        bad.session = 7;
        assert_eq!(
            sc.judge(&bad, &last, false, 2_000_000),
            Verdict::Bad(BadStateReason::Invalid(WireError::NonFinite))
        );
    }

    #[test]
    fn the_log_names_both_joint_counts_and_summarises() {
        let mut log = BadStateLog::new("puma560", 6);
        let mut note = BadStateNote {
            count: 1,
            cycle: 5,
            seq: 3,
            reason: BadStateReason::Invalid(WireError::DofMismatch {
                got: 2,
                expected: 6,
            }),
            holding: false,
        };
        assert_eq!(
            log.poll(&note).unwrap(),
            "bad_state: refused the joint state seq 3 at cycle 5: payload carries 2 joints, \
             expected 6 (this armd controls robot \"puma560\" with 6 joints; the plant sends 2) \
             (1 refused in total)"
        );
        assert_eq!(log.poll(&note), None);
        note.count = 40;
        // Within the interval: nothing; after it, one summary.
        assert_eq!(log.poll(&note), None);
        log.last_log = Some(std::time::Instant::now() - std::time::Duration::from_secs(2));
        assert!(log
            .poll(&note)
            .unwrap()
            .contains("; 39 refused since the last report"));
    }
}
