//! `hyriso-adaptive` and `hyriso-robust`: the passivity-based task-space laws of the HyRiSo
//! review on the planar tip position of the `hyriso` robot, with the null-space subtasks of
//! a [`SubtaskSet`] (obstacles over the body's control points, joint limits; none: ψ_s = 0).
//!
//! ψ_s enters v through (I − J⁺J) and a = v̇ takes its full derivative, including
//! (I − J⁺J)ψ̇_s with ψ̇_s the central directional difference along q̇ ([`SlidingReference`]):
//! so ṡ = q̈ − a holds exactly and the passivity argument (H10) is the same with and without
//! subtasks (chosen; dropping ψ̇_s would leave a disturbance Y-term the laws do not cancel).
//!
//! Each step: the reference (a task reference, or a joint reference mapped through the
//! model: the hold) gives X_d, Ẋ_d, Ẍ_d; [`SlidingReference`] gives s, v, a; the regressor
//! Y_2(q, q̇, v, a) of the controller's *nominal* robot (its parameters set Θ_0 = 1 and the
//! normalisation); p = Y_2 Θ − K_s s with Θ the adaptive estimate (updated after the
//! command) or Θ_0 + δu; the generalised force is τ = A_nom p.
//!
//! The damping over the period (default [`SampledDamping::Implicit`], `sampled_damping.rs`):
//! the loop holds p for T, and −K_s s held for T diverges where T λ_max(M⁻¹ A K_s) > 2
//! (hyriso's straightening soft segments, HY2). So the damping is applied in its
//! backward-Euler form −A⁻¹ (G⁻¹ + T M̂⁻¹)⁻¹ s with G = A K_s and M̂ the nominal model's M(q),
//! and for the robust law G also carries the Spong term, which is itself a diagonal damping
//! (Y_2 Y_2ᵀ is diagonal: Y_2 is block-diagonal in rows): Y_2 δu = −β diag(‖y_2,i‖²) s,
//! β = ρ / max(ε, ‖Y_2ᵀ s‖). As T → 0 this is the published law exactly;
//! [`SampledDamping::Explicit`] is the published law as sampled.
//!
//! Actuation: τ_cmd = A_nom p on the wire; a plant whose actuators differ applies A_true p
//! (docs/hyriso.md, "Actuators").
//!
//! A task singularity (det(JJᵀ) below the refusal threshold) gives a NaN torque, which the
//! daemon's guard turns into a fault hold.

use super::passivity::{passivity_command, AdaptiveEstimate, SlidingGain, SpongTerm};
use super::regressor::{actuation_of, HyrisoRegressor, RowParameters};
use super::sampled_damping::{implicit_damping_force, SampledDamping};
use super::sliding::{PlanarReference, SlidingReference};
use super::subtasks::SubtaskSet;
use crate::control::{
    ControlDiagnostics, ControlInput, ControlMode, ControlOutput, Controller, Reference,
    DIAGNOSTIC_SLOTS,
};
use crate::model::{hyriso_from, Hyriso, HyrisoParams, JVec, RobotModel};
use nalgebra::Vector2;

/// Which law.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PassivityLaw {
    /// (9) with the adaptation law.
    Adaptive,
    /// (17)-(19), Spong's robust term.
    Robust,
}

impl PassivityLaw {
    pub fn name(self) -> &'static str {
        match self {
            Self::Adaptive => "hyriso-adaptive",
            Self::Robust => "hyriso-robust",
        }
    }
}

/// The constants of both laws (spec §3.2's starting values as defaults).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PassivityParams {
    /// Λ = λ I, 1/s. Spec: 5.
    pub lambda: f64,
    /// K_s per row, actuator units per rad/s. Spec: (1.0, 0.5, 0.1, 2.5, 0.05, 1.0).
    pub ks: [f64; 6],
    /// γ of Γ = γ I (adaptive). Spec: 1.
    pub gamma: f64,
    /// ρ (robust), normalised units; the theory wants ρ ≥ ‖Θ_0 − Θ_2‖ (spec: 1.2 × the true
    /// distance, 3.9 for the spec's HY1a model). Default 0.1 (chosen): with ε = 0.05 the
    /// sampled loop diverges within milliseconds for ρ ≥ 0.5 (1.0, the spec's value;
    /// docs/hyriso.md), and 0.1 is the largest tried that runs.
    pub rho: f64,
    /// ε (robust), actuator units × rad/s. Spec: 0.05.
    pub epsilon: f64,
}

impl Default for PassivityParams {
    fn default() -> Self {
        Self {
            lambda: 5.0,
            ks: [1.0, 0.5, 0.1, 2.5, 0.05, 1.0],
            gamma: 1.0,
            rho: 0.1,
            epsilon: 0.05,
        }
    }
}

/// `extra` slots.
pub const DIAGNOSTICS: [&str; 11] = [
    "task_error_m",
    "task_error_x_m",
    "task_error_y_m",
    "sliding_norm",
    "parameter_estimate_norm",
    "det_jjt_m4",
    "robust_term_norm",
    "ultimate_bound",
    "min_obstacle_distance_m",
    "obstacle_violation",
    "joint_limit_violation",
];

/// The controller.
pub struct HyrisoPassivity {
    law: PassivityLaw,
    sliding: SlidingReference,
    regressor: HyrisoRegressor,
    ks: SlidingGain,
    estimate: AdaptiveEstimate,
    spong: SpongTerm,
    actuation: JVec<6>,
    /// λ_min(Q), Q = D_0 + K_s of the nominal robot (diagonal), for δ.
    lambda_min_q: f64,
    /// The nominal robot, for the control points' kinematics (the uncertainty is in the
    /// dynamics and the actuators; lengths are known).
    body: Hyriso,
    subtasks: SubtaskSet,
    damping: SampledDamping,
    /// The last step's Y_2ᵀ s and δu (zero for the adaptive law): with the true Θ_2 (known
    /// in simulation only) they give the cross term sᵀY_2(Θ̃_0 + δu) of (20)-(22) (H11).
    last_y2t_s: RowParameters,
    last_delta_u: RowParameters,
}

impl HyrisoPassivity {
    /// `law` with `params` on a robot whose controller-side (nominal) parameters are
    /// `nominal`.
    pub fn new(law: PassivityLaw, params: &PassivityParams, nominal: &HyrisoParams) -> Self {
        Self {
            law,
            sliding: SlidingReference::planar(params.lambda),
            regressor: HyrisoRegressor::new(nominal),
            ks: SlidingGain::from(params.ks),
            estimate: AdaptiveEstimate::new(RowParameters::repeat(1.0), params.gamma),
            spong: SpongTerm {
                rho: params.rho,
                epsilon: params.epsilon,
            },
            actuation: actuation_of(nominal),
            lambda_min_q: {
                let a = actuation_of(nominal);
                let d = [0.0, 0.0, 0.0, nominal.damping[0], 0.0, nominal.damping[1]];
                (0..6)
                    .map(|i| d[i] / a[i] + params.ks[i])
                    .fold(f64::INFINITY, f64::min)
            },
            body: hyriso_from(nominal),
            subtasks: SubtaskSet::none(),
            damping: SampledDamping::Implicit,
            last_y2t_s: RowParameters::zeros(),
            last_delta_u: RowParameters::zeros(),
        }
    }

    /// The same controller with these subtasks.
    pub fn with_subtasks(mut self, subtasks: SubtaskSet) -> Self {
        self.subtasks = subtasks;
        self
    }

    /// The same controller with its damping applied `damping`-ly over the period (default
    /// [`SampledDamping::Implicit`]; `Explicit` is the published law as sampled).
    pub fn with_damping(mut self, damping: SampledDamping) -> Self {
        self.damping = damping;
        self
    }

    pub fn damping(&self) -> SampledDamping {
        self.damping
    }

    /// Replace the subtasks (between cycles; a `Copy` value: no allocation).
    pub fn set_subtasks(&mut self, subtasks: SubtaskSet) {
        self.subtasks = subtasks;
    }

    pub fn subtasks(&self) -> &SubtaskSet {
        &self.subtasks
    }

    /// The last step's (Y_2ᵀ s, δu) (H11's cross term with a known Θ̃_0).
    pub fn last_cross_term_factors(&self) -> (&RowParameters, &RowParameters) {
        (&self.last_y2t_s, &self.last_delta_u)
    }

    pub fn law(&self) -> PassivityLaw {
        self.law
    }

    /// Θ̂_2 (adaptive; Θ_0 = 1 for the robust law).
    pub fn estimate(&self) -> &RowParameters {
        &self.estimate.theta
    }

    /// The regressor (for tests and the scenario's true Θ_2).
    pub fn regressor(&self) -> &HyrisoRegressor {
        &self.regressor
    }

    /// The ultimate bound δ = √(ερ/(4 λ_min(Q))) of ‖s‖ for the robust law, Q = D_0 + K_s of
    /// the nominal robot (diagonal: D_0 = A⁻¹D).
    pub fn ultimate_bound(&self) -> f64 {
        self.spong.ultimate_bound(self.lambda_min_q)
    }

    fn planar_reference(&self, model: &dyn RobotModel<6>, r: &Reference<6>) -> PlanarReference {
        match r {
            Reference::Task(t) => PlanarReference {
                position: Vector2::new(t.pose.translation.x, t.pose.translation.y),
                velocity: Vector2::new(t.twist[0], t.twist[1]),
                acceleration: Vector2::new(t.accel[0], t.accel[1]),
            },
            Reference::Joint(j) => {
                let jac = self.sliding.jacobian(model, &j.q);
                let jdot_qd = model.jdot_qd(&j.q, &j.qd);
                PlanarReference {
                    position: self.sliding.position(model, &j.q),
                    velocity: jac * j.qd,
                    acceleration: jac * j.qdd + Vector2::new(jdot_qd[0], jdot_qd[1]),
                }
            }
        }
    }
}

impl Controller<6> for HyrisoPassivity {
    fn name(&self) -> &'static str {
        self.law.name()
    }

    fn takes_task_references(&self) -> bool {
        true
    }

    fn diagnostic_names(&self) -> &'static [&'static str] {
        &DIAGNOSTICS
    }

    /// The estimate is kept across a reset (what was learnt stays learnt); s, v, a need no
    /// state.
    fn reset(&mut self, _model: &dyn RobotModel<6>, _q: &JVec<6>, _qd: &JVec<6>) {}

    fn step(&mut self, model: &dyn RobotModel<6>, input: &ControlInput<6>) -> ControlOutput<6> {
        let r = self.planar_reference(model, &input.reference);
        let (subtasks, body) = (&self.subtasks, &self.body);
        let field = |q: &JVec<6>| subtasks.psi(body, q).0;
        let no_subtask = |_: &JVec<6>| JVec::<6>::zeros();
        let psi: &dyn Fn(&JVec<6>) -> JVec<6> = if subtasks.is_empty() {
            &no_subtask
        } else {
            &field
        };
        let status = (!subtasks.is_empty()).then(|| subtasks.psi(body, &input.q).1);
        let sig = match self.sliding.signals(model, &input.q, &input.qd, &r, psi) {
            Ok(sig) => sig,
            Err(_) => {
                return ControlOutput {
                    tau: JVec::repeat(f64::NAN),
                    diagnostics: ControlDiagnostics::default(),
                }
            }
        };
        let y = self.regressor.physical(&input.q, &input.qd, &sig.v, &sig.a);
        let y2 = self.regressor.per_row(&y);
        self.last_y2t_s = y2.transpose() * sig.s;
        // Θ of the command and the rows' damping in actuator units: K_s, plus for the robust
        // law the Spong term, which is a diagonal damping itself (Y_2 is block-diagonal in
        // rows, so Y_2 Y_2ᵀ = diag(‖y_2,i‖²) and Y_2 δu = −β diag(‖y_2,i‖²) s with
        // β = ρ / max(ε, ‖Y_2ᵀ s‖)).
        let (theta, gain, robust_norm) = match self.law {
            PassivityLaw::Adaptive => (self.estimate.theta, self.ks, f64::NAN),
            PassivityLaw::Robust => {
                let du = self.spong.delta_u(&y2, &sig.s);
                self.last_delta_u = du;
                let norm = du.norm();
                match self.damping {
                    SampledDamping::Explicit => (RowParameters::repeat(1.0) + du, self.ks, norm),
                    SampledDamping::Implicit => {
                        let beta = self.spong.rho / self.last_y2t_s.norm().max(self.spong.epsilon);
                        let gain = SlidingGain::from_fn(|i, _| {
                            self.ks[i] + beta * y2.row(i).norm_squared()
                        });
                        (RowParameters::repeat(1.0), gain, norm)
                    }
                }
            }
        };
        let p = match self.damping {
            SampledDamping::Explicit => passivity_command(&y2, &theta, &gain, &sig.s),
            SampledDamping::Implicit => {
                let g = self.actuation.component_mul(&gain);
                let m = self.body.mass_matrix(&input.q);
                let force = implicit_damping_force(&g, &m, input.dt, &sig.s);
                y2 * theta - force.component_div(&self.actuation)
            }
        };
        if self.law == PassivityLaw::Adaptive {
            self.estimate.adapt(&y2, &sig.s, input.dt);
        }
        let mut extra = [f64::NAN; DIAGNOSTIC_SLOTS];
        extra[0] = sig.e.norm();
        extra[1] = sig.e.x;
        extra[2] = sig.e.y;
        extra[3] = sig.s.norm();
        extra[4] = self.estimate.theta.norm();
        extra[5] = sig.det_jjt;
        extra[6] = robust_norm;
        extra[7] = match self.law {
            PassivityLaw::Robust => self.ultimate_bound(),
            PassivityLaw::Adaptive => f64::NAN,
        };
        if let Some(st) = status {
            extra[8] = st.min_obstacle_distance;
            extra[9] = f64::from(u8::from(st.obstacle_violation));
            extra[10] = f64::from(u8::from(st.joint_limit_violation));
        }
        ControlOutput {
            tau: self.actuation.component_mul(&p),
            diagnostics: ControlDiagnostics {
                mode: ControlMode::Task,
                gamma: [f64::NAN; 3],
                lambda: f64::NAN,
                task_error: sig.e.norm(),
                joint_error: f64::NAN,
                extra,
                ..ControlDiagnostics::default()
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::TaskReference;
    use crate::model::HyrisoPerturbation;
    use nalgebra::{Isometry3, Translation3, Vector6};

    fn input(q: JVec<6>, qd: JVec<6>, dt: f64) -> ControlInput<6> {
        let r = Reference::Task(TaskReference {
            pose: Isometry3::from_parts(Translation3::new(0.52, 0.29, 0.0), Default::default()),
            twist: Vector6::new(-0.03, 0.1, 0.0, 0.0, 0.0, 0.0),
            accel: Vector6::new(-0.2, -0.05, 0.0, 0.0, 0.0, 0.0),
        });
        ControlInput {
            t: 0.0,
            dt,
            q,
            qd,
            tau_measured: JVec::zeros(),
            wrench: Vector6::zeros(),
            reference: r,
            goal: r,
        }
    }

    /// The robust term is a diagonal damping: Y_2 Y_2ᵀ is diagonal (Y_2 is block-diagonal
    /// in rows), exactly, at random arguments. The implicit form folds it into G on that.
    #[test]
    fn the_per_row_regressor_has_a_diagonal_gram_matrix() {
        let reg = HyrisoRegressor::new(&HyrisoParams::nominal());
        let mut rnd = crate::control::hyriso::test_rng(0x0dd_ba11_5eed_0013);
        for _ in 0..10 {
            let v = |r: &mut dyn FnMut() -> f64| JVec::<6>::from_fn(|_, _| r());
            let (q, qd, vv, a) = (v(&mut rnd), v(&mut rnd), v(&mut rnd), v(&mut rnd));
            let y2 = reg.per_row(&reg.physical(&q, &qd, &vv, &a));
            let gram = y2 * y2.transpose();
            for i in 0..6 {
                assert!(gram[(i, i)] > 0.0);
                for j in 0..6 {
                    if i != j {
                        assert_eq!(gram[(i, j)], 0.0, "({i}, {j})");
                    }
                }
            }
        }
    }

    /// As the period vanishes the implicit laws are the published ones (both laws, the
    /// robust one inside and outside its boundary layer).
    #[test]
    fn the_implicit_laws_tend_to_the_published_ones_as_the_period_vanishes() {
        let nominal = HyrisoPerturbation::spec_nominal().apply(&HyrisoParams::nominal());
        let model = hyriso_from(&nominal);
        let q = JVec::<6>::from([-0.2966, 0.4820, 0.5247, 0.6474, 0.5419, 0.5335]);
        for (law, epsilon) in [
            (PassivityLaw::Adaptive, 0.05),
            (PassivityLaw::Robust, 0.05),
            (PassivityLaw::Robust, 1e3),
        ] {
            let params = PassivityParams {
                rho: 0.5,
                epsilon,
                ..PassivityParams::default()
            };
            for qd in [
                JVec::<6>::from([0.05, -0.1, 0.2, -0.3, 0.1, 0.2]),
                JVec::<6>::from([0.5, -1.0, 2.0, -3.0, 1.0, 2.0]),
            ] {
                let step = |d: SampledDamping, dt: f64| {
                    let mut c = HyrisoPassivity::new(law, &params, &nominal).with_damping(d);
                    c.step(&model, &input(q, qd, dt)).tau
                };
                let (e, i) = (
                    step(SampledDamping::Explicit, 1e-14),
                    step(SampledDamping::Implicit, 1e-14),
                );
                assert!(
                    (e - i).norm() <= 1e-6 * e.norm(),
                    "{law:?} eps {epsilon}: {e} vs {i}"
                );
                assert!(e.iter().all(|v| v.is_finite()));
            }
        }
    }
}
