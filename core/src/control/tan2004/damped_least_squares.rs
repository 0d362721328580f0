//! Damped-least-squares task-level control
//! `u_d = D J# (ẍ_d - J̇ q̇ + KVx e_x2 + KPx e_x1) + c + g` with
//! `J# = (JᵀJ + λ ms1 I)⁻¹ Jᵀ` (Tan, Xi & Wang 2004, eq. 3.1), controller name `dls`.
//!
//! The damping is variable: `λ(γ) = -(λ_max/γ_min) γ + λ_max` from the singular conditions
//! (see [`super::switching`]) or, as an option, `λ(σ)` from the smallest singular value of
//! J. With ms1 = 0 (Ω0) `u_d` is exactly `u_t` (eq. 2.3).

use super::params::{DampingSource, Tan2004Params};
use super::switching::{SwitchDecision, Switching};
use super::task_computed_torque::{
    solve_jacobian, solve_jacobian_pair, task_acceleration, task_reference, TaskGains,
};
use crate::control::{ControlDiagnostics, ControlInput, ControlMode, ControlOutput, Controller};
use crate::model::{CycleTerms, JMat, JVec, Jacobian, RobotModel};
use nalgebra::{Matrix6, Vector6};

/// `(JᵀJ + λ I)⁻¹ Jᵀ a`. For `λ = 0` this is `J⁻¹ a` (square J). Non-finite when the
/// system is exactly singular with no damping.
pub fn damped_solve<const N: usize>(jac: &Jacobian<N>, lambda: f64, a: &Vector6<f64>) -> JVec<N> {
    if lambda <= 0.0 {
        return solve_jacobian(jac, a).unwrap_or(JVec::repeat(f64::NAN));
    }
    let normal = jac.transpose() * jac + JMat::<N>::identity() * lambda;
    let rhs = jac.transpose() * a;
    match normal.cholesky() {
        Some(chol) => chol.solve(&rhs),
        None => JVec::repeat(f64::NAN),
    }
}

/// [`damped_solve`] for two right-hand sides with one factorisation: `(J# a, J# b)`.
pub fn damped_solve_pair<const N: usize>(
    jac: &Jacobian<N>,
    lambda: f64,
    a: &Vector6<f64>,
    b: &Vector6<f64>,
) -> (JVec<N>, JVec<N>) {
    let nan = || (JVec::repeat(f64::NAN), JVec::repeat(f64::NAN));
    if lambda <= 0.0 {
        return match solve_jacobian_pair(jac, a, b) {
            Some(pair) => pair,
            None => nan(),
        };
    }
    let normal = jac.transpose() * jac + JMat::<N>::identity() * lambda;
    match normal.cholesky() {
        Some(chol) => (
            chol.solve(&(jac.transpose() * a)),
            chol.solve(&(jac.transpose() * b)),
        ),
        None => nan(),
    }
}

/// Smallest singular value of a 6 x 6 Jacobian (NaN for other shapes).
pub fn smallest_singular_value<const N: usize>(jac: &Jacobian<N>) -> f64 {
    if N != 6 {
        return f64::NAN;
    }
    let square = Matrix6::from_fn(|r, c| jac[(r, c)]);
    square.singular_values().min()
}

/// The damping factor actually used: condition-based from the switching layer, or
/// singular-value-based `λ(σ) = max(0, λ_max (1 - σ/σ_min))` while ms1 = 1.
pub fn damping<const N: usize>(
    params: &Tan2004Params,
    decision: &SwitchDecision,
    jac: &Jacobian<N>,
) -> f64 {
    match params.damping_source {
        DampingSource::SingularCondition => decision.lambda,
        DampingSource::SingularValue => {
            if decision.ms1 < 0.5 {
                return 0.0;
            }
            let sigma = smallest_singular_value(jac);
            if sigma.is_nan() {
                return decision.lambda;
            }
            let lambda_max = params.lambda_max.iter().copied().fold(0.0, f64::max);
            (lambda_max * (1.0 - sigma / params.sigma_min)).max(0.0)
        }
    }
}

/// `u_d` for one cycle from precomputed terms: returns the torque, the damping used and the
/// task position error norm.
///
/// Friction is compensated at the desired joint velocity `J# ẋ_d`, as the joint-level law
/// `u_j` does at `q̇_d`: the paper's model has no friction term, but the PUMA's reflected
/// Coulomb friction is up to 25 N m, and a feed-forward present in one law and absent in the
/// other would kick the arm at every switch.
pub fn dls_torque<const N: usize>(
    model: &dyn RobotModel<N>,
    params: &Tan2004Params,
    gains: &TaskGains,
    decision: &SwitchDecision,
    terms: &CycleTerms<N>,
    q: &JVec<N>,
    qd: &JVec<N>,
    reference: &crate::control::TaskReference,
) -> (JVec<N>, f64, f64) {
    let (a, e1) = task_acceleration(terms, qd, reference, gains);
    let lambda = damping(params, decision, &terms.jacobian) * decision.ms1;
    let (qdd, qd_des) = damped_solve_pair(&terms.jacobian, lambda, &a, &reference.twist);
    let tau = terms.mass * qdd + terms.coriolis + terms.gravity
        - crate::control::friction_at_reference(model, q, &qd_des);
    (tau, lambda, e1.fixed_rows::<3>(0).norm())
}

/// Damped-least-squares control alone (eq. 3.1 in every region, no joint-level fallback):
/// the baseline that cannot reach or stay at a singular configuration.
#[derive(Clone, Copy, Debug)]
pub struct DampedLeastSquares {
    pub params: Tan2004Params,
    pub gains: TaskGains,
    switching: Switching,
}

impl DampedLeastSquares {
    pub fn new(params: &Tan2004Params) -> Self {
        Self {
            params: *params,
            gains: TaskGains::from_params(params),
            switching: Switching::new(params),
        }
    }
}

impl<const N: usize> Controller<N> for DampedLeastSquares {
    fn name(&self) -> &'static str {
        "dls"
    }

    fn takes_task_references(&self) -> bool {
        true
    }

    fn reset(&mut self, model: &dyn RobotModel<N>, q: &JVec<N>, _qd: &JVec<N>) {
        self.switching.reset(&model.singular_conditions(q).values);
    }

    fn step(&mut self, model: &dyn RobotModel<N>, input: &ControlInput<N>) -> ControlOutput<N> {
        let terms = model.cycle_terms(&input.q, &input.qd);
        let gamma = model.singular_conditions(&input.q).values;
        // ms2 is evaluated for the diagnostics (where the hybrid controller would be) but
        // not acted on.
        let decision = self.switching.update(&gamma);
        let reference = task_reference(model, &input.reference);
        let (tau, lambda, task_error) = dls_torque(
            model,
            &self.params,
            &self.gains,
            &decision,
            &terms,
            &input.q,
            &input.qd,
            &reference,
        );
        let mode = if decision.ms1 > 0.5 {
            ControlMode::DampedLeastSquares
        } else {
            ControlMode::Task
        };
        ControlOutput {
            tau,
            diagnostics: ControlDiagnostics {
                mode,
                region: decision.region,
                ms1: decision.ms1,
                ms2: 0.0,
                gamma,
                lambda,
                task_error,
                joint_error: f64::NAN,
                ..ControlDiagnostics::default()
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn damped_solve_matches_the_closed_form_and_stays_bounded_at_a_singularity() {
        // Rank-deficient J (last column zero): undamped inverse does not exist.
        let mut jac = Jacobian::<6>::identity();
        jac[(5, 5)] = 0.0;
        let a = Vector6::new(1.0, 2.0, 3.0, 4.0, 5.0, 6.0);
        assert!(damped_solve(&jac, 0.0, &a)[0].is_nan());
        let x = damped_solve(&jac, 0.5, &a);
        // (1 + 0.5)^-1 * a_i on the regular axes, 0 on the singular one.
        for i in 0..5 {
            assert!((x[i] - a[i] / 1.5).abs() < 1e-12);
        }
        assert!(x[5].abs() < 1e-12);
    }

    #[test]
    fn smallest_singular_value_of_a_diagonal_jacobian() {
        let jac = Jacobian::<6>::from_diagonal(&Vector6::new(3.0, 2.0, 0.5, 1.0, 4.0, 0.25));
        assert!((smallest_singular_value(&jac) - 0.25).abs() < 1e-12);
    }
}
