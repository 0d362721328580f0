//! Smooth reference paths for the offline scenarios (quintic time scaling, rest to rest), for
//! any joint count `N` (6, the PUMA 560, unless said otherwise).

use crate::control::tan2004::pose_error;
use crate::control::tan2004::replanning::dls_inverse_kinematics;
use crate::control::tan2004::task_computed_torque::task_reference;
use crate::control::{JointReference, Reference, TaskReference};
use crate::model::{JMat, JVec, RobotModel};
use nalgebra::{Isometry3, Vector6};

/// Quintic rest-to-rest time scaling on `[t0, t1]`: `(s, ds/dt, d²s/dt²)`.
pub fn quintic(t: f64, t0: f64, t1: f64) -> (f64, f64, f64) {
    let big_t = t1 - t0;
    let tau = ((t - t0) / big_t).clamp(0.0, 1.0);
    if tau <= 0.0 || tau >= 1.0 {
        return (tau, 0.0, 0.0);
    }
    let (t2, t3) = (tau * tau, tau * tau * tau);
    let s = t3 * (10.0 - 15.0 * tau + 6.0 * t2);
    let ds = 30.0 * t2 * (1.0 - tau) * (1.0 - tau) / big_t;
    let dds = 60.0 * tau * (1.0 - 3.0 * tau + 2.0 * t2) / (big_t * big_t);
    (s, ds, dds)
}

/// One rest-to-rest piece of a scenario's desired motion.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Segment<const N: usize = 6> {
    /// Straight line from `start` to `end` position at the constant orientation of `start`.
    Line {
        start: Isometry3<f64>,
        end: Isometry3<f64>,
        t0: f64,
        t1: f64,
    },
    /// The task path traced by a straight joint-space line `qa -> qb`: `x_d = h(q(s(t)))`.
    /// Lets a scenario put a singular configuration on the path at a chosen time.
    JointLine {
        qa: JVec<N>,
        qb: JVec<N>,
        t0: f64,
        t1: f64,
    },
}

impl<const N: usize> Segment<N> {
    pub fn t0(&self) -> f64 {
        match self {
            Segment::Line { t0, .. } | Segment::JointLine { t0, .. } => *t0,
        }
    }

    pub fn t1(&self) -> f64 {
        match self {
            Segment::Line { t1, .. } | Segment::JointLine { t1, .. } => *t1,
        }
    }

    fn task_reference(&self, model: &dyn RobotModel<N>, t: f64) -> TaskReference {
        match self {
            Segment::Line { start, end, t0, t1 } => {
                let (s, ds, dds) = quintic(t, *t0, *t1);
                let d = end.translation.vector - start.translation.vector;
                let mut pose = *start;
                pose.translation.vector += d * s;
                let lin = |k: f64| Vector6::new(d.x * k, d.y * k, d.z * k, 0.0, 0.0, 0.0);
                TaskReference {
                    pose,
                    twist: lin(ds),
                    accel: lin(dds),
                }
            }
            Segment::JointLine { .. } => {
                let r = self.joint_line_reference(t).expect("joint line");
                task_reference(model, &Reference::Joint(r))
            }
        }
    }

    fn joint_line_reference(&self, t: f64) -> Option<JointReference<N>> {
        match self {
            Segment::JointLine { qa, qb, t0, t1 } => {
                let (s, ds, dds) = quintic(t, *t0, *t1);
                let d = qb - qa;
                Some(JointReference {
                    q: qa + d * s,
                    qd: d * ds,
                    qdd: d * dds,
                })
            }
            Segment::Line { .. } => None,
        }
    }
}

/// Most segments a scenario path holds.
pub const MAX_SEGMENTS: usize = 4;

/// The desired motion of a scenario: segments in time order, each sent as its own
/// trajectory (the goal switches to the next segment's end when that segment starts; the
/// reference rests at a segment's end until the next one starts).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ScenarioPath<const N: usize = 6> {
    segments: [Segment<N>; MAX_SEGMENTS],
    count: usize,
}

impl<const N: usize> ScenarioPath<N> {
    /// A path from `segments` (1 to [`MAX_SEGMENTS`], in time order).
    pub fn new(segments: &[Segment<N>]) -> Self {
        assert!(
            !segments.is_empty() && segments.len() <= MAX_SEGMENTS,
            "1..={MAX_SEGMENTS} segments"
        );
        let mut all = [segments[0]; MAX_SEGMENTS];
        all[..segments.len()].copy_from_slice(segments);
        Self {
            segments: all,
            count: segments.len(),
        }
    }

    pub fn segments(&self) -> &[Segment<N>] {
        &self.segments[..self.count]
    }

    /// The segment in force at `t`: the last one that has started (the first before any).
    pub fn active(&self, t: f64) -> &Segment<N> {
        self.segments()
            .iter()
            .rev()
            .find(|s| s.t0() <= t)
            .unwrap_or(&self.segments[0])
    }

    /// End time of the whole motion, s.
    pub fn end_time(&self) -> f64 {
        self.segments[self.count - 1].t1()
    }

    /// The task reference at `t`.
    pub fn task_reference(&self, model: &dyn RobotModel<N>, t: f64) -> TaskReference {
        self.active(t).task_reference(model, t)
    }

    /// A joint reference for joint-level controllers: exact for joint-line segments; for a
    /// line, damped-least-squares IK of the task reference warm-started at `warm` (updated),
    /// with rates from the damped inverse (what an offline planner without singularity
    /// handling would produce).
    pub fn joint_reference(
        &self,
        model: &dyn RobotModel<N>,
        t: f64,
        warm: &mut JVec<N>,
    ) -> JointReference<N> {
        if let Some(r) = self.active(t).joint_line_reference(t) {
            return r;
        }
        let x = self.task_reference(model, t);
        let q = dls_inverse_kinematics(model, warm, &x.pose, 1.0, 1e-4, 50, 1e-12);
        *warm = q;
        let jac = model.jacobian(&q);
        let damped = (jac.transpose() * jac + JMat::<N>::identity() * 1e-4)
            .cholesky()
            .expect("SPD");
        let qd = damped.solve(&(jac.transpose() * x.twist));
        let qdd = damped.solve(&(jac.transpose() * (x.accel - model.jdot_qd(&q, &qd))));
        JointReference { q, qd, qdd }
    }

    /// The goal in force at `t` (the active segment's end), as `ControlInput::goal` carries it.
    pub fn goal(&self, model: &dyn RobotModel<N>, t: f64, joint_level: bool) -> Reference<N> {
        let seg = self.active(t);
        match (seg, joint_level) {
            (Segment::JointLine { qb, .. }, true) => Reference::Joint(JointReference::at_rest(*qb)),
            _ => Reference::Task(TaskReference::at_rest(
                seg.task_reference(model, seg.t1()).pose,
            )),
        }
    }
}

/// Position and orientation error norms of `actual` against `desired`.
pub fn error_norms(desired: &Isometry3<f64>, actual: &Isometry3<f64>) -> (f64, f64) {
    let e = pose_error(desired, actual);
    (e.fixed_rows::<3>(0).norm(), e.fixed_rows::<3>(3).norm())
}

#[cfg(test)]
mod tests {
    use super::quintic;

    #[test]
    fn quintic_is_rest_to_rest_and_symmetric() {
        assert_eq!(quintic(-1.0, 0.0, 2.0), (0.0, 0.0, 0.0));
        assert_eq!(quintic(3.0, 0.0, 2.0), (1.0, 0.0, 0.0));
        let (s, ds, dds) = quintic(1.0, 0.0, 2.0);
        assert!((s - 0.5).abs() < 1e-15 && (ds - 15.0 / 16.0).abs() < 1e-12 && dds.abs() < 1e-12);
        // Derivatives agree with finite differences.
        let h = 1e-6;
        let (a, da, dda) = quintic(0.7, 0.0, 2.0);
        let (b, db, _) = quintic(0.7 + h, 0.0, 2.0);
        assert!(((b - a) / h - da).abs() < 1e-5 && ((db - da) / h - dda).abs() < 1e-4);
    }
}
