//! Parameters of the Tan, Xi & Wang (2004) hybrid controller, with the paper's values
//! (Section 5) as defaults.
//!
//! Singular conditions are ordered `Γ = (γ_b, γ_i, γ_w)` (boundary, interior, wrist)
//! everywhere. Our standard-DH expressions (`γ_b = d4 c3 + a3 s3`,
//! `γ_i = a2 c2 + a3 c23 - d4 s23`, `γ_w = s5`) differ from the paper's only in signs and
//! joint-angle offsets, not in scale: `γ_b` and `γ_i` are lengths in metres built from the
//! same link lengths and `γ_w` is a sine, so the paper's thresholds apply unchanged (see
//! docs/tan2004.md for the numerical check).

use crate::trajectory::Compact;
use serde::{Deserialize, Serialize};

/// How the variable damping factor is computed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum DampingSource {
    /// `λ(γ) = -(λ_max/γ_min) |γ| + λ_max` per singular condition, combined with ⊕ (the
    /// paper's choice: no SVD on line).
    #[default]
    SingularCondition,
    /// `λ(σ) = -(λ_max/σ_min) σ + λ_max` from the smallest singular value of J
    /// (Chiaverini 1997), with `λ_max = max(λ_max,k)` and `σ_min = sigma_min`.
    SingularValue,
}

/// Hybrid-controller parameters. Units: γ thresholds in the units of the conditions
/// (m, m, 1); gains on task/joint accelerations.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Tan2004Params {
    /// Outer threshold ε per condition (Ω1 when |γ| ≤ ε): paper ε_b = 0.25, ε_i = ε_w = 0.15.
    pub eps: [f64; 3],
    /// Inner threshold μ per condition (Ω2 when |γ| < μ): paper μ_b = μ_i = 0.08, μ_w = 0.03.
    pub mu: [f64; 3],
    /// Dwell width δ per condition (leave Ω2 only when |γ| ≥ μ + δ): paper δ = 0.04.
    pub delta: [f64; 3],
    /// Maximum damping λ_max per condition (the paper's λ0: k_b0 = 1, k_i0 = k_w0 = 0.2).
    /// Dimensionless for the angular part of `JᵀJ`, m² for the linear part.
    pub lambda_max: [f64; 3],
    /// γ_min of the damping law, per condition: damping is λ_max at γ = 0 and falls
    /// linearly to 0 at |γ| = γ_min. The paper chooses it "experimentally" without giving
    /// it; the default is ε so that λ is continuous where ms1 switches on.
    pub gamma_min: [f64; 3],
    /// Which quantity drives the damping.
    pub damping_source: DampingSource,
    /// σ_min for [`DampingSource::SingularValue`].
    pub sigma_min: f64,
    /// Weights of the replanning inverse kinematics `min w1 |dx - J dq|² + w2 |dq|²`.
    pub w1: f64,
    pub w2: f64,
    /// Task position/orientation stiffness KPx, 1/s² (x, y, z, rx, ry, rz).
    pub kp_x: [f64; 6],
    /// Task damping KVx, 1/s.
    pub kv_x: [f64; 6],
    /// Joint stiffness KPq, 1/s².
    pub kp_q: [f64; 6],
    /// Joint damping KVq, 1/s.
    pub kv_q: [f64; 6],
    /// Control period, s.
    pub period: f64,
    /// Fraction of the joint velocity limit a replanned joint path may use, (0, 1]. The
    /// default 0.1 (0.3 rad/s on the PUMA's arm joints) slows the end effector down after a
    /// switch, as the paper does ("the end effector is slowed down to avoid unreasonable joint
    /// velocities").
    pub replan_velocity_fraction: f64,
    /// Fraction of the joint acceleration limit a replanned joint path may use, (0, 1].
    pub replan_acceleration_fraction: f64,
    /// Iterations of the damped-least-squares inverse kinematics at a switch.
    pub ik_iterations: u32,
    /// Stop iterating the inverse kinematics once the joint increment is below this, rad.
    pub ik_tolerance: f64,
    /// Time over which the task reference is blended from `h(q_d)` back onto the
    /// trajectory after switching from joint to task level, s.
    pub return_blend_time: f64,
}

impl Default for Tan2004Params {
    fn default() -> Self {
        Self {
            eps: [0.25, 0.15, 0.15],
            mu: [0.08, 0.08, 0.03],
            delta: [0.04, 0.04, 0.04],
            lambda_max: [1.0, 0.2, 0.2],
            gamma_min: [0.25, 0.15, 0.15],
            damping_source: DampingSource::SingularCondition,
            sigma_min: 0.05,
            w1: 1.0,
            w2: 1.0,
            kp_x: [4800.0, 6000.0, 4800.0, 200.0, 200.0, 280.0],
            kv_x: [80.0, 88.1, 88.2, 22.0, 24.0, 25.6],
            kp_q: [2400.0, 2400.0, 2400.0, 1100.0, 1100.0, 1100.0],
            kv_q: [50.2, 50.5, 50.1, 36.0, 36.0, 36.0],
            period: 0.001,
            replan_velocity_fraction: 0.1,
            replan_acceleration_fraction: 0.1,
            ik_iterations: 100,
            ik_tolerance: 1e-9,
            return_blend_time: 1.0,
        }
    }
}

/// A parameter set that cannot work, with the offending field (values printed compactly:
/// 1e308 as `1.000e308`, not 309 digits).
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum Tan2004ParamsError {
    #[error("tan2004 parameter {field}[{index}] = {} must be finite and > 0", Compact(*value))]
    NotPositive {
        field: &'static str,
        index: usize,
        value: f64,
    },
    #[error(
        "tan2004 thresholds for condition {index}: need 0 < mu ({}) < mu + delta ({}) <= eps ({})",
        Compact(*mu), Compact(*mu_delta), Compact(*eps)
    )]
    ThresholdOrder {
        index: usize,
        mu: f64,
        mu_delta: f64,
        eps: f64,
    },
    #[error("tan2004 parameter {field} = {} must lie in (0, 1]", Compact(*value))]
    NotFraction { field: &'static str, value: f64 },
}

impl Tan2004Params {
    /// Check signs and threshold ordering (μ < μ + δ ≤ ε).
    pub fn validate(&self) -> Result<(), Tan2004ParamsError> {
        let positive = |field: &'static str, values: &[f64]| {
            for (index, &value) in values.iter().enumerate() {
                if !(value.is_finite() && value > 0.0) {
                    return Err(Tan2004ParamsError::NotPositive {
                        field,
                        index,
                        value,
                    });
                }
            }
            Ok(())
        };
        positive("eps", &self.eps)?;
        positive("mu", &self.mu)?;
        positive("delta", &self.delta)?;
        positive("gamma_min", &self.gamma_min)?;
        positive("kp_x", &self.kp_x)?;
        positive("kv_x", &self.kv_x)?;
        positive("kp_q", &self.kp_q)?;
        positive("kv_q", &self.kv_q)?;
        positive("w1", &[self.w1])?;
        positive("w2", &[self.w2])?;
        positive("period", &[self.period])?;
        positive("sigma_min", &[self.sigma_min])?;
        positive("return_blend_time", &[self.return_blend_time])?;
        for (index, &value) in self.lambda_max.iter().enumerate() {
            if !(value.is_finite() && value >= 0.0) {
                return Err(Tan2004ParamsError::NotPositive {
                    field: "lambda_max",
                    index,
                    value,
                });
            }
        }
        for index in 0..3 {
            let (mu, eps) = (self.mu[index], self.eps[index]);
            let mu_delta = mu + self.delta[index];
            if mu_delta > eps {
                return Err(Tan2004ParamsError::ThresholdOrder {
                    index,
                    mu,
                    mu_delta,
                    eps,
                });
            }
        }
        for (field, value) in [
            ("replan_velocity_fraction", self.replan_velocity_fraction),
            (
                "replan_acceleration_fraction",
                self.replan_acceleration_fraction,
            ),
        ] {
            if !(value > 0.0 && value <= 1.0) {
                return Err(Tan2004ParamsError::NotFraction { field, value });
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_the_papers_values_and_valid() {
        let p = Tan2004Params::default();
        assert_eq!(p.eps, [0.25, 0.15, 0.15]);
        assert_eq!(p.mu, [0.08, 0.08, 0.03]);
        assert_eq!(p.delta, [0.04; 3]);
        assert_eq!(p.lambda_max, [1.0, 0.2, 0.2]);
        assert_eq!((p.w1, p.w2, p.period), (1.0, 1.0, 0.001));
        assert_eq!(p.kv_x, [80.0, 88.1, 88.2, 22.0, 24.0, 25.6]);
        p.validate().unwrap();
    }

    #[test]
    fn overlapping_dwell_region_is_rejected_by_name() {
        let p = Tan2004Params {
            delta: [0.04, 0.1, 0.04],
            ..Default::default()
        };
        let err = p.validate().unwrap_err();
        assert_eq!(
            err.to_string(),
            "tan2004 thresholds for condition 1: need 0 < mu (0.08) < mu + delta (0.18) <= eps (0.15)"
        );
    }

    #[test]
    fn partial_toml_keeps_the_other_defaults() {
        let p: Tan2004Params = toml::from_str("mu = [0.05, 0.05, 0.02]\n").unwrap();
        assert_eq!(p.mu, [0.05, 0.05, 0.02]);
        assert_eq!(p.eps, [0.25, 0.15, 0.15]);
    }
}
