//! `[controllers.sharifi2015]`: the desired impedance, the boundary layer, the feedback gain,
//! the model-free gains (explicit, or derived from the model's bounds with margins) and
//! the noise budget. Defaults are the spec's chosen values for the PUMA 560 (the paper gives
//! none; docs/sharifi2015.md, "Parameters").

use serde::{Deserialize, Serialize};

/// Settings of the `sharifi2015` controller. Per-joint lists take one value (all joints) or
/// one per joint.
#[derive(Clone, Debug, PartialEq, Deserialize, Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct Sharifi2015Params {
    /// Desired inertia M_d, kg m² per joint (> 0). Chosen: diag(2, 2, 1, 0.2, 0.2, 0.2).
    pub md: Vec<f64>,
    /// Desired damping C_d, N m s/rad per joint (> 0, and C_d ≥ 2 √(M_d G_d): the
    /// factorisation (10) needs a critically or over-damped impedance). Chosen: ζ = 1.
    pub cd: Vec<f64>,
    /// Desired stiffness G_d, N m/rad per joint (> 0). Chosen: ω_n = 10 rad/s.
    pub gd: Vec<f64>,
    /// Boundary layer φ of sat(z̄/φ) in (21), rad/s per joint (≥ 0; 0 = the paper's sgn).
    /// Chosen: 0.03 (the 1 ms loop needs (k3/φ + k) T / M_ii,min < 1).
    pub phi: Vec<f64>,
    /// Feedback gain K of (23), N m s/rad per joint (> 0).
    pub k: Vec<f64>,
    /// K1 of (21), kg m² per joint. Empty: `k1_margin` × the row bound of M.
    pub k1: Vec<f64>,
    /// K2 of (21), kg m² (N m s²/rad²) per joint. Empty: `k2_margin` × the row bound of C,
    /// at least `k2_floor`.
    pub k2: Vec<f64>,
    /// K3 of (21), N m per joint. Empty: `k3_margin` × (row bound of g + Coulomb friction +
    /// `noise_budget`).
    pub k3: Vec<f64>,
    /// K4, N m s/rad per joint: `K4 ‖q̇‖` added to the switching amplitude for the viscous
    /// friction (1) does not model. Empty: `k4_margin` × the viscous coefficient.
    pub k4: Vec<f64>,
    /// Margins of the derived gains over the sampled bounds (≥ 1).
    pub k1_margin: f64,
    pub k2_margin: f64,
    pub k3_margin: f64,
    pub k4_margin: f64,
    /// Smallest derived K2 entry, kg m² (the PUMA's wrist rows of C are ~0).
    pub k2_floor: f64,
    /// k_d of Assumption 1 budgeted in K3: the bound of the interaction-torque measurement
    /// error, N m (≥ 0).
    pub noise_budget: f64,
    /// Accept K1..K4 below the bounds of the model (22) (the theorem then does not apply).
    pub allow_below_bounds: bool,
    /// Joint configurations sampled for the bounds (`model_bounds`, safety factor 1).
    pub bounds_samples: usize,
}

impl Default for Sharifi2015Params {
    fn default() -> Self {
        Self {
            md: vec![2.0, 2.0, 1.0, 0.2, 0.2, 0.2],
            cd: vec![40.0, 40.0, 20.0, 4.0, 4.0, 4.0],
            gd: vec![200.0, 200.0, 100.0, 20.0, 20.0, 20.0],
            phi: vec![0.03],
            k: vec![40.0, 40.0, 20.0, 2.0, 2.0, 2.0],
            k1: Vec::new(),
            k2: Vec::new(),
            k3: Vec::new(),
            k4: Vec::new(),
            k1_margin: 1.5,
            k2_margin: 1.5,
            k3_margin: 1.2,
            k4_margin: 1.2,
            k2_floor: 0.01,
            noise_budget: 1.0,
            allow_below_bounds: false,
            bounds_samples: 3000,
        }
    }
}

/// Largest `bounds_samples` (the bounds are computed when the controller table is built).
pub const BOUNDS_SAMPLES_MAX: usize = 100_000;
