//! The discrete layer: workspace partition and the switching functions ms1 and ms2
//! (Tan, Xi & Wang 2004, Sections 2.3 and 3), written with max-plus operations.
//!
//! With `Γ = (γ_b, γ_i, γ_w)`:
//! - `ms1 = ⊕_γ [ sgn(ε_γ - |γ|) ⊕ 0 ]`: 1 as soon as any condition is inside its outer
//!   threshold (Ω1 ∪ Ω2), else 0.
//! - `ms2 = ⊕_γ [ ms2(t-) sgn(μ_γ + δ_γ - |γ|) ⊕ 0 ⊕ sgn(μ_γ - |γ|) ⊕ 0 ]`: switch to joint
//!   level when any `|γ| < μ`; once there, stay while any `|γ| < μ + δ` (the dwell region is
//!   the hysteresis band that stops chattering). The juxtaposition `ms2(t-) sgn(...)` is the
//!   classical product, as the paper states.
//!
//! The damping factor is `λ = ⊕_γ [ λ_max,γ (1 - |γ|/γ_min,γ) ] ⊕ 0`, i.e. the paper's
//! `λ(γ) = -(λ_max/γ_min) γ + λ_max` evaluated at `|γ|` for each condition, taking the
//! largest (the nearest singularity dominates).

use super::max_plus::MaxPlus;
use super::params::Tan2004Params;
use crate::control::{ControlMode, Region};

/// Result of one evaluation of the switching functions.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SwitchDecision {
    /// 1 when damping is on (Ω1 ∪ Ω2), else 0.
    pub ms1: f64,
    /// 1 when joint-level control is active (Ω2 and its dwell band), else 0.
    pub ms2: f64,
    /// Condition-based damping factor (0 outside Ω1).
    pub lambda: f64,
    /// The hybrid automaton's location: Ω2 if ms2 = 1, else Ω1 if ms1 = 1, else Ω0.
    pub region: Region,
}

impl SwitchDecision {
    /// The continuous law this decision selects.
    pub fn mode(&self) -> ControlMode {
        if self.ms2 > 0.5 {
            ControlMode::Joint
        } else if self.ms1 > 0.5 {
            ControlMode::DampedLeastSquares
        } else {
            ControlMode::Task
        }
    }
}

/// Thresholds and the memory `ms2(t-)`. `Copy`; evaluating it never allocates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Switching {
    eps: [f64; 3],
    mu: [f64; 3],
    delta: [f64; 3],
    lambda_max: [f64; 3],
    gamma_min: [f64; 3],
    ms2_prev: f64,
}

impl Switching {
    pub fn new(params: &Tan2004Params) -> Self {
        Self {
            eps: params.eps,
            mu: params.mu,
            delta: params.delta,
            lambda_max: params.lambda_max,
            gamma_min: params.gamma_min,
            ms2_prev: 0.0,
        }
    }

    /// Forget the memory and set it from the present conditions alone (no hysteresis):
    /// used when the controller (re)starts.
    pub fn reset(&mut self, gamma: &[f64; 3]) {
        self.ms2_prev = 0.0;
        self.ms2_prev = self.evaluate(gamma).ms2;
    }

    /// Current memory `ms2(t-)`.
    pub fn ms2_prev(&self) -> f64 {
        self.ms2_prev
    }

    /// Evaluate ms1, ms2, λ and the region for `gamma` without updating the memory.
    pub fn evaluate(&self, gamma: &[f64; 3]) -> SwitchDecision {
        let zero = MaxPlus(0.0);
        let prev = MaxPlus(self.ms2_prev);
        let mut ms1 = MaxPlus::ZERO;
        let mut ms2 = MaxPlus::ZERO;
        let mut lambda = zero;
        for k in 0..3 {
            // A missing condition (NaN) never selects a singular region.
            let g = if gamma[k].is_nan() {
                f64::INFINITY
            } else {
                gamma[k].abs()
            };
            ms1 = ms1.oplus(MaxPlus::sgn(self.eps[k] - g)).oplus(zero);
            let stay = prev
                .times(MaxPlus::sgn(self.mu[k] + self.delta[k] - g))
                .oplus(zero);
            let enter = MaxPlus::sgn(self.mu[k] - g).oplus(zero);
            ms2 = ms2.oplus(stay).oplus(enter);
            let lambda_k = self.lambda_max[k] * (1.0 - g / self.gamma_min[k]);
            lambda = lambda.oplus(MaxPlus(lambda_k));
        }
        let (ms1, ms2) = (ms1.value(), ms2.value());
        let region = if ms2 > 0.5 {
            Region::Omega2
        } else if ms1 > 0.5 {
            Region::Omega1
        } else {
            Region::Omega0
        };
        SwitchDecision {
            ms1,
            ms2,
            lambda: lambda.value() * ms1,
            region,
        }
    }

    /// Evaluate and remember ms2 for the next period.
    pub fn update(&mut self, gamma: &[f64; 3]) -> SwitchDecision {
        let decision = self.evaluate(gamma);
        self.ms2_prev = decision.ms2;
        decision
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn switching(prev: f64) -> Switching {
        let mut s = Switching::new(&Tan2004Params::default());
        s.ms2_prev = prev;
        s
    }

    /// Far from every singularity on the two conditions that are not under test.
    fn gamma_b(value: f64) -> [f64; 3] {
        [value, 0.5, 0.9]
    }

    #[test]
    fn truth_table_of_ms1_and_ms2_on_the_boundary_condition() {
        // eps_b = 0.25, mu_b = 0.08, mu_b + delta = 0.12.
        // (|γ_b|, ms2(t-)) -> (ms1, ms2, region)
        let rows: [(f64, f64, f64, f64, Region); 12] = [
            (0.40, 0.0, 0.0, 0.0, Region::Omega0),
            (0.40, 1.0, 0.0, 0.0, Region::Omega0),
            (0.25, 0.0, 0.0, 0.0, Region::Omega0), // sgn(0) = 0: exactly at ε is still Ω0
            (0.20, 0.0, 1.0, 0.0, Region::Omega1),
            (0.20, 1.0, 1.0, 0.0, Region::Omega1), // above the dwell band: leave Ω2
            (0.12, 1.0, 1.0, 0.0, Region::Omega1), // exactly μ + δ: leave
            (0.10, 0.0, 1.0, 0.0, Region::Omega1), // dwell band, coming from outside: stay out
            (0.10, 1.0, 1.0, 1.0, Region::Omega2), // dwell band, coming from inside: stay in
            (0.08, 0.0, 1.0, 0.0, Region::Omega1), // exactly μ: not yet inside
            (0.05, 0.0, 1.0, 1.0, Region::Omega2),
            (0.05, 1.0, 1.0, 1.0, Region::Omega2),
            (-0.05, 0.0, 1.0, 1.0, Region::Omega2), // only |γ| matters
        ];
        for (g, prev, ms1, ms2, region) in rows {
            let d = switching(prev).evaluate(&gamma_b(g));
            assert_eq!(
                (d.ms1, d.ms2, d.region),
                (ms1, ms2, region),
                "|γ_b| = {g}, ms2(t-) = {prev}"
            );
        }
    }

    #[test]
    fn any_condition_selects_the_region_and_the_wrist_uses_its_own_thresholds() {
        // mu_w = 0.03: |s5| = 0.05 is Ω1 for the wrist, while it would be Ω2 for γ_b.
        let d = switching(0.0).evaluate(&[0.4, 0.5, 0.05]);
        assert_eq!((d.ms1, d.ms2), (1.0, 0.0));
        let d = switching(1.0).evaluate(&[0.4, 0.5, 0.05]); // 0.05 < 0.03 + 0.04: stay
        assert_eq!(d.ms2, 1.0);
        let d = switching(0.0).evaluate(&[0.4, 0.02, 0.9]);
        assert_eq!((d.ms1, d.ms2, d.mode()), (1.0, 1.0, ControlMode::Joint));
        let d = switching(0.0).evaluate(&[0.4, 0.5, 0.9]);
        assert_eq!(d.mode(), ControlMode::Task);
    }

    #[test]
    fn damping_is_linear_in_gamma_and_taken_from_the_nearest_singularity() {
        let d = switching(0.0).evaluate(&[0.125, 0.5, 0.9]);
        assert!((d.lambda - 0.5).abs() < 1e-12); // 1 * (1 - 0.125/0.25)
        let d = switching(0.0).evaluate(&[0.2, 0.5, 0.0]);
        // boundary: 1 * (1 - 0.8) = 0.2; wrist: 0.2 * (1 - 0) = 0.2; interior: 0
        assert!((d.lambda - 0.2).abs() < 1e-12);
        let d = switching(0.0).evaluate(&[0.3, 0.5, 0.9]);
        assert_eq!(d.lambda, 0.0);
    }

    #[test]
    fn memory_gives_hysteresis_over_a_crossing() {
        let mut s = switching(0.0);
        let path = [0.2, 0.1, 0.07, 0.09, 0.11, 0.13, 0.11, 0.09];
        let ms2: Vec<f64> = path.iter().map(|&g| s.update(&gamma_b(g)).ms2).collect();
        assert_eq!(ms2, [0.0, 0.0, 1.0, 1.0, 1.0, 0.0, 0.0, 0.0]);
    }

    #[test]
    fn missing_conditions_never_switch() {
        let d = switching(1.0).evaluate(&[f64::NAN; 3]);
        assert_eq!((d.ms1, d.ms2, d.region), (0.0, 0.0, Region::Omega0));
    }
}
