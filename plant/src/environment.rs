//! The plant's environment: an end-effector wrench (constant and/or time-profiled) and a stiff
//! wall modelled as a penalty spring-damper. The wall force is what the force sensor measures.

use armd_core::model::{JVec, RobotModel};
use armd_core::sim::Environment;
use nalgebra::{Vector3, Vector6};

use crate::config::EnvironmentConfig;

/// The wall's contact law is core's (the offline scenarios press on the same wall).
pub use armd_core::sim::Wall;

/// Everything outside the robot.
#[derive(Clone, Debug, Default)]
pub struct PlantEnvironment {
    pub constant: Vector6<f64>,
    /// Rows `[t, wrench...]`, increasing `t`.
    pub profile: Vec<[f64; 7]>,
    pub wall: Option<Wall>,
    /// `(amplitude per joint (N m), omega (rad/s))` of the sinusoidal joint disturbance;
    /// empty amplitudes = none.
    pub joint_disturbance: (Vec<f64>, f64),
}

impl PlantEnvironment {
    pub fn from_config(c: &EnvironmentConfig) -> Self {
        Self {
            constant: c.wrench.map(Vector6::from).unwrap_or_else(Vector6::zeros),
            profile: c.wrench_profile.clone(),
            wall: c.wall.as_ref().map(|w| Wall {
                point: Vector3::from(w.point),
                normal: Vector3::from(w.normal).normalize(),
                stiffness: w.stiffness,
                damping: w.damping,
            }),
            joint_disturbance: c
                .joint_disturbance
                .as_ref()
                .map(|d| (d.amplitude.clone(), d.omega))
                .unwrap_or_default(),
        }
    }

    /// The profiled wrench at plant time `t`, linear between rows.
    pub fn profiled(&self, t: f64) -> Vector6<f64> {
        let p = &self.profile;
        let row = |r: &[f64; 7]| Vector6::from_column_slice(&r[1..]);
        match p.len() {
            0 => Vector6::zeros(),
            _ if t <= p[0][0] => row(&p[0]),
            _ if t >= p[p.len() - 1][0] => row(&p[p.len() - 1]),
            _ => {
                // Binary search keeps this O(log n) for long profiles; no allocation.
                let i = p.partition_point(|r| r[0] <= t);
                let (a, b) = (&p[i - 1], &p[i]);
                let s = (t - a[0]) / (b[0] - a[0]);
                row(a) * (1.0 - s) + row(b) * s
            }
        }
    }

    /// Whether any wall contact force acts at `(q, qd)`.
    pub fn wall_force<const N: usize>(
        &self,
        model: &dyn RobotModel<N>,
        q: &JVec<N>,
        qd: &JVec<N>,
    ) -> Vector3<f64> {
        let Some(wall) = &self.wall else {
            return Vector3::zeros();
        };
        wall.force_on(model, q, qd)
    }
}

impl<const N: usize> Environment<N> for PlantEnvironment {
    fn event(&self, model: &dyn RobotModel<N>, q: &JVec<N>, qd: &JVec<N>) -> Option<f64> {
        self.wall.as_ref().map(|w| w.event_on(model, q, qd))
    }

    fn wrench(&self, model: &dyn RobotModel<N>, t: f64, q: &JVec<N>, qd: &JVec<N>) -> Vector6<f64> {
        let mut w = self.constant + self.profiled(t);
        if self.wall.is_some() {
            let f = self.wall_force(model, q, qd);
            w[0] += f[0];
            w[1] += f[1];
            w[2] += f[2];
        }
        w
    }

    fn joint_disturbance(&self, t: f64, _q: &JVec<N>, _qd: &JVec<N>) -> JVec<N> {
        let (amplitude, omega) = &self.joint_disturbance;
        if amplitude.is_empty() {
            return JVec::zeros();
        }
        let s = (omega * t).sin();
        JVec::<N>::from_fn(|i, _| amplitude.get(i).copied().unwrap_or(0.0) * s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_joint_disturbance_is_the_elbow_models_td() {
        let env = PlantEnvironment {
            joint_disturbance: (vec![50.0, 10.0], 1.0),
            ..Default::default()
        };
        let td = armd_core::model::Elbow2Disturbance::TABLE1;
        for t in [0.0, 0.3, 1.7, 4.9] {
            let z = JVec::<2>::zeros();
            assert_eq!(
                Environment::<2>::joint_disturbance(&env, t, &z, &z),
                td.torque(t)
            );
        }
    }

    #[test]
    fn profile_interpolates_and_holds() {
        let env = PlantEnvironment {
            profile: vec![
                [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
                [3.0, 10.0, 0.0, 0.0, 0.0, 0.0, 2.0],
            ],
            ..Default::default()
        };
        assert_eq!(env.profiled(0.0)[0], 0.0);
        assert!((env.profiled(2.0)[0] - 5.0).abs() < 1e-12);
        assert!((env.profiled(2.0)[5] - 1.0).abs() < 1e-12);
        assert_eq!(env.profiled(9.0)[0], 10.0);
    }
}
