//! `[controllers.compliance]`: gains of the trajectory controller (2), the compliance H of
//! (15) and where θ̇_d comes from.
//!
//! The paper gives no gains, no wall and no path (spec §2.1); the defaults are the spec's
//! chosen values for the `ddarm` reproduction (§3.2), marked as chosen.

use super::error::ComplianceError;
use super::submission_bound::BoundPolicy;
use crate::model::JVec;
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// Where the desired joint velocity and acceleration of (2) come from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DesiredRates {
    /// From the commanded path r: θ̇_d = J(θ_d)⁻¹ ṙ, θ̈_d = J(θ_d)⁻¹ (r̈ − J̇ θ̇_d) ("computed and
    /// stored before the trajectory is executed"; what the analysis (10)-(11) assumes). The
    /// default: differentiating the compliant command adds derivative feedback of the
    /// filtered force through Kv, which hides the instability the paper shows (spec §3.2).
    Command,
    /// From the compliant command e = r − H f: θ̇_d = J⁻¹ (ṙ − d/dt H f) with
    /// d/dt x_f = (H0 f_n − x_f) / T (θ̈_d stays on r̈: the filter's second derivative would
    /// differentiate the measured force).
    Compliant,
}

impl DesiredRates {
    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "command" => Some(Self::Command),
            "compliant" => Some(Self::Compliant),
            _ => None,
        }
    }
}

/// Parameters of the compliance controller.
#[derive(Clone, Debug, PartialEq, Deserialize, Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct ComplianceParams {
    /// Kp of (2), torque level, per joint, N m/rad (diagonal; chosen: 300, 150).
    pub kp: Vec<f64>,
    /// Kv of (2), per joint, N m s/rad (chosen: 10, 5).
    pub kv: Vec<f64>,
    /// H0 of (15), m/N, ≥ 0 (0 = a stiff position controller). Paper: 0.0003 (stable),
    /// 0.0015 (unstable), 0.0005 (stable though the bound is violated).
    pub h0: f64,
    /// T of (15), s, ≥ 0. Paper: 0.05 "for all the experiments".
    pub t_filter: f64,
    /// Unit normal of the contact frame in base coordinates (the wall's normal; its sign does
    /// not matter: H = n H0/(Ts+1) nᵀ). Chosen: (−1, 0, 0), the wall at x = 0.65 m.
    pub wall_normal: [f64; 3],
    /// `"command"` (default) or `"compliant"`: see [`DesiredRates`].
    pub rates: String,
    /// What trajectory submission does when the bound (14) fails along the path:
    /// `"reject"` (default) or `"warn"` (see [`BoundPolicy`]).
    pub bound: BoundPolicy,
}

impl Default for ComplianceParams {
    fn default() -> Self {
        Self {
            kp: vec![300.0, 150.0],
            kv: vec![10.0, 5.0],
            h0: 0.0003,
            t_filter: 0.05,
            wall_normal: [-1.0, 0.0, 0.0],
            rates: "command".into(),
            bound: BoundPolicy::Reject,
        }
    }
}

fn per_joint<const N: usize>(
    key: &'static str,
    v: &[f64],
    range: &'static str,
    ok: fn(f64) -> bool,
) -> Result<JVec<N>, ComplianceError> {
    if v.len() != N {
        return Err(ComplianceError::JointCount {
            key,
            given: v.len(),
            joints: N,
        });
    }
    if let Some(&bad) = v.iter().find(|&&x| !ok(x)) {
        return Err(ComplianceError::OutOfRange {
            key,
            range,
            value: bad,
        });
    }
    Ok(JVec::from_column_slice(v))
}

impl ComplianceParams {
    /// Kp, N m/rad (finite, > 0).
    pub fn kp<const N: usize>(&self) -> Result<JVec<N>, ComplianceError> {
        per_joint("kp", &self.kp, "finite and > 0", |x| {
            x.is_finite() && x > 0.0
        })
    }

    /// Kv, N m s/rad (finite, ≥ 0).
    pub fn kv<const N: usize>(&self) -> Result<JVec<N>, ComplianceError> {
        per_joint("kv", &self.kv, "finite and >= 0", |x| {
            x.is_finite() && x >= 0.0
        })
    }

    pub fn rates(&self) -> Result<DesiredRates, ComplianceError> {
        DesiredRates::from_name(&self.rates)
            .ok_or_else(|| ComplianceError::Rates(self.rates.clone()))
    }

    /// The unit wall normal.
    pub fn normal(&self) -> Result<Vector3<f64>, ComplianceError> {
        let n = Vector3::from(self.wall_normal);
        let len = n.norm();
        if !(len.is_finite() && len > 0.0) {
            return Err(ComplianceError::Normal(self.wall_normal));
        }
        Ok(n / len)
    }

    /// Every scalar in range.
    pub fn validate_scalars(&self) -> Result<(), ComplianceError> {
        if !(self.h0.is_finite() && self.h0 >= 0.0) {
            return Err(ComplianceError::OutOfRange {
                key: "h0",
                range: "finite and >= 0 (m/N)",
                value: self.h0,
            });
        }
        if !(self.t_filter.is_finite() && self.t_filter >= 0.0) {
            return Err(ComplianceError::OutOfRange {
                key: "t_filter",
                range: "finite and >= 0 (s)",
                value: self.t_filter,
            });
        }
        Ok(())
    }
}
