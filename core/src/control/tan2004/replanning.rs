//! Replanning at the switches of the hybrid controller (Tan, Xi & Wang 2004, end of
//! Section 3).
//!
//! - Into joint level ([`JointReplan`]): the task target `x_d` becomes a joint target by
//!   damped-least-squares inverse kinematics, `dq = w1 (w1 JᵀJ + w2 I)⁻¹ Jᵀ dx` (the optimum
//!   of `min w1 |dx - J dq|² + w2 |dq|²`, Nakamura & Hanafusa 1986), iterated from the
//!   measured configuration because one linearised step is only good for small `dx`. The
//!   joint motion is then time-parameterised per joint as the time-optimal
//!   acceleration-limited profile (accelerate, cruise, decelerate) that *starts at the joint
//!   velocity held before the switch* and ends at rest, within fractions of the joint
//!   velocity and acceleration limits. The profile is analytic: a few numbers per joint,
//!   stored inline, sampled without allocation.
//! - Back to task level ([`TaskReturn`]): the task reference restarts at `x_d = h(q_d)` with
//!   velocity `J(q_d) q̇_d` (task velocity continuity) and is blended onto the trajectory's
//!   own reference with a cubic Hermite offset that vanishes, with its rate, after a blend
//!   time.

use super::task_computed_torque::pose_error;
use crate::control::{JointReference, TaskReference};
use crate::model::{JMat, JVec, JointLimits, RobotModel};
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3, Vector6};

/// Damped-least-squares inverse kinematics towards `target`, starting at `q0`, clamped to
/// the position limits. Each step is the paper's `dq = w1 (w1 JᵀJ + w2 I)⁻¹ Jᵀ dx`; the first
/// uses the given `w2`, later ones follow a Levenberg–Marquardt schedule (a step that lowers
/// the error is kept and the damping divided by 3, down to `w2·1e-6`; one that does not is
/// rejected and the damping multiplied by 4), because with a fixed `w2 = 1` convergence near
/// a singularity takes thousands of iterations. For an unreachable target this converges to
/// the closest reachable pose (for the PUMA's boundary: the stretched arm pointing at it).
/// Stops after `iterations` steps or once a kept step is shorter than `tolerance`.
pub fn dls_inverse_kinematics<const N: usize>(
    model: &dyn RobotModel<N>,
    q0: &JVec<N>,
    target: &Isometry3<f64>,
    w1: f64,
    w2: f64,
    iterations: u32,
    tolerance: f64,
) -> JVec<N> {
    let limits = model.limits();
    let mut q = *q0;
    let mut dx = pose_error(target, &model.fk(&q));
    let mut err = dx.norm_squared();
    let mut jac = model.jacobian(&q);
    let mut damping = w2;
    let (floor, ceiling) = (w2 * 1e-6, w2 * 1e6);
    for _ in 0..iterations {
        if err < 1e-24 {
            break;
        }
        let normal = jac.transpose() * jac * w1 + JMat::<N>::identity() * damping;
        let Some(chol) = normal.cholesky() else { break };
        let dq = chol.solve(&(jac.transpose() * dx)) * w1;
        let q_new = (q + dq).sup(&limits.q_min).inf(&limits.q_max);
        let dx_new = pose_error(target, &model.fk(&q_new));
        let err_new = dx_new.norm_squared();
        if err_new < err {
            let step = (q_new - q).norm();
            q = q_new;
            dx = dx_new;
            err = err_new;
            jac = model.jacobian(&q);
            damping = (damping / 3.0).max(floor);
            if step < tolerance {
                break;
            }
        } else {
            damping *= 4.0;
            if damping > ceiling {
                break;
            }
        }
    }
    q
}

/// One joint's time-optimal rest-to-target motion from an initial velocity, under
/// `|v| ≤ v_max`, `|a| ≤ a_max`: constant acceleration `a1` until `t1` (reaching the peak
/// velocity), cruise until `t2`, decelerate at `a_max` until `t3`, then rest at the target.
/// All quantities in the direction-normalised frame (`dir` = ±1).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct JointProfile {
    start: f64,
    dir: f64,
    v0: f64,
    a1: f64,
    peak: f64,
    a_max: f64,
    t1: f64,
    t2: f64,
    t3: f64,
    target: f64,
}

impl JointProfile {
    /// Plan from position `p0` and velocity `v0` to rest at `p1`. Limits must be finite and
    /// positive.
    pub fn plan(p0: f64, v0: f64, p1: f64, v_max: f64, a_max: f64) -> Self {
        let distance = p1 - p0;
        let stop = v0 * v0.abs() / (2.0 * a_max);
        let remaining = distance - stop;
        let dir = if remaining > 0.0 {
            1.0
        } else if remaining < 0.0 {
            -1.0
        } else if v0 >= 0.0 {
            1.0
        } else {
            -1.0
        };
        let d = dir * distance; // >= stopping distance in this frame
        let v0n = dir * v0;
        let free_peak = (a_max * d + 0.5 * v0n * v0n).max(0.0).sqrt();
        let peak = free_peak.min(v_max);
        let a1 = if peak >= v0n { a_max } else { -a_max };
        let t1 = (peak - v0n) / a1;
        let d1 = (peak * peak - v0n * v0n) / (2.0 * a1);
        let d3 = peak * peak / (2.0 * a_max);
        // Cruise time; a vanishing peak means the motion is a pure stop (no cruise).
        let cruise = if peak > 1e-12 {
            ((d - d1 - d3) / peak).max(0.0)
        } else {
            0.0
        };
        let t2 = t1 + cruise;
        let t3 = t2 + peak / a_max;
        Self {
            start: p0,
            dir,
            v0: v0n,
            a1,
            peak,
            a_max,
            t1,
            t2,
            t3,
            target: p1,
        }
    }

    /// Duration of the motion, s.
    pub fn duration(&self) -> f64 {
        self.t3
    }

    /// `(position, velocity, acceleration)` at `t` seconds after the start.
    pub fn sample(&self, t: f64) -> (f64, f64, f64) {
        let t = t.max(0.0);
        let (p, v, a) = if t <= self.t1 {
            (
                self.v0 * t + 0.5 * self.a1 * t * t,
                self.v0 + self.a1 * t,
                self.a1,
            )
        } else {
            let p1 = self.v0 * self.t1 + 0.5 * self.a1 * self.t1 * self.t1;
            if t <= self.t2 {
                (p1 + self.peak * (t - self.t1), self.peak, 0.0)
            } else if t < self.t3 {
                let p2 = p1 + self.peak * (self.t2 - self.t1);
                let s = t - self.t2;
                (
                    p2 + self.peak * s - 0.5 * self.a_max * s * s,
                    self.peak - self.a_max * s,
                    -self.a_max,
                )
            } else {
                return (self.target, 0.0, 0.0);
            }
        };
        (self.start + self.dir * p, self.dir * v, self.dir * a)
    }
}

/// A replanned joint-space motion, started at time `t0`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointReplan<const N: usize> {
    pub t0: f64,
    pub target: JVec<N>,
    profiles: [JointProfile; N],
}

impl<const N: usize> JointReplan<N> {
    /// Hold still at `q` from `t0` on.
    pub fn hold(t0: f64, q: &JVec<N>) -> Self {
        let mut profiles = [JointProfile::default(); N];
        for i in 0..N {
            profiles[i] = JointProfile::plan(q[i], 0.0, q[i], 1.0, 1.0);
        }
        Self {
            t0,
            target: *q,
            profiles,
        }
    }

    /// Plan from `(q0, qd0)` at `t0` to rest at `target` under the given fractions of the
    /// velocity and acceleration limits. Joints without finite limits use `fallback_*`.
    ///
    /// The joints are synchronised: the slowest joint moves time-optimally and every other
    /// joint lowers its cruise velocity (bisection) so that all arrive together, which keeps
    /// the motion close to the straight joint-space line of the IK step instead of finishing
    /// one joint after the other.
    pub fn plan(
        t0: f64,
        q0: &JVec<N>,
        qd0: &JVec<N>,
        target: &JVec<N>,
        limits: &JointLimits<N>,
        velocity_fraction: f64,
        acceleration_fraction: f64,
    ) -> Self {
        let mut profiles = [JointProfile::default(); N];
        let mut v_max = [0.0; N];
        let mut a_max = [0.0; N];
        let mut duration = 0.0_f64;
        for i in 0..N {
            v_max[i] = finite_or(limits.qd_max[i], FALLBACK_VELOCITY) * velocity_fraction;
            a_max[i] = finite_or(limits.qdd_max[i], FALLBACK_ACCELERATION) * acceleration_fraction;
            profiles[i] = JointProfile::plan(q0[i], qd0[i], target[i], v_max[i], a_max[i]);
            duration = duration.max(profiles[i].duration());
        }
        for i in 0..N {
            if profiles[i].duration() >= duration - 1e-9 {
                continue;
            }
            // Smallest cruise velocity that still arrives by `duration`.
            let (mut lo, mut hi) = (0.0, v_max[i]);
            for _ in 0..48 {
                let mid = 0.5 * (lo + hi);
                if JointProfile::plan(q0[i], qd0[i], target[i], mid, a_max[i]).duration() > duration
                {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            profiles[i] = JointProfile::plan(q0[i], qd0[i], target[i], hi, a_max[i]);
        }
        Self {
            t0,
            target: *target,
            profiles,
        }
    }

    /// Time at which the last joint comes to rest.
    pub fn end_time(&self) -> f64 {
        self.t0
            + self
                .profiles
                .iter()
                .map(JointProfile::duration)
                .fold(0.0, f64::max)
    }

    /// The joint reference at absolute time `t`.
    pub fn sample(&self, t: f64) -> JointReference<N> {
        let mut r = JointReference::at_rest(self.target);
        for i in 0..N {
            let (p, v, a) = self.profiles[i].sample(t - self.t0);
            r.q[i] = p;
            r.qd[i] = v;
            r.qdd[i] = a;
        }
        r
    }
}

/// Used when a model gives no finite joint velocity limit, rad/s.
pub const FALLBACK_VELOCITY: f64 = 1.0;
/// Used when a model gives no finite joint acceleration limit, rad/s².
pub const FALLBACK_ACCELERATION: f64 = 2.0;

fn finite_or(value: f64, fallback: f64) -> f64 {
    if value.is_finite() && value > 0.0 {
        value
    } else {
        fallback
    }
}

/// The offset that carries the task reference from `h(q_d)` back onto the trajectory after a
/// switch from joint to task level.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TaskReturn {
    t0: f64,
    duration: f64,
    /// `[p_d - p_ref; rotation vector of R_d R_refᵀ]` at `t0`.
    offset: Vector6<f64>,
    /// `J(q_d) q̇_d - ẋ_ref` at `t0`.
    rate: Vector6<f64>,
}

impl TaskReturn {
    /// Start at `t0` from the joint reference `joint` (mapped by FK) with the trajectory
    /// currently at `reference`.
    pub fn start<const N: usize>(
        model: &dyn RobotModel<N>,
        t0: f64,
        duration: f64,
        joint: &JointReference<N>,
        reference: &TaskReference,
    ) -> Self {
        let pose = model.fk(&joint.q);
        let twist = model.jacobian(&joint.q) * joint.qd;
        Self {
            t0,
            duration,
            offset: pose_error(&pose, &reference.pose),
            rate: twist - reference.twist,
        }
    }

    /// Whether the blend has ended at `t`.
    pub fn finished(&self, t: f64) -> bool {
        t >= self.t0 + self.duration
    }

    /// The blended reference at `t`: the trajectory's reference plus the decaying offset.
    pub fn apply(&self, t: f64, reference: &TaskReference) -> TaskReference {
        let big_t = self.duration;
        let tau = ((t - self.t0) / big_t).clamp(0.0, 1.0);
        let (t2, t3) = (tau * tau, tau * tau * tau);
        // Cubic Hermite basis: h00 carries the offset, h10 its initial rate.
        let h00 = 2.0 * t3 - 3.0 * t2 + 1.0;
        let h10 = t3 - 2.0 * t2 + tau;
        let dh00 = (6.0 * t2 - 6.0 * tau) / big_t;
        let dh10 = 3.0 * t2 - 4.0 * tau + 1.0;
        let ddh00 = (12.0 * tau - 6.0) / (big_t * big_t);
        let ddh10 = (6.0 * tau - 4.0) / big_t;
        let off = self.offset * h00 + self.rate * (big_t * h10);
        let off_d = self.offset * dh00 + self.rate * dh10;
        let off_dd = self.offset * ddh00 + self.rate * ddh10;
        let (off_d, off_dd) = if tau >= 1.0 {
            (Vector6::zeros(), Vector6::zeros())
        } else {
            (off_d, off_dd)
        };
        let position = reference.pose.translation.vector + off.fixed_rows::<3>(0);
        let rotation = UnitQuaternion::from_scaled_axis(Vector3::new(off[3], off[4], off[5]))
            * reference.pose.rotation;
        TaskReference {
            pose: Isometry3::from_parts(Translation3::from(position), rotation),
            twist: reference.twist + off_d,
            accel: reference.accel + off_dd,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check_profile(p0: f64, v0: f64, p1: f64, v_max: f64, a_max: f64) {
        let prof = JointProfile::plan(p0, v0, p1, v_max, a_max);
        let (p, v, _) = prof.sample(0.0);
        assert!(
            (p - p0).abs() < 1e-12 && (v - v0).abs() < 1e-12,
            "start of {prof:?}"
        );
        let (p, v, a) = prof.sample(prof.duration() + 1e-9);
        assert!(
            (p - p1).abs() < 1e-9 && v == 0.0 && a == 0.0,
            "end of {prof:?}"
        );
        let dt = 1e-4;
        let steps = (prof.duration() / dt).ceil() as usize + 2;
        let mut prev = prof.sample(0.0);
        for k in 1..steps {
            let s = prof.sample(k as f64 * dt);
            assert!(
                s.1.abs() <= v_max.max(v0.abs()) + 1e-9,
                "velocity {s:?} in {prof:?}"
            );
            assert!(s.2.abs() <= a_max + 1e-9);
            // Position and velocity are continuous (velocity integrates acceleration).
            assert!((s.0 - prev.0).abs() <= v_max.max(v0.abs()) * dt + 1e-9);
            assert!((s.1 - prev.1).abs() <= a_max * dt + 1e-9);
            prev = s;
        }
    }

    #[test]
    fn profiles_start_at_the_held_velocity_and_end_at_rest_within_limits() {
        check_profile(0.0, 0.0, 1.0, 0.5, 1.0); // cruise
        check_profile(0.0, 0.0, 0.1, 0.5, 1.0); // triangular
        check_profile(0.0, 0.4, 1.0, 0.5, 1.0); // moving towards the target
        check_profile(0.0, -0.4, 1.0, 0.5, 1.0); // moving away: turn round first
        check_profile(0.0, 0.9, 0.1, 0.5, 1.0); // too fast to stop: overshoot and return
        check_profile(0.0, 0.9, 2.0, 0.5, 1.0); // above the velocity limit: slow to it
        check_profile(1.0, 0.0, 1.0, 0.5, 1.0); // already there
        check_profile(0.0, 0.3, 0.045, 0.5, 1.0); // exactly the stopping distance
    }

    #[test]
    fn return_blend_starts_at_the_joint_pose_and_velocity_and_ends_on_the_trajectory() {
        let reference = TaskReference {
            pose: Isometry3::translation(0.5, 0.1, 0.2),
            twist: Vector6::new(0.1, 0.0, 0.0, 0.0, 0.0, 0.0),
            accel: Vector6::zeros(),
        };
        let ret = TaskReturn {
            t0: 2.0,
            duration: 1.0,
            offset: Vector6::new(0.02, -0.01, 0.0, 0.0, 0.0, 0.1),
            rate: Vector6::new(-0.05, 0.0, 0.0, 0.0, 0.0, 0.0),
        };
        let at0 = ret.apply(2.0, &reference);
        assert!((at0.pose.translation.vector - Vector3::new(0.52, 0.09, 0.2)).norm() < 1e-12);
        assert!((at0.twist[0] - 0.05).abs() < 1e-12);
        assert!((at0.pose.rotation.angle() - 0.1).abs() < 1e-12);
        let at1 = ret.apply(3.0, &reference);
        assert!((at1.pose.translation.vector - reference.pose.translation.vector).norm() < 1e-12);
        assert_eq!(at1.twist, reference.twist);
        assert!(ret.finished(3.0) && !ret.finished(2.5));
    }
}
