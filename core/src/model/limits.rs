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

    /// Whether `q` lies inside the position limits. Written so that NaN (in `q` or in a
    /// limit) is outside.
    pub fn contains(&self, q: &JVec<N>) -> bool {
        (0..N).all(|i| q[i] >= self.q_min[i] && q[i] <= self.q_max[i])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nan_is_never_inside() {
        let l = JointLimits::<2>::unlimited();
        assert!(l.contains(&JVec::<2>::new(1e300, -1e300)));
        assert!(!l.contains(&JVec::<2>::new(f64::NAN, 0.0)));
        let mut l = l;
        l.q_max[1] = f64::NAN;
        assert!(!l.contains(&JVec::<2>::new(0.0, 0.0)));
    }
}
