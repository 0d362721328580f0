//! The four robust backstepping laws of Soltanpour & Shafiei (2009), reconstructed by the
//! spec (§1.3–1.6), in one controller type.
//!
//! Common structure (backstepping on the error system, the spec's (12)–(21)): with a position
//! error `e` and a velocity error `ė` (joint or task coordinates),
//! `z = ė + λ e` and the acceleration command `v = ẍ_d + λ ė + e + k z + u_r` (+ `β e` in the
//! sensor-free law (30)), `u_r` the robust term (22) in the configured reading
//! ([`RobustTerm`]: R1 `α z`, R2 `α z / max(‖z‖, φ)`). Then
//! - (25) `backstepping-joint`: `τ = M̂(q) v + Ĥ(q, q̇)`, e = q_d − q;
//! - (28) `backstepping-task`: `τ = M̂ Ĵ⁻¹ (v − Ĵ̇ q̇) + Ĥ`, e = X_d − X, ė = Ẋ_d − Ẋ with X, Ẋ
//!   measured;
//! - (29) `backstepping-task-jhat`: (28) with ė = Ẋ_d − Ĵ(q) q̇ (X still measured);
//! - (30) `backstepping-sensorless`: (29) with e = X_d − X̂_int, X̂_int = X̂(0) + ∫ Ĵ(q) q̇ dt
//!   (trapezoid over the control periods), i.e. ê(t) = ê(0) + ∫(Ẋ_d − Ĵ q̇).
//!
//! Models. Every hatted quantity (M̂, Ĥ = Ĉq̇ + ĝ − f̂, Ĵ, Ĵ̇q̇, X̂) comes from the estimated
//! model the controller holds (a perturbed copy of the robot: lengths × `kinematic_scale`,
//! dynamics × `model_scale`). The model the loop passes to [`Controller::step`] is used only
//! as the *measurement*: the end-effector sensor of (28)/(29) (X = fk(q), Ẋ = J(q) q̇ of
//! that model, exact) and the true task error of the diagnostics. Offline the scenario passes
//! the plant's model; live the daemon passes its robot model, which is the plant's when both
//! run the same robot (docs/soltanpour2009.md). Disturbances and friction act in the plant
//! only.
//!
//! Ĥ includes the estimated model's whole friction (viscous and Coulomb), not only the
//! viscous `F̂_d q̇` of (2): the spec's F̂_ud = 0 would drop the estimated Coulomb term; the
//! model gives no split (documented as a deviation).
//!
//! Near a singularity of the estimated Jacobian the task laws damp its inverse
//! ([`damped_inverse_solve`], `singular_damping`): the paper's circle keeps Ĵ regular for
//! (28)/(29), but (30) with scaled kinematics drives the *estimated* end effector to the
//! circle's far point, 1.84 m, outside the 0.9 estimate's 1.8 m reach; the plain inverse then
//! commanded 2.6e5 N m live (regression test
//! `regression_the_sensor_free_law_ran_away_at_the_estimates_workspace_boundary`).

use super::error::BacksteppingError;
use super::params::{BacksteppingParams, InitialError};
use crate::control::{
    ControlDiagnostics, ControlInput, ControlMode, ControlOutput, Controller, JointReference,
    Reference, RobustTerm, DIAGNOSTIC_SLOTS,
};
use crate::model::{min_eigenvalue, solve_spd, JMat, JVec, Jacobian, RobotModel, SerialChain};
use nalgebra::Vector6;

/// Which of the paper's laws a controller runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Law {
    /// (25): joint space.
    Joint,
    /// (28): task space, measured X and Ẋ.
    Task,
    /// (29): task space, measured X, Ĵ(q) q̇ in place of Ẋ.
    TaskJhat,
    /// (30): joint sensors only, the task error integrated from Ẋ_d − Ĵ(q) q̇.
    Sensorless,
}

impl Law {
    pub const ALL: [Law; 4] = [Law::Joint, Law::Task, Law::TaskJhat, Law::Sensorless];

    /// Registry name.
    pub fn name(self) -> &'static str {
        match self {
            Law::Joint => "backstepping-joint",
            Law::Task => "backstepping-task",
            Law::TaskJhat => "backstepping-task-jhat",
            Law::Sensorless => "backstepping-sensorless",
        }
    }

    pub fn from_name(name: &str) -> Option<Law> {
        Self::ALL.into_iter().find(|l| l.name() == name)
    }

    /// The paper's equation number.
    pub fn equation(self) -> u32 {
        match self {
            Law::Joint => 25,
            Law::Task => 28,
            Law::TaskJhat => 29,
            Law::Sensorless => 30,
        }
    }

    pub fn is_task(self) -> bool {
        self != Law::Joint
    }
}

/// `extra` slots of the task laws (28)–(30).
pub const TASK_DIAGNOSTICS: [&str; 10] = [
    "true_error_m",
    "computed_error_m",
    "error_difference_m",
    "velocity_error_difference_m_s",
    "z_norm_m_s",
    "u_r_norm_m_s2",
    "true_error_x_m",
    "true_error_y_m",
    "computed_error_x_m",
    "computed_error_y_m",
];

/// `extra` slots of the joint law (25): task errors of the joint reference mapped by the
/// measurement's kinematics (true) and by the estimate's (computed).
pub const JOINT_DIAGNOSTICS: [&str; 6] = [
    "true_task_error_m",
    "computed_task_error_m",
    "task_error_difference_m",
    "joint_error_rad",
    "z_norm_rad_s",
    "u_r_norm_rad_s2",
];

/// One step's signals (tests, diagnostics), in the law's coordinates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BacksteppingSignals<const N: usize> {
    /// The error the law used (computed), m or rad.
    pub e: JVec<N>,
    /// The velocity error the law used, m/s or rad/s.
    pub ed: JVec<N>,
    /// The true errors (from the measurement model), same units.
    pub e_true: JVec<N>,
    pub ed_true: JVec<N>,
    pub z: JVec<N>,
    pub u_r: JVec<N>,
    /// Acceleration command v, m/s² or rad/s².
    pub v: JVec<N>,
}

/// The robust backstepping controller (one of the four laws). A step never allocates.
#[derive(Clone, Debug)]
pub struct RobustBackstepping<const N: usize> {
    law: Law,
    estimate: SerialChain<N>,
    robust: RobustTerm<N>,
    /// λ, 1/s.
    lambda: f64,
    /// k, 1/s.
    k: f64,
    /// β of (30), 1/s² (0 for the other laws).
    beta: f64,
    initial: InitialError,
    /// σ_ε of the damped inverse of Ĵ (task laws), m.
    singular_damping: f64,
    /// Jacobian rows of the task coordinates (position rows of the task space).
    rows: [usize; N],
    /// (30): integrated estimated position and the last Ĵ q̇ (None before the first step).
    integrated: Option<(JVec<N>, JVec<N>)>,
    last: Option<BacksteppingSignals<N>>,
}

/// The position rows (< 3) of `model`'s task space, if there are exactly `N` of them.
fn position_rows<const N: usize>(model: &dyn RobotModel<N>) -> Option<[usize; N]> {
    model.task_space().position_rows::<N>()
}

fn pick<const N: usize>(v: &Vector6<f64>, rows: &[usize; N]) -> JVec<N> {
    JVec::from_fn(|i, _| v[rows[i]])
}

fn pick_jacobian<const N: usize>(j: &Jacobian<N>, rows: &[usize; N]) -> JMat<N> {
    JMat::from_fn(|i, c| j[(rows[i], c)])
}

/// `Ĵ⁻¹ b`, damped near a singularity of Ĵ: `(ĴᵀĴ + ρ² I)⁻¹ Ĵᵀ b` with
/// `ρ² = σ_ε² − σ²` while σ = σmin(Ĵ) < σ_ε (see `BacksteppingParams::singular_damping`).
/// NaN when Ĵ is exactly singular and undamped.
pub fn damped_inverse_solve<const N: usize>(jac: &JMat<N>, sigma_eps: f64, b: &JVec<N>) -> JVec<N> {
    let normal = jac.transpose() * jac;
    let sigma_sq = min_eigenvalue(&normal).max(0.0);
    let rho_sq = (sigma_eps * sigma_eps - sigma_sq).max(0.0);
    if rho_sq == 0.0 {
        return match jac.try_inverse() {
            Some(inv) => inv * b,
            None => JVec::repeat(f64::NAN),
        };
    }
    solve_spd(normal + JMat::<N>::identity() * rho_sq, jac.transpose() * b)
}

fn translation6(p: &nalgebra::Isometry3<f64>) -> Vector6<f64> {
    let t = p.translation.vector;
    Vector6::new(t.x, t.y, t.z, 0.0, 0.0, 0.0)
}

impl<const N: usize> RobustBackstepping<N> {
    /// Build `law` from `params` on the robot `truth` (the estimate is `truth` perturbed by
    /// the parameters' factors).
    pub fn new(
        law: Law,
        params: &BacksteppingParams,
        truth: &SerialChain<N>,
    ) -> Result<Self, BacksteppingError> {
        params.validate()?;
        let estimate = truth.perturbed(&params.perturbation::<N>())?;
        Self::with_estimate(law, params, estimate)
    }

    /// Build `law` with an explicit estimated model (the parameters' factors are ignored).
    pub fn with_estimate(
        law: Law,
        params: &BacksteppingParams,
        estimate: SerialChain<N>,
    ) -> Result<Self, BacksteppingError> {
        params.validate()?;
        let rows = match position_rows::<N>(&estimate) {
            Some(r) => r,
            None if law.is_task() => {
                return Err(BacksteppingError::TaskDimension {
                    law: law.name(),
                    rows: estimate.task_space().position_row_count(),
                    joints: N,
                })
            }
            None => [0; N],
        };
        let robust = RobustTerm::new(params.robust_form()?, params.alpha, params.phi)?;
        Ok(Self {
            law,
            estimate,
            robust,
            lambda: params.lambda,
            k: params.k,
            beta: if law == Law::Sensorless {
                params.beta
            } else {
                0.0
            },
            initial: params.initial_error_source()?,
            singular_damping: params.singular_damping,
            rows,
            integrated: None,
            last: None,
        })
    }

    pub fn law(&self) -> Law {
        self.law
    }

    /// The controller's estimated model.
    pub fn estimate(&self) -> &SerialChain<N> {
        &self.estimate
    }

    pub fn robust_term(&self) -> &RobustTerm<N> {
        &self.robust
    }

    /// The last step's signals.
    pub fn signals(&self) -> Option<&BacksteppingSignals<N>> {
        self.last.as_ref()
    }

    /// The backstepping core: `(z, u_r, v − ẍ_d)` for errors `e`, `ė`:
    /// `z = ė + λ e`, `u_r` the robust term, `v − ẍ_d = λ ė + e + k z + u_r + β e`.
    pub fn backstep(&self, e: &JVec<N>, ed: &JVec<N>) -> (JVec<N>, JVec<N>, JVec<N>) {
        let z = ed + e * self.lambda;
        let u_r = self.robust.eval(&z);
        let u = ed * self.lambda + e + z * self.k + u_r + e * self.beta;
        (z, u_r, u)
    }

    /// The task reference in the law's coordinates: (X_d, Ẋ_d, Ẍ_d). A joint reference is
    /// mapped through the measurement model.
    fn task_reference(
        &self,
        model: &dyn RobotModel<N>,
        reference: &Reference<N>,
    ) -> (JVec<N>, JVec<N>, JVec<N>) {
        match reference {
            Reference::Task(r) => (
                pick(&translation6(&r.pose), &self.rows),
                pick(&r.twist, &self.rows),
                pick(&r.accel, &self.rows),
            ),
            Reference::Joint(r) => {
                let j = model.jacobian(&r.q);
                (
                    pick(&translation6(&model.fk(&r.q)), &self.rows),
                    pick(&(j * r.qd), &self.rows),
                    pick(&(j * r.qdd + model.jdot_qd(&r.q, &r.qd)), &self.rows),
                )
            }
        }
    }

    fn step_task(
        &mut self,
        model: &dyn RobotModel<N>,
        input: &ControlInput<N>,
    ) -> ControlOutput<N> {
        let (q, qd) = (&input.q, &input.qd);
        let est = self.estimate.cycle_terms(q, qd);
        let jh = pick_jacobian(&est.jacobian, &self.rows);
        let xdot_hat = jh * qd;
        // The measurement (end-effector sensor).
        let x = pick(&translation6(&model.fk(q)), &self.rows);
        let xdot = pick(&(model.jacobian(q) * qd), &self.rows);
        let (xd, xd_dot, xd_dd) = self.task_reference(model, &input.reference);
        let e_true = xd - x;
        let ed_true = xd_dot - xdot;
        let (e, ed) = match self.law {
            Law::Task => (e_true, ed_true),
            Law::TaskJhat => (e_true, xd_dot - xdot_hat),
            _ => {
                let x_int = match self.integrated {
                    Some((x_prev, v_prev)) => x_prev + (v_prev + xdot_hat) * (0.5 * input.dt),
                    None => match self.initial {
                        InitialError::Estimated => pick(&translation6(&est.pose), &self.rows),
                        InitialError::Measured => x,
                    },
                };
                self.integrated = Some((x_int, xdot_hat));
                (xd - x_int, xd_dot - xdot_hat)
            }
        };
        let (z, u_r, u) = self.backstep(&e, &ed);
        let v = xd_dd + u;
        let jdot_qd = pick(&est.jdot_qd, &self.rows);
        let qdd = damped_inverse_solve(&jh, self.singular_damping, &(v - jdot_qd));
        let tau = est.mass * qdd + est.coriolis + est.gravity - self.estimate.friction(q, qd);
        let mut extra = [0.0; DIAGNOSTIC_SLOTS];
        extra[0] = e_true.norm();
        extra[1] = e.norm();
        extra[2] = (e_true - e).norm();
        extra[3] = (ed_true - ed).norm();
        extra[4] = z.norm();
        extra[5] = u_r.norm();
        for i in 0..N.min(2) {
            extra[6 + i] = e_true[i];
            extra[8 + i] = e[i];
        }
        self.last = Some(BacksteppingSignals {
            e,
            ed,
            e_true,
            ed_true,
            z,
            u_r,
            v,
        });
        ControlOutput {
            tau,
            diagnostics: ControlDiagnostics {
                mode: ControlMode::Task,
                gamma: [f64::NAN; 3],
                lambda: f64::NAN,
                task_error: e_true.norm(),
                joint_error: f64::NAN,
                extra,
                ..ControlDiagnostics::default()
            },
        }
    }

    fn step_joint(
        &mut self,
        model: &dyn RobotModel<N>,
        input: &ControlInput<N>,
    ) -> ControlOutput<N> {
        let (q, qd) = (&input.q, &input.qd);
        // The loop hands the joint law joint references; a task reference (not expected)
        // holds the measured position.
        let r = match input.reference {
            Reference::Joint(r) => r,
            Reference::Task(_) => JointReference::at_rest(*q),
        };
        let e = r.q - q;
        let ed = r.qd - qd;
        let (z, u_r, u) = self.backstep(&e, &ed);
        let v = r.qdd + u;
        let tau = self.estimate.inverse_dynamics(q, qd, &v, None);
        let true_task = translation6(&model.fk(&r.q)) - translation6(&model.fk(q));
        let computed_task =
            translation6(&self.estimate.fk(&r.q)) - translation6(&self.estimate.fk(q));
        let mut extra = [0.0; DIAGNOSTIC_SLOTS];
        extra[0] = true_task.norm();
        extra[1] = computed_task.norm();
        extra[2] = (true_task - computed_task).norm();
        extra[3] = e.norm();
        extra[4] = z.norm();
        extra[5] = u_r.norm();
        self.last = Some(BacksteppingSignals {
            e,
            ed,
            e_true: e,
            ed_true: ed,
            z,
            u_r,
            v,
        });
        ControlOutput {
            tau,
            diagnostics: ControlDiagnostics {
                mode: ControlMode::Joint,
                gamma: [f64::NAN; 3],
                lambda: f64::NAN,
                task_error: true_task.norm(),
                joint_error: e.norm(),
                extra,
                ..ControlDiagnostics::default()
            },
        }
    }
}

impl<const N: usize> Controller<N> for RobustBackstepping<N> {
    fn name(&self) -> &'static str {
        self.law.name()
    }

    fn takes_task_references(&self) -> bool {
        self.law.is_task()
    }

    fn diagnostic_names(&self) -> &'static [&'static str] {
        if self.law.is_task() {
            &TASK_DIAGNOSTICS
        } else {
            &JOINT_DIAGNOSTICS
        }
    }

    fn reset(&mut self, _model: &dyn RobotModel<N>, _q: &JVec<N>, _qd: &JVec<N>) {
        // (30) re-anchors its integrated position at the next step (ê(0) of the spec).
        self.integrated = None;
        self.last = None;
    }

    fn step(&mut self, model: &dyn RobotModel<N>, input: &ControlInput<N>) -> ControlOutput<N> {
        if self.law.is_task() {
            self.step_task(model, input)
        } else {
            self.step_joint(model, input)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::damped_inverse_solve;
    use crate::model::{JMat, JVec};

    /// The planar 2R Jacobian with links `l`, at `q`.
    fn jacobian_2r(l: f64, q: [f64; 2]) -> JMat<2> {
        let (s1, c1) = q[0].sin_cos();
        let (s12, c12) = (q[0] + q[1]).sin_cos();
        JMat::<2>::new(-l * s1 - l * s12, -l * s12, l * c1 + l * c12, l * c12)
    }

    #[test]
    fn damped_inverse_is_the_inverse_away_from_the_singularity_and_bounded_at_it() {
        let b = JVec::<2>::new(3.0, -2.0);
        // q2 = 1.0: σmin = 0.38 m > σε = 0.25 m, the plain inverse (bit for bit).
        let j = jacobian_2r(0.9, [0.3, 1.0]);
        assert_eq!(
            damped_inverse_solve(&j, 0.25, &b),
            j.try_inverse().unwrap() * b
        );
        // σε = 0 is the plain inverse; at the stretched arm it is not finite.
        let stretched = jacobian_2r(0.9, [0.3, 0.0]);
        assert!(damped_inverse_solve(&stretched, 0.0, &b)
            .iter()
            .any(|v| !v.is_finite()));
        // Damped at the singularity: |Ĵ# b| ≤ |b| / (2 σε).
        let x = damped_inverse_solve(&stretched, 0.2, &b);
        assert!(
            x.norm().is_finite() && x.norm() <= b.norm() / (2.0 * 0.2),
            "{x}"
        );
        // Continuous where the damping starts (σmin = σε): one side against the other.
        let (mut lo, mut hi) = (0.0, 1.0);
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            let s = (jacobian_2r(0.9, [0.3, mid]).transpose() * jacobian_2r(0.9, [0.3, mid]))
                .symmetric_eigenvalues()
                .min()
                .sqrt();
            if s < 0.2 {
                lo = mid
            } else {
                hi = mid
            }
        }
        let below = damped_inverse_solve(&jacobian_2r(0.9, [0.3, lo]), 0.2, &b);
        let above = damped_inverse_solve(&jacobian_2r(0.9, [0.3, hi]), 0.2, &b);
        assert!((below - above).norm() < 1e-9, "{below} vs {above}");
    }
}
