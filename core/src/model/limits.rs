//! Joint limits.

use super::JVec;

/// Per-joint limits, SI units (rad, rad/s, rad/s^2, N m; m and N for prismatic joints).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointLimits<const N: usize> {
    pub q_min: JVec<N>,
    pub q_max: JVec<N>,
    pub qd_max: JVec<N>,
    pub qdd_max: JVec<N>,
    pub tau_max: JVec<N>,
}

impl<const N: usize> JointLimits<N> {
    /// No limits at all (infinite bounds).
    pub fn unlimited() -> Self {
        let inf = JVec::<N>::repeat(f64::INFINITY);
        Self {
            q_min: -inf,
            q_max: inf,
            qd_max: inf,
            qdd_max: inf,
            tau_max: inf,
        }
    }

    /// Whether `q` lies inside the position limits.
    pub fn contains(&self, q: &JVec<N>) -> bool {
        (0..N).all(|i| q[i] >= self.q_min[i] && q[i] <= self.q_max[i])
    }
}
