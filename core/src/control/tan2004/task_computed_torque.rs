//! Task-level computed torque `u_t = D J⁻¹ (ẍ_d - J̇ q̇ + KVx e_x2 + KPx e_x1) + c + g`
//! (Tan, Xi & Wang 2004, eq. 2.3), controller name `task`.
//!
//! Friction is compensated at the desired joint velocity `J⁻¹ ẋ_d` (the paper's model has
//! none; see [`super::damped_least_squares::dls_torque`]).
//!
//! Task error: `e_x1 = [p_d - p; φ]` with `φ` the rotation vector (axis × angle) of
//! `R_d Rᵀ`, both in base coordinates, and `e_x2 = [v_d; ω_d] - J q̇` with the geometric
//! Jacobian. The rotation vector is the exponential-coordinate error: it is defined for
//! every pair of orientations (no representation singularity below π), equals the
//! quaternion vector-part error `2 ε` to first order, and its time derivative is
//! `ω_d - ω` to first order, so eq. 2.4 holds for small orientation errors.

use super::params::Tan2004Params;
use crate::control::{
    ControlDiagnostics, ControlInput, ControlMode, ControlOutput, Controller, Reference, Region,
    TaskReference,
};
use crate::model::{CycleTerms, JVec, Jacobian, RobotModel};
use nalgebra::{Isometry3, Matrix6, Vector6};

/// Task-space gains. `kp` in 1/s², `kv` in 1/s, ordered `(x, y, z, rx, ry, rz)`; they act on
/// accelerations (the law multiplies by the inertia), so the error dynamics is
/// `ë + KV ė + KP e = 0` per axis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TaskGains {
    pub kp: Vector6<f64>,
    pub kv: Vector6<f64>,
}

impl TaskGains {
    /// KPx and KVx of the paper (from the parameters).
    pub fn from_params(params: &Tan2004Params) -> Self {
        Self {
            kp: Vector6::from(params.kp_x),
            kv: Vector6::from(params.kv_x),
        }
    }
}

/// Pose error `[p_d - p; rotation vector of R_d Rᵀ]`, base coordinates.
pub fn pose_error(desired: &Isometry3<f64>, actual: &Isometry3<f64>) -> Vector6<f64> {
    let dp = desired.translation.vector - actual.translation.vector;
    let dr = (desired.rotation * actual.rotation.inverse()).scaled_axis();
    Vector6::new(dp.x, dp.y, dp.z, dr.x, dr.y, dr.z)
}

/// A task reference for any [`Reference`]: task references pass through; joint references
/// are mapped by `x_d = h(q_d)`, `ẋ_d = J(q_d) q̇_d`, `ẍ_d = J q̈_d + J̇ q̇_d`.
pub fn task_reference<const N: usize>(
    model: &dyn RobotModel<N>,
    reference: &Reference<N>,
) -> TaskReference {
    match reference {
        Reference::Task(task) => *task,
        Reference::Joint(joint) => {
            let jac = model.jacobian(&joint.q);
            TaskReference {
                pose: model.fk(&joint.q),
                twist: jac * joint.qd,
                accel: jac * joint.qdd + model.jdot_qd(&joint.q, &joint.qd),
            }
        }
    }
}

/// The commanded task acceleration `ẍ_d - J̇ q̇ + KV e_x2 + KP e_x1` and the pose error.
pub fn task_acceleration<const N: usize>(
    terms: &CycleTerms<N>,
    qd: &JVec<N>,
    reference: &TaskReference,
    gains: &TaskGains,
) -> (Vector6<f64>, Vector6<f64>) {
    task_acceleration_at(
        &terms.pose,
        &terms.jacobian,
        &terms.jdot_qd,
        qd,
        reference,
        gains,
    )
}

/// [`task_acceleration`] from the pose, Jacobian and `J̇ q̇` alone (no dynamics terms): used
/// where the tracked "arm" is a kinematic one, such as `sharifi2015`'s rest trajectory.
pub fn task_acceleration_at<const N: usize>(
    pose: &Isometry3<f64>,
    jacobian: &Jacobian<N>,
    jdot_qd: &Vector6<f64>,
    qd: &JVec<N>,
    reference: &TaskReference,
    gains: &TaskGains,
) -> (Vector6<f64>, Vector6<f64>) {
    let e1 = pose_error(&reference.pose, pose);
    let e2 = reference.twist - jacobian * qd;
    let a = reference.accel - jdot_qd + gains.kv.component_mul(&e2) + gains.kp.component_mul(&e1);
    (a, e1)
}

/// `J⁻¹ a` for a square (6 x 6) Jacobian by LU with partial pivoting, or the least-squares
/// solution through the normal equations (Cholesky) for other joint counts. `None` when J is
/// exactly singular.
pub fn solve_jacobian<const N: usize>(jac: &Jacobian<N>, a: &Vector6<f64>) -> Option<JVec<N>> {
    if N == 6 {
        let square = Matrix6::from_fn(|r, c| jac[(r, c)]);
        let x = square.lu().solve(a)?;
        x.iter()
            .all(|v| v.is_finite())
            .then(|| JVec::<N>::from_fn(|r, _| x[r]))
    } else {
        (jac.transpose() * jac)
            .cholesky()
            .map(|c| c.solve(&(jac.transpose() * a)))
    }
}

/// `(J⁻¹ a, J⁻¹ b)` with one factorisation (see [`solve_jacobian`]).
pub fn solve_jacobian_pair<const N: usize>(
    jac: &Jacobian<N>,
    a: &Vector6<f64>,
    b: &Vector6<f64>,
) -> Option<(JVec<N>, JVec<N>)> {
    if N == 6 {
        let lu = Matrix6::from_fn(|r, c| jac[(r, c)]).lu();
        let (x, y) = (lu.solve(a)?, lu.solve(b)?);
        let finite = x.iter().chain(y.iter()).all(|v| v.is_finite());
        finite.then(|| {
            (
                JVec::<N>::from_fn(|r, _| x[r]),
                JVec::<N>::from_fn(|r, _| y[r]),
            )
        })
    } else {
        let chol = (jac.transpose() * jac).cholesky()?;
        Some((
            chol.solve(&(jac.transpose() * a)),
            chol.solve(&(jac.transpose() * b)),
        ))
    }
}

/// Pure task-level computed torque, eq. 2.3, everywhere (no singularity handling: this is
/// the baseline that the paper's hybrid controller fixes).
#[derive(Clone, Copy, Debug)]
pub struct TaskComputedTorque {
    pub gains: TaskGains,
}

impl TaskComputedTorque {
    pub fn new(params: &Tan2004Params) -> Self {
        Self {
            gains: TaskGains::from_params(params),
        }
    }
}

impl<const N: usize> Controller<N> for TaskComputedTorque {
    fn name(&self) -> &'static str {
        "task"
    }

    fn takes_task_references(&self) -> bool {
        true
    }

    fn reset(&mut self, _model: &dyn RobotModel<N>, _q: &JVec<N>, _qd: &JVec<N>) {}

    fn step(&mut self, model: &dyn RobotModel<N>, input: &ControlInput<N>) -> ControlOutput<N> {
        let terms = model.cycle_terms(&input.q, &input.qd);
        let reference = task_reference(model, &input.reference);
        let (a, e1) = task_acceleration(&terms, &input.qd, &reference, &self.gains);
        // An exactly singular J has no inverse: the law is undefined there and says so
        // with a non-finite torque, which the torque guard turns into a fault hold.
        // Friction feed-forward at the desired joint velocity J⁻¹ ẋ_d, as in u_d and u_j.
        let nan = JVec::repeat(f64::NAN);
        let (qdd, qd_des) =
            solve_jacobian_pair(&terms.jacobian, &a, &reference.twist).unwrap_or((nan, nan));
        let tau = terms.mass * qdd + terms.coriolis + terms.gravity
            - crate::control::friction_at_reference(model, &input.q, &qd_des);
        let sc = model.singular_conditions(&input.q);
        ControlOutput {
            tau,
            diagnostics: ControlDiagnostics {
                mode: ControlMode::Task,
                region: Region::None,
                ms1: 0.0,
                ms2: 0.0,
                gamma: sc.values,
                lambda: 0.0,
                task_error: e1.fixed_rows::<3>(0).norm(),
                joint_error: f64::NAN,
                ..ControlDiagnostics::default()
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Translation3, UnitQuaternion, Vector3};

    #[test]
    fn pose_error_is_position_difference_and_rotation_vector() {
        let actual = Isometry3::from_parts(
            Translation3::new(0.1, 0.2, 0.3),
            UnitQuaternion::from_euler_angles(0.1, -0.2, 0.3),
        );
        let turn = UnitQuaternion::from_scaled_axis(Vector3::new(0.0, 0.0, 0.25));
        let desired =
            Isometry3::from_parts(Translation3::new(0.1, 0.25, 0.3), turn * actual.rotation);
        let e = pose_error(&desired, &actual);
        let expected = Vector6::new(0.0, 0.05, 0.0, 0.0, 0.0, 0.25);
        assert!((e - expected).norm() < 1e-12, "{e}");
    }

    #[test]
    fn square_solve_inverts_the_jacobian() {
        let jac = Jacobian::<6>::from_fn(|r, c| {
            if r == c {
                2.0
            } else {
                0.1 * (r as f64 - c as f64)
            }
        });
        let x = JVec::<6>::from_fn(|r, _| r as f64 - 2.5);
        let a = jac * x;
        let y = solve_jacobian(&jac, &a).unwrap();
        assert!((y - x).norm() < 1e-12);
    }
}
