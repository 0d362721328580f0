//! The torque guard: the last check before a torque leaves the daemon.
//!
//! 1. Non-finite (NaN/inf) controller output -> the cycle reports a fault; the loop then
//!    switches to a fault hold (the caller recomputes with the hold controller).
//! 2. Clamp every joint to `[-tau_max, tau_max]`.
//! 3. Rate limit: `|tau_k - tau_{k-1}| <= tau_rate_max * period` per joint.
//!
//! Limits that are not numbers (or negative) count as 0: the guard then lets no torque (or
//! no torque change) through rather than none of its checks (`v > NaN` is false, so a NaN
//! limit used to disable the clamp). The daemon refuses such limits in its config; this is
//! the last line behind that.

use armd_core::model::JVec;

use crate::control_loop::wrench_guard::WrenchGuard;

/// What the guard did to one torque.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct GuardReport {
    pub non_finite: bool,
    pub clamped: bool,
    pub rate_limited: bool,
}

#[derive(Clone, Copy, Debug)]
pub struct TorqueGuard<const N: usize> {
    tau_max: JVec<N>,
    /// Largest change per cycle, N m.
    step_max: JVec<N>,
    previous: JVec<N>,
    /// Whether `previous` holds a torque actually sent (the first command is not rate-limited
    /// against zero, since the plant may already be holding the arm).
    primed: bool,
    /// The limit on the measured wrench and its compliant stop (`[guard] wrench_max`), if set.
    wrench: Option<WrenchGuard<N>>,
}

impl<const N: usize> TorqueGuard<N> {
    pub fn new(tau_max: JVec<N>, tau_rate_max: JVec<N>, period: f64) -> Self {
        // NaN or negative: 0 (see the module docs).
        let at_least_zero = |v: f64| if v >= 0.0 { v } else { 0.0 };
        Self {
            tau_max: tau_max.map(at_least_zero),
            step_max: (tau_rate_max * period).map(at_least_zero),
            previous: JVec::zeros(),
            primed: false,
            wrench: None,
        }
    }

    /// The same guard with a wrench limit (the loop enters its compliant stop when the
    /// measured wrench exceeds it).
    pub fn with_wrench_guard(mut self, wrench: Option<WrenchGuard<N>>) -> Self {
        self.wrench = wrench;
        self
    }

    /// The wrench limit, if one is configured.
    pub fn wrench_guard(&self) -> Option<&WrenchGuard<N>> {
        self.wrench.as_ref()
    }

    /// The previous torque sent.
    pub fn previous(&self) -> &JVec<N> {
        &self.previous
    }

    /// Forget the previous torque: the next command is clamped but not rate-limited (used
    /// when a plant (re)appears and nothing has been applied to it yet).
    pub fn unprime(&mut self) {
        self.primed = false;
    }

    /// Check `tau`; returns the torque to send. A non-finite input returns the previous torque
    /// (clamped) and sets `non_finite`; the caller decides what to do next.
    pub fn apply(&mut self, tau: &JVec<N>) -> (JVec<N>, GuardReport) {
        let mut report = GuardReport::default();
        if tau.iter().any(|v| !v.is_finite()) {
            report.non_finite = true;
            return (self.previous, report);
        }
        let mut out = *tau;
        for i in 0..N {
            let m = self.tau_max[i];
            if !(out[i] >= -m && out[i] <= m) {
                out[i] = if out[i] > m { m } else { -m };
                report.clamped = true;
            }
            if self.primed {
                let lo = self.previous[i] - self.step_max[i];
                let hi = self.previous[i] + self.step_max[i];
                if !(out[i] >= lo && out[i] <= hi) {
                    out[i] = if out[i] > hi { hi } else { lo };
                    report.rate_limited = true;
                }
            }
        }
        self.previous = out;
        self.primed = true;
        (out, report)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn guard() -> TorqueGuard<2> {
        TorqueGuard::new(
            JVec::<2>::new(10.0, 5.0),
            JVec::<2>::new(1000.0, 1000.0),
            1e-3,
        )
    }

    #[test]
    fn clamps_to_limits() {
        let mut g = guard();
        let (t, r) = g.apply(&JVec::<2>::new(50.0, -50.0));
        assert_eq!(t, JVec::<2>::new(10.0, -5.0));
        assert!(r.clamped && !r.rate_limited);
    }

    #[test]
    fn rate_limits_after_the_first_command() {
        let mut g = guard();
        g.apply(&JVec::<2>::new(0.0, 0.0));
        let (t, r) = g.apply(&JVec::<2>::new(3.0, -0.5));
        assert_eq!(t, JVec::<2>::new(1.0, -0.5));
        assert!(r.rate_limited && !r.clamped);
    }

    #[test]
    fn regression_nan_torque_limits_let_no_torque_through() {
        // `out > NaN` and `out < -NaN` are both false: the clamp used to pass everything.
        let mut g = TorqueGuard::new(
            JVec::<2>::new(f64::NAN, -3.0),
            JVec::<2>::new(f64::NAN, 1000.0),
            1e-3,
        );
        let (t, r) = g.apply(&JVec::<2>::new(50.0, -50.0));
        assert_eq!(t, JVec::<2>::new(0.0, 0.0));
        assert!(r.clamped);
        // A NaN rate limit freezes the torque instead of letting any change through.
        let mut g = TorqueGuard::new(
            JVec::<2>::new(10.0, 10.0),
            JVec::<2>::new(f64::NAN, 1000.0),
            1e-3,
        );
        g.apply(&JVec::<2>::new(2.0, 2.0));
        let (t, r) = g.apply(&JVec::<2>::new(8.0, 2.5));
        assert_eq!(t, JVec::<2>::new(2.0, 2.5));
        assert!(r.rate_limited && !r.clamped);
    }

    #[test]
    fn non_finite_keeps_the_previous_torque() {
        let mut g = guard();
        g.apply(&JVec::<2>::new(2.0, 1.0));
        let (t, r) = g.apply(&JVec::<2>::new(f64::NAN, 0.0));
        assert!(r.non_finite);
        assert_eq!(t, JVec::<2>::new(2.0, 1.0));
        let (_, r) = g.apply(&JVec::<2>::new(f64::INFINITY, 0.0));
        assert!(r.non_finite);
    }
}
