//! The wrench guard (`[guard] wrench_max`): a limit on the measured end-effector wrench and the
//! compliant stop the loop enters when it is exceeded.
//!
//! The measured wrench is the force sensor's `[f; n]` in the base frame (`JointState::wrench`:
//! what the environment, e.g. a patient, applies to the end effector). The guard trips when
//! `‖f‖ > force_max` or `‖n‖ > moment_max`; a wrench that is not a number trips it too (the
//! comparisons are written so that NaN fails them).
//!
//! The compliant stop is `τ = ĝ(q) − D q̇`: gravity compensation by the daemon's model and
//! joint damping `D` (N m s/rad), no stiffness. The arm then yields to the load instead of
//! resisting it (a rigid hold would push back on the person with the controller's full
//! stiffness), and the damping bounds how fast it yields (`q̇ ≈ D⁻¹ Jᵀ w` at steady state).
//!
//! Release: `armctl resume` clears the stop only when the measured wrench is at most
//! [`RELEASE_FRACTION`] of both limits. The margin keeps sensor noise at the threshold from
//! re-tripping the guard in the very next cycle (a stop / resume chatter); the release is
//! never automatic, because a rehabilitation robot must not stiffen again on its own while
//! someone is still in contact with it: the operator decides.

use armd_core::model::{JVec, RobotModel};
use nalgebra::Vector6;

/// Fraction of `force_max` and `moment_max` the measured wrench must be back under for a
/// resume to release the compliant stop.
pub const RELEASE_FRACTION: f64 = 0.8;

/// Limits and stop damping of the wrench guard, resolved for one robot.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WrenchGuard<const N: usize> {
    /// Largest end-effector force magnitude, N.
    pub force_max: f64,
    /// Largest end-effector moment magnitude, N m.
    pub moment_max: f64,
    /// Joint damping of the compliant stop, N m s/rad.
    pub damping: JVec<N>,
}

/// Force and moment magnitudes of a wrench `[f; n]`, N and N m.
pub fn wrench_magnitudes(w: &Vector6<f64>) -> (f64, f64) {
    (w.fixed_rows::<3>(0).norm(), w.fixed_rows::<3>(3).norm())
}

impl<const N: usize> WrenchGuard<N> {
    /// Whether `w` exceeds a limit (a non-finite wrench counts as exceeding).
    pub fn exceeded(&self, w: &Vector6<f64>) -> bool {
        let (f, n) = wrench_magnitudes(w);
        !(f <= self.force_max && n <= self.moment_max)
    }

    /// Whether `w` is back under the release level ([`RELEASE_FRACTION`] of both limits).
    pub fn released(&self, w: &Vector6<f64>) -> bool {
        let (f, n) = wrench_magnitudes(w);
        f <= RELEASE_FRACTION * self.force_max && n <= RELEASE_FRACTION * self.moment_max
    }

    /// The compliant stop's torque at `(q, q̇)`: `ĝ(q) − D q̇`, N m.
    pub fn stop_torque(&self, model: &dyn RobotModel<N>, q: &JVec<N>, qd: &JVec<N>) -> JVec<N> {
        model.gravity(q) - self.damping.component_mul(qd)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use armd_core::model::{puma560, PUMA560_DEFAULT_POSE};

    fn guard() -> WrenchGuard<6> {
        WrenchGuard {
            force_max: 40.0,
            moment_max: 5.0,
            damping: JVec::<6>::from([40.0, 60.0, 40.0, 4.0, 4.0, 4.0]),
        }
    }

    fn w(f: [f64; 3], n: [f64; 3]) -> Vector6<f64> {
        Vector6::new(f[0], f[1], f[2], n[0], n[1], n[2])
    }

    #[test]
    fn trips_on_the_force_or_the_moment_magnitude() {
        let g = guard();
        assert!(!g.exceeded(&w([0.0, 0.0, -40.0], [0.0; 3])));
        // |(30, 0, -30)| = 42.4 N: over, although no component is.
        assert!(g.exceeded(&w([30.0, 0.0, -30.0], [0.0; 3])));
        assert!(!g.exceeded(&w([0.0; 3], [3.0, 4.0, 0.0])));
        assert!(g.exceeded(&w([0.0; 3], [3.0, 4.0, 0.1])));
    }

    #[test]
    fn regression_a_nan_wrench_trips_the_guard() {
        // `f > max` is false for NaN: written that way the guard would never trip on a broken
        // sensor.
        let g = guard();
        assert!(g.exceeded(&w([f64::NAN, 0.0, 0.0], [0.0; 3])));
        assert!(g.exceeded(&w([0.0; 3], [0.0, f64::INFINITY, 0.0])));
        assert!(!g.released(&w([f64::NAN, 0.0, 0.0], [0.0; 3])));
    }

    #[test]
    fn releases_only_under_the_release_fraction_of_both_limits() {
        let g = guard();
        assert!(g.released(&w([0.0, 0.0, -32.0], [0.0, 0.0, 4.0])));
        // Under the limit but inside the band: not released.
        assert!(!g.released(&w([0.0, 0.0, -33.0], [0.0; 3])));
        assert!(!g.released(&w([0.0; 3], [0.0, 0.0, 4.1])));
    }

    #[test]
    fn the_stop_torque_is_gravity_and_damping_without_stiffness() {
        let model = puma560();
        let g = guard();
        let q = JVec::<6>::from(PUMA560_DEFAULT_POSE);
        // At rest: exactly gravity compensation, wherever the arm is (no pull to a position).
        assert_eq!(g.stop_torque(&model, &q, &JVec::zeros()), model.gravity(&q));
        let q2 = q + JVec::<6>::repeat(0.3);
        assert_eq!(
            g.stop_torque(&model, &q2, &JVec::zeros()),
            model.gravity(&q2)
        );
        // Moving: damping opposes the velocity, per joint, with the configured gain.
        let qd = JVec::<6>::from([0.1, -0.2, 0.0, 1.0, 0.0, -1.0]);
        let tau = g.stop_torque(&model, &q, &qd) - model.gravity(&q);
        let expected = JVec::<6>::from([-4.0, 12.0, 0.0, -4.0, 0.0, 4.0]);
        assert!((tau - expected).amax() < 1e-12, "{tau}");
    }
}
