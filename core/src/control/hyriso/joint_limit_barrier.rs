//! The joint-limit subtask (25) of the review, over every variable (curvatures too):
//!
//! ```text
//! product (as printed, default): f = Π_j 1 / ((q_max,j − q_j)(q_j − q_min,j))
//!                                ∂f/∂q_j = f (1/(q_max,j − q_j) − 1/(q_j − q_min,j))
//! sum (the usual form):          f = Σ_j 1 / ((q_max,j − q_j)(q_j − q_min,j))
//!                                ∂f/∂q_j = ((q_j − q_min,j) − (q_max,j − q_j)) / ((q_max,j − q_j)(q_j − q_min,j))²
//! ```
//!
//! ψ_s = −k_ψ ∂f/∂q. The product couples every variable (each component is scaled by all the
//! other joints' barriers; the spec keeps it as printed, with the sum as an option). Guard:
//! outside or at a limit both distances are clamped to at least 1e-4 of the range, and the
//! state reported as a violation (the printed barrier changes sign there).

use crate::model::JVec;

/// The smallest distance to a limit used, relative to the joint's range.
pub const LIMIT_GUARD: f64 = 1e-4;

/// Which form of (25).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JointLimitForm {
    /// Π_j (as printed).
    Product,
    /// Σ_j.
    Sum,
}

impl JointLimitForm {
    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "product" => Some(Self::Product),
            "sum" => Some(Self::Sum),
            _ => None,
        }
    }
}

/// The barrier over limits `[min, max]` per variable.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointLimitBarrier<const N: usize> {
    pub min: JVec<N>,
    pub max: JVec<N>,
    pub form: JointLimitForm,
}

/// Why limits are refused.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum JointLimitBarrierError {
    #[error("joint {joint}: the limits must be finite with min < max, got [{min}, {max}]")]
    Range { joint: usize, min: f64, max: f64 },
}

impl<const N: usize> JointLimitBarrier<N> {
    pub fn new(
        min: JVec<N>,
        max: JVec<N>,
        form: JointLimitForm,
    ) -> Result<Self, JointLimitBarrierError> {
        for j in 0..N {
            if !(min[j].is_finite() && max[j].is_finite() && min[j] < max[j]) {
                return Err(JointLimitBarrierError::Range {
                    joint: j + 1,
                    min: min[j],
                    max: max[j],
                });
            }
        }
        Ok(Self { min, max, form })
    }

    /// Distances to the upper and lower limit, clamped, and whether any was clamped.
    fn distances(&self, q: &JVec<N>) -> (JVec<N>, JVec<N>, bool) {
        let mut violated = false;
        let mut up = JVec::<N>::zeros();
        let mut down = JVec::<N>::zeros();
        for j in 0..N {
            let floor = LIMIT_GUARD * (self.max[j] - self.min[j]);
            let (u, w) = (self.max[j] - q[j], q[j] - self.min[j]);
            violated |= u < floor || w < floor;
            up[j] = u.max(floor);
            down[j] = w.max(floor);
        }
        (up, down, violated)
    }

    /// f(q).
    pub fn value(&self, q: &JVec<N>) -> f64 {
        let (up, down, _) = self.distances(q);
        let terms = JVec::<N>::from_fn(|j, _| 1.0 / (up[j] * down[j]));
        match self.form {
            JointLimitForm::Product => terms.iter().product(),
            JointLimitForm::Sum => terms.sum(),
        }
    }

    /// ∂f/∂q and whether a limit is reached or passed.
    pub fn gradient(&self, q: &JVec<N>) -> (JVec<N>, bool) {
        let (up, down, violated) = self.distances(q);
        let g = match self.form {
            JointLimitForm::Product => {
                let f: f64 = (0..N).map(|j| 1.0 / (up[j] * down[j])).product();
                JVec::<N>::from_fn(|j, _| f * (1.0 / up[j] - 1.0 / down[j]))
            }
            JointLimitForm::Sum => JVec::<N>::from_fn(|j, _| {
                let p = up[j] * down[j];
                (down[j] - up[j]) / (p * p)
            }),
        };
        (g, violated)
    }

    /// ψ_s = −k_ψ ∂f/∂q.
    pub fn null_space_term(&self, gain: f64, q: &JVec<N>) -> (JVec<N>, bool) {
        let (g, violated) = self.gradient(q);
        (g * -gain, violated)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn barrier(form: JointLimitForm) -> JointLimitBarrier<3> {
        JointLimitBarrier::new(
            JVec::<3>::new(-2.0, -1.0, -0.5),
            JVec::<3>::new(2.0, 0.7, 3.0),
            form,
        )
        .unwrap()
    }

    /// H13: the gradient matches a central finite difference in both forms.
    #[test]
    fn h13_the_gradient_matches_finite_differences() {
        for form in [JointLimitForm::Product, JointLimitForm::Sum] {
            let b = barrier(form);
            for q in [
                JVec::<3>::new(0.3, 0.1, 1.0),
                JVec::<3>::new(-1.7, 0.65, -0.3),
            ] {
                let (g, violated) = b.gradient(&q);
                assert!(!violated);
                for j in 0..3 {
                    let h = 1e-7;
                    let mut qp = q;
                    let mut qm = q;
                    qp[j] += h;
                    qm[j] -= h;
                    let fd = (b.value(&qp) - b.value(&qm)) / (2.0 * h);
                    let rel = (g[j] - fd).abs() / fd.abs().max(1e-9);
                    assert!(rel < 1e-6, "{form:?} q {q} joint {j}: {} vs {fd}", g[j]);
                }
            }
        }
    }

    /// H13: ψ_j < 0 near q_max,j and > 0 near q_min,j (the push is away from the limit).
    #[test]
    fn h13_psi_pushes_away_from_each_limit() {
        for form in [JointLimitForm::Product, JointLimitForm::Sum] {
            let b = barrier(form);
            let (psi_hi, _) = b.null_space_term(1.0, &JVec::<3>::new(0.0, 0.68, 1.0));
            assert!(psi_hi[1] < 0.0, "{form:?}: {psi_hi}");
            let (psi_lo, _) = b.null_space_term(1.0, &JVec::<3>::new(0.0, -0.98, 1.0));
            assert!(psi_lo[1] > 0.0, "{form:?}: {psi_lo}");
        }
    }

    /// Guard: past a limit the barrier keeps its sign and reports the violation.
    #[test]
    fn past_a_limit_the_push_keeps_its_direction_and_is_reported() {
        let b = barrier(JointLimitForm::Product);
        let (psi, violated) = b.null_space_term(1.0, &JVec::<3>::new(0.0, 0.9, 1.0));
        assert!(violated);
        assert!(psi[1] < 0.0 && psi[1].is_finite(), "{psi}");
    }

    #[test]
    fn bad_limits_are_refused_naming_the_joint() {
        let e = JointLimitBarrier::new(
            JVec::<2>::new(-1.0, 1.0),
            JVec::<2>::new(1.0, 0.5),
            JointLimitForm::Sum,
        )
        .unwrap_err();
        assert_eq!(
            e.to_string(),
            "joint 2: the limits must be finite with min < max, got [1, 0.5]"
        );
    }
}
