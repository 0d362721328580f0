//! `[controllers.backstepping]`: the constants of the four laws and the estimated model.
//!
//! Defaults are the paper's (λ = 1, k = 1, α = 20, estimate gain 0.9) or the spec's chosen
//! ones (marked). One section serves the four controllers: the paper runs them with "the
//! same parameters as before".

use super::error::BacksteppingError;
use crate::control::RobustForm;
use crate::model::ChainPerturbation;
use serde::{Deserialize, Serialize};

/// Where the sensor-free law (30) takes its initial position error ê(0) = X_d(0) − X̂(0).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum InitialError {
    /// X̂(0) = forward kinematics of the estimated model at q(0): no end-effector sensor at
    /// all (the spec's reading; the scenario's default).
    Estimated,
    /// X̂(0) = one measurement of the end effector (the loop's model) at start: the daemon's
    /// default, so that a switch to the law starts from zero error.
    Measured,
}

impl InitialError {
    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "estimated" => Some(Self::Estimated),
            "measured" => Some(Self::Measured),
            _ => None,
        }
    }
}

/// Parameters of the robust backstepping laws (25), (28), (29), (30).
#[derive(Clone, Debug, PartialEq, Deserialize, Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct BacksteppingParams {
    /// Reading of the lost robust term (22): `"linear"` (R1, u_r = α z) or `"unit_vector"`
    /// (R2, u_r = α z / max(‖z‖, φ); the spec's recommendation, default).
    pub robust: String,
    /// α: R2 in rad/s² (joint law) or m/s² (task laws), ≥ sup‖η‖; R1 in 1/s. Paper: 20.
    pub alpha: f64,
    /// φ: boundary layer of R2, rad/s or m/s (units of z). Chosen: 0.02 (spec). 0 = pure
    /// unit vector (chatters).
    pub phi: f64,
    /// λ of the virtual control X2* = −λ X1 (13), 1/s. Paper: 1.
    pub lambda: f64,
    /// k of the z feedback (21), 1/s. Paper: 1.
    pub k: f64,
    /// β of (30) on the computed position error, 1/s². Its place in the law is lost; chosen
    /// (spec): `+ β ê` in the acceleration command, 40 (the first pair of Fig. 8).
    pub beta: f64,
    /// Dynamic factor of the estimated model (masses, inertias, friction, armature). Paper:
    /// 0.9.
    pub model_scale: f64,
    /// Kinematic factor (link lengths, centres of mass, tool). Unset: = `model_scale` (the
    /// paper scales every link parameter); 1 gives exact kinematics with uncertain dynamics.
    pub kinematic_scale: Option<f64>,
    /// ê(0) of (30): `"measured"` (one measurement at start; the default, because
    /// `"estimated"` starts from the estimate's kinematic error, about 0.14 m on the elbow arm
    /// at (1, 1), and a switch to the law then moves the arm by that much unasked) or
    /// `"estimated"` (FK of the estimated model: no end-effector sensor at all, the spec's
    /// reading; `soltanpour2009-circle` runs it by default).
    pub initial_error: String,
    /// σ_ε of the task laws' damped inverse of Ĵ, m (per rad): while the smallest singular
    /// value σ of Ĵ is below it, `Ĵ⁻¹` becomes `(ĴᵀĴ + ρ² I)⁻¹ Ĵᵀ` with
    /// `ρ² = σ_ε² (1 − (σ/σ_ε)²)` (variable damping, continuous at σ = σ_ε; at σ = 0 the gain
    /// is at most 1/(2 σ_ε) rad/m). Not in the paper; chosen: 0.25 (docs/soltanpour2009.md,
    /// interpretation 6: on the 0.9 elbow estimate it starts at q2 ≈ 0.63 rad, below what
    /// (28)/(29) reach on the circle). It matters when the estimate is asked for a point outside its own workspace
    /// (the sensor-free law (30) with scaled kinematics on the paper's circle reaches 1.84 m,
    /// the 0.9 estimate's reach is 1.8 m). 0 = the plain inverse.
    pub singular_damping: f64,
}

impl Default for BacksteppingParams {
    fn default() -> Self {
        Self {
            robust: "unit_vector".into(),
            alpha: 20.0,
            phi: 0.02,
            lambda: 1.0,
            k: 1.0,
            beta: 40.0,
            model_scale: 0.9,
            kinematic_scale: None,
            initial_error: "measured".into(),
            singular_damping: 0.25,
        }
    }
}

/// Largest α, β accepted (the discrete loop at 1 ms is unstable far below this; the bound
/// only refuses typos).
pub const GAIN_MAX: f64 = 1.0e4;
/// Estimate factors accepted: a model off by more than a factor 2 is not "an estimate".
pub const SCALE_RANGE: (f64, f64) = (0.5, 2.0);

impl BacksteppingParams {
    /// Check every value; each error names the key and its range.
    pub fn validate(&self) -> Result<(), BacksteppingError> {
        self.robust_form()?;
        self.initial_error_source()?;
        let check = |key: &'static str, v: f64, lo: f64, hi: f64, range: &'static str| {
            if !(v >= lo && v <= hi) {
                Err(BacksteppingError::OutOfRange {
                    key,
                    range,
                    value: v,
                })
            } else {
                Ok(())
            }
        };
        check("alpha", self.alpha, 0.0, GAIN_MAX, "[0, 10000]")?;
        check("beta", self.beta, 0.0, GAIN_MAX, "[0, 10000]")?;
        check("phi", self.phi, 0.0, 10.0, "[0, 10] (0 = pure unit vector)")?;
        check("k", self.k, 0.0, 1000.0, "[0, 1000]")?;
        check(
            "singular_damping",
            self.singular_damping,
            0.0,
            1.0,
            "[0, 1] m (0 = the plain inverse)",
        )?;
        if !(self.lambda > 0.0 && self.lambda <= 1000.0) {
            return Err(BacksteppingError::OutOfRange {
                key: "lambda",
                range: "(0, 1000] (lambda > 0 makes e -> 0 on z = 0)",
                value: self.lambda,
            });
        }
        let (lo, hi) = SCALE_RANGE;
        check("model_scale", self.model_scale, lo, hi, "[0.5, 2]")?;
        check(
            "kinematic_scale",
            self.kinematic_scale(),
            lo,
            hi,
            "[0.5, 2]",
        )?;
        Ok(())
    }

    pub fn robust_form(&self) -> Result<RobustForm, BacksteppingError> {
        match RobustForm::from_name(&self.robust) {
            Some(f @ (RobustForm::Linear | RobustForm::UnitVector)) => Ok(f),
            _ => Err(BacksteppingError::RobustForm(self.robust.clone())),
        }
    }

    pub fn initial_error_source(&self) -> Result<InitialError, BacksteppingError> {
        InitialError::from_name(&self.initial_error)
            .ok_or_else(|| BacksteppingError::InitialError(self.initial_error.clone()))
    }

    /// The kinematic factor in effect.
    pub fn kinematic_scale(&self) -> f64 {
        self.kinematic_scale.unwrap_or(self.model_scale)
    }

    /// The estimated model's factors: lengths × kinematic_scale, every dynamic group ×
    /// model_scale.
    pub fn perturbation<const N: usize>(&self) -> ChainPerturbation<N> {
        ChainPerturbation::uniform(self.kinematic_scale(), self.model_scale)
    }
}
