//! A stiff, frictionless wall: a penalty spring-damper on the end-effector point. The plant
//! (`armd-plant`'s `[environment.wall]`) and the offline scenarios (Kazerooni 1990) use the
//! same contact law, so a live run and its offline twin press on the same wall.
//!
//! The wall is the half space `{p : (p − point) · normal < 0}` (`normal` points out of the
//! wall, into free space). The end effector may enter it only against
//! `F = (k d − c v_n) normal`, `d = (point − p) · normal` the penetration depth and
//! `v_n = v · normal`; the force pushes, never pulls (clamped at zero), so contact can be lost
//! and regained any number of times. With `c = 0` the contact is conservative: its potential
//! is `k d² / 2` ([`Wall::potential`]), which the energy test of issue 15 §3 checks RK4
//! against at `k = 1e6 N/m`.

use super::Environment;
use crate::model::{JVec, RobotModel};
use nalgebra::{Vector3, Vector6};

/// Penalty-contact wall.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Wall {
    /// A point on the wall's surface, base coordinates, m.
    pub point: Vector3<f64>,
    /// Unit normal out of the wall.
    pub normal: Vector3<f64>,
    /// N/m.
    pub stiffness: f64,
    /// N s/m.
    pub damping: f64,
}

impl Wall {
    /// Penetration depth at `p`, m (≤ 0 in free space).
    pub fn depth(&self, p: &Vector3<f64>) -> f64 {
        (self.point - p).dot(&self.normal)
    }

    /// Force on the end effector at position `p` moving with velocity `v`, N.
    pub fn force(&self, p: &Vector3<f64>, v: &Vector3<f64>) -> Vector3<f64> {
        let depth = self.depth(p);
        if depth <= 0.0 {
            return Vector3::zeros();
        }
        let magnitude = self.stiffness * depth - self.damping * v.dot(&self.normal);
        self.normal * magnitude.max(0.0)
    }

    /// Force on `model`'s end effector at `(q, qd)`, N.
    pub fn force_on<const N: usize>(
        &self,
        model: &dyn RobotModel<N>,
        q: &JVec<N>,
        qd: &JVec<N>,
    ) -> Vector3<f64> {
        let p = model.fk(q).translation.vector;
        let v = (model.jacobian(q) * qd).fixed_rows::<3>(0).into_owned();
        self.force(&p, &v)
    }

    /// The contact's switching function at `(p, v)`, m: `d − max(0, c v_n / k)`, positive
    /// exactly while the wall pushes (`k d − c v_n > 0` with `d > 0`), continuous, zero when
    /// contact begins or ends.
    pub fn event(&self, p: &Vector3<f64>, v: &Vector3<f64>) -> f64 {
        let lift = if self.stiffness > 0.0 {
            (self.damping * v.dot(&self.normal) / self.stiffness).max(0.0)
        } else {
            0.0
        };
        self.depth(p) - lift
    }

    /// [`Wall::event`] for `model`'s end effector at `(q, qd)`.
    pub fn event_on<const N: usize>(
        &self,
        model: &dyn RobotModel<N>,
        q: &JVec<N>,
        qd: &JVec<N>,
    ) -> f64 {
        let p = model.fk(q).translation.vector;
        let v = (model.jacobian(q) * qd).fixed_rows::<3>(0).into_owned();
        self.event(&p, &v)
    }

    /// Elastic energy stored in the contact at `p`, J.
    pub fn potential(&self, p: &Vector3<f64>) -> f64 {
        let d = self.depth(p).max(0.0);
        0.5 * self.stiffness * d * d
    }
}

/// The wall alone as an offline environment (no other wrench, no joint disturbance).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WallContact(pub Wall);

impl<const N: usize> Environment<N> for WallContact {
    fn wrench(&self, model: &dyn RobotModel<N>, _: f64, q: &JVec<N>, qd: &JVec<N>) -> Vector6<f64> {
        let f = self.0.force_on(model, q, qd);
        Vector6::new(f.x, f.y, f.z, 0.0, 0.0, 0.0)
    }

    fn event(&self, model: &dyn RobotModel<N>, q: &JVec<N>, qd: &JVec<N>) -> Option<f64> {
        Some(self.0.event_on(model, q, qd))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wall_pushes_only_when_penetrated() {
        let wall = Wall {
            point: Vector3::new(1.0, 0.0, 0.0),
            normal: Vector3::new(-1.0, 0.0, 0.0),
            stiffness: 1e4,
            damping: 0.0,
        };
        assert_eq!(
            wall.force(&Vector3::new(0.9, 0.0, 0.0), &Vector3::zeros()),
            Vector3::zeros()
        );
        let f = wall.force(&Vector3::new(1.01, 0.0, 0.0), &Vector3::zeros());
        assert!((f - Vector3::new(-100.0, 0.0, 0.0)).norm() < 1e-9);
        assert!((wall.potential(&Vector3::new(1.01, 0.0, 0.0)) - 0.5).abs() < 1e-9);
        assert_eq!(wall.potential(&Vector3::new(0.9, 0.0, 0.0)), 0.0);
        // Moving out fast: damping would pull; clamped to zero.
        let wall = Wall {
            damping: 1e4,
            ..wall
        };
        assert_eq!(
            wall.force(&Vector3::new(1.01, 0.0, 0.0), &Vector3::new(-1.0, 0.0, 0.0)),
            Vector3::zeros()
        );
    }
}
