//! The model-free impedance controller of Sharifi, Talebi & Doustmohammadi (2015), controller
//! name `sharifi2015`: `τ = τ_s + τ_f + τ̂_d` (16) on the rest trajectory of composition A.
//!
//! Per period, with `e = q − q_d`, `ė = q̇ − q̇_d`, the measured wrench ŵ (what the patient
//! applies to the end effector, base frame) and `τ̂_d = −Jᵀ(q) ŵ`:
//! - (17) `q̇_r = q̇_d − Λ e − l̂`, and `q̈_r = q̈_d − Λ ė − l̂̇` with (18) `l̂̇ = K_f τ̂_d − Ξ l̂`;
//! - (19)-(20) `z̄ = ė + Λ e + l̂ = q̇ − q̇_r`;
//! - (21) `τ_s = −(K1 ‖q̈_r‖ + K2 ‖q̇‖ ‖q̇_r‖ + K3 + K4 ‖q̇‖) ⊙ sat(z̄ / φ)` (φ = 0: sgn; K4 is
//!   the viscous-friction term (1) leaves out);
//! - (23) `τ_f = −K z̄`;
//! - the estimator l̂ is then advanced over the period (exact for τ̂_d held).
//!
//! No model term enters the torque: the model is used for the Jacobian (τ̂_d, the rest
//! trajectory) and, at construction, for the bounds the gains must exceed (22).
//!
//! Diagnostics (`extra`, see [`SHARIFI2015_DIAGNOSTICS`]): ‖z̄‖, ‖l̂‖, ‖ŵ‖ with
//! `ŵ = M_d (ż̄ + Ξ z̄)` = the impedance error (7) with the measured τ̂_d in place of τ_d
//! (ż̄ by a backward difference), the three torque parts, and the predicted steady
//! deflection `G_d⁻¹ Jᵀ ŵ` per joint.

use super::error::Sharifi2015Error;
use super::gains::{per_joint, GainBounds, ModelFreeGains};
use super::impedance::Impedance;
use super::params::Sharifi2015Params;
use super::rest_trajectory::RestTrajectory;
use crate::control::boundary_layer::sat_vector;
use crate::control::{
    ControlDiagnostics, ControlInput, ControlOutput, Controller, FirstOrderFilter, JointReference,
    Tan2004Params, DIAGNOSTIC_SLOTS,
};
use crate::model::{model_bounds, BoundsConfig, JVec, ModelBounds, RobotModel};

/// Names of the `extra` slots (6-joint robots; a 2-joint robot fills the first two
/// deflection slots and leaves the rest 0).
pub const SHARIFI2015_DIAGNOSTICS: [&str; 13] = [
    "z_bar_norm_rad_s",
    "l_hat_norm_rad_s",
    "w_hat_norm_nm",
    "tau_s_norm_nm",
    "tau_f_norm_nm",
    "tau_d_hat_norm_nm",
    "deflection_norm_rad",
    "predicted_deflection_1_rad",
    "predicted_deflection_2_rad",
    "predicted_deflection_3_rad",
    "predicted_deflection_4_rad",
    "predicted_deflection_5_rad",
    "predicted_deflection_6_rad",
];

/// Estimator period assumed until the first step tells the real one, s.
const INITIAL_PERIOD: f64 = 1e-3;

/// One step's intermediate signals (tests and diagnostics).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImpedanceSignals<const N: usize> {
    pub qd_r: JVec<N>,
    pub qdd_r: JVec<N>,
    pub z_bar: JVec<N>,
    pub l_hat: JVec<N>,
    pub tau_d_hat: JVec<N>,
    pub tau_s: JVec<N>,
    pub tau_f: JVec<N>,
}

/// The `sharifi2015` controller. `Copy`; a step never allocates.
#[derive(Clone, Copy, Debug)]
pub struct Sharifi2015<const N: usize> {
    impedance: Impedance<N>,
    gains: ModelFreeGains<N>,
    bounds: GainBounds<N>,
    /// K of (23), N m s/rad.
    k: JVec<N>,
    /// φ, rad/s.
    phi: JVec<N>,
    /// l̂ of (18): `ẏ = −Ξ y + K_f u`, u = τ̂_d.
    estimator: FirstOrderFilter<N>,
    rest: RestTrajectory<N>,
    z_bar_prev: Option<JVec<N>>,
    last: Option<ImpedanceSignals<N>>,
    last_rest: JointReference<N>,
}

impl<const N: usize> Sharifi2015<N> {
    /// Build from the parameters, the hybrid part's parameters (composition A) and the
    /// bounds of the model the controller will run on.
    pub fn new(
        params: &Sharifi2015Params,
        tan: &Tan2004Params,
        bounds: &ModelBounds,
    ) -> Result<Self, Sharifi2015Error> {
        let impedance = Impedance::new(
            &per_joint::<N>("md", &params.md)?,
            &per_joint::<N>("cd", &params.cd)?,
            &per_joint::<N>("gd", &params.gd)?,
        )?;
        if !(params.noise_budget.is_finite() && params.noise_budget >= 0.0) {
            return Err(Sharifi2015Error::Setting {
                key: "noise_budget",
                range: "finite values >= 0",
                value: params.noise_budget,
            });
        }
        let gain_bounds = GainBounds::from_bounds(bounds, params.noise_budget)?;
        let gains = ModelFreeGains::resolve(params, &gain_bounds)?;
        let k = per_joint::<N>("k", &params.k)?;
        for (i, x) in k.iter().enumerate() {
            if !(x.is_finite() && *x > 0.0) {
                return Err(Sharifi2015Error::OutOfRange {
                    key: "k",
                    joint: i + 1,
                    range: "finite values > 0 (K of (23) is positive definite)",
                    value: *x,
                });
            }
        }
        let phi = per_joint::<N>("phi", &params.phi)?;
        for (i, x) in phi.iter().enumerate() {
            if !(x.is_finite() && *x >= 0.0) {
                return Err(Sharifi2015Error::OutOfRange {
                    key: "phi",
                    joint: i + 1,
                    range: "finite values >= 0 (0 = sgn)",
                    value: *x,
                });
            }
        }
        let estimator = FirstOrderFilter::new(impedance.xi, impedance.kf, INITIAL_PERIOD)?;
        Ok(Self {
            impedance,
            gains,
            bounds: gain_bounds,
            k,
            phi,
            estimator,
            rest: RestTrajectory::new(tan),
            z_bar_prev: None,
            last: None,
            last_rest: JointReference::at_rest(JVec::zeros()),
        })
    }

    /// [`Self::new`] with the bounds of `model` sampled at `params.bounds_samples`
    /// configurations (safety factor 1).
    pub fn for_model(
        params: &Sharifi2015Params,
        tan: &Tan2004Params,
        model: &dyn RobotModel<N>,
    ) -> Result<Self, Sharifi2015Error> {
        let bounds = model_bounds(model, &bounds_config(params))?;
        Self::new(params, tan, &bounds)
    }

    pub fn impedance(&self) -> &Impedance<N> {
        &self.impedance
    }

    pub fn gains(&self) -> &ModelFreeGains<N> {
        &self.gains
    }

    /// The lower bounds (22) the gains were checked against.
    pub fn gain_bounds(&self) -> &GainBounds<N> {
        &self.bounds
    }

    pub fn feedback_gain(&self) -> &JVec<N> {
        &self.k
    }

    pub fn boundary_layer(&self) -> &JVec<N> {
        &self.phi
    }

    /// The last step's signals.
    pub fn signals(&self) -> Option<&ImpedanceSignals<N>> {
        self.last.as_ref()
    }

    /// The rest trajectory of the last step (q_d, q̇_d, q̈_d).
    pub fn rest_reference(&self) -> &JointReference<N> {
        &self.last_rest
    }

    /// Joint paths planned by the rest trajectory's hybrid part.
    pub fn replans(&self) -> u64 {
        self.rest.replans()
    }

    /// The impedance law (16)-(23) for one period on a given rest trajectory; advances l̂.
    pub fn impedance_torque(
        &mut self,
        model: &dyn RobotModel<N>,
        input: &ControlInput<N>,
        q_d: &JVec<N>,
        qd_d: &JVec<N>,
        qdd_d: &JVec<N>,
    ) -> (JVec<N>, ImpedanceSignals<N>) {
        if self.estimator.period() != input.dt && input.dt.is_finite() && input.dt > 0.0 {
            let y = *self.estimator.output();
            if let Ok(f) = FirstOrderFilter::new(self.impedance.xi, self.impedance.kf, input.dt) {
                self.estimator = f;
                self.estimator.reset(&y);
            }
        }
        let z = &self.impedance;
        let jac = model.jacobian(&input.q);
        let tau_d_hat = -(jac.transpose() * input.wrench);
        let e = input.q - q_d;
        let ed = input.qd - qd_d;
        let l_hat = *self.estimator.output();
        let l_hat_rate = self.estimator.rate(&tau_d_hat);
        let qd_r = qd_d - z.lambda.component_mul(&e) - l_hat;
        let qdd_r = qdd_d - z.lambda.component_mul(&ed) - l_hat_rate;
        let z_bar = input.qd - qd_r;
        let g = &self.gains;
        let qd_norm = input.qd.norm();
        let amplitude =
            g.k1 * qdd_r.norm() + g.k2 * (qd_norm * qd_r.norm()) + g.k3 + g.k4 * qd_norm;
        let tau_s = -amplitude.component_mul(&sat_vector(&z_bar, &self.phi));
        let tau_f = -self.k.component_mul(&z_bar);
        self.estimator.step(&tau_d_hat);
        let signals = ImpedanceSignals {
            qd_r,
            qdd_r,
            z_bar,
            l_hat,
            tau_d_hat,
            tau_s,
            tau_f,
        };
        (tau_s + tau_f + tau_d_hat, signals)
    }
}

/// The sampling settings `params` asks for.
pub fn bounds_config(params: &Sharifi2015Params) -> BoundsConfig {
    BoundsConfig {
        samples: params.bounds_samples,
        ..BoundsConfig::default()
    }
}

impl<const N: usize> Controller<N> for Sharifi2015<N> {
    fn name(&self) -> &'static str {
        "sharifi2015"
    }

    fn takes_task_references(&self) -> bool {
        true
    }

    fn diagnostic_names(&self) -> &'static [&'static str] {
        &SHARIFI2015_DIAGNOSTICS
    }

    fn reset(&mut self, model: &dyn RobotModel<N>, q: &JVec<N>, qd: &JVec<N>) {
        self.rest.reset(model, q, qd);
        self.estimator.reset(&JVec::zeros());
        self.z_bar_prev = None;
        self.last = None;
    }

    fn step(&mut self, model: &dyn RobotModel<N>, input: &ControlInput<N>) -> ControlOutput<N> {
        let rest = self
            .rest
            .step(model, input.t, input.dt, &input.reference, &input.goal);
        let r = rest.reference;
        self.last_rest = r;
        let (tau, s) = self.impedance_torque(model, input, &r.q, &r.qd, &r.qdd);
        // ŵ = M_d (ż̄ + Ξ z̄): (7) with τ̂_d, since l̃̇ + Ξ l̃ = K_f τ̃_d (19).
        let zbar_rate = match self.z_bar_prev {
            Some(prev) if input.dt > 0.0 => (s.z_bar - prev) / input.dt,
            _ => JVec::zeros(),
        };
        let w_hat = self
            .impedance
            .md
            .component_mul(&(zbar_rate + self.impedance.xi.component_mul(&s.z_bar)));
        self.z_bar_prev = Some(s.z_bar);
        self.last = Some(s);
        let predicted = self.impedance.steady_deflection(&s.tau_d_hat);
        let mut extra = [0.0; DIAGNOSTIC_SLOTS];
        extra[0] = s.z_bar.norm();
        extra[1] = s.l_hat.norm();
        extra[2] = w_hat.norm();
        extra[3] = s.tau_s.norm();
        extra[4] = s.tau_f.norm();
        extra[5] = s.tau_d_hat.norm();
        extra[6] = (input.q - r.q).norm();
        for i in 0..N.min(6) {
            extra[7 + i] = predicted[i];
        }
        ControlOutput {
            tau,
            diagnostics: ControlDiagnostics {
                mode: rest.decision.mode(),
                region: rest.decision.region,
                ms1: rest.decision.ms1,
                ms2: rest.decision.ms2,
                gamma: rest.gamma,
                lambda: rest.lambda,
                task_error: f64::NAN,
                joint_error: (input.q - r.q).norm(),
                extra,
            },
        }
    }
}
