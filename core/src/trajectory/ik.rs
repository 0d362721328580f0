//! Inverse kinematics by damped least squares (Levenberg-Marquardt style Newton steps),
//! projected onto the joint position limits, used to check that task-space waypoints are
//! reachable.

use crate::model::{JVec, RobotModel, TaskSpace};
use nalgebra::{DMatrix, DVector, Isometry3, Vector6};

/// Settings of the IK solver.
#[derive(Clone, Copy, Debug, PartialEq, serde::Deserialize, serde::Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct IkConfig {
    /// Newton iterations before giving up.
    pub max_iterations: usize,
    /// Converged when the position error is below this, m.
    pub position_tolerance: f64,
    /// Converged when the orientation error (rotation angle) is below this, rad.
    pub orientation_tolerance: f64,
    /// Damping lambda of the least-squares step `dq = J^T (J J^T + lambda^2 I)^-1 e`
    /// (units: m for the position rows, rad for the orientation rows).
    pub damping: f64,
    /// Largest joint step per iteration, rad (keeps Newton inside the basin it started in).
    pub max_step: f64,
}

impl Default for IkConfig {
    fn default() -> Self {
        Self {
            max_iterations: 200,
            position_tolerance: 1e-6,
            orientation_tolerance: 1e-5,
            damping: 1e-3,
            max_step: 0.2,
        }
    }
}

/// Why the IK did not produce a solution.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IkFailure {
    pub iterations: usize,
    pub position_error: f64,
    pub orientation_error: f64,
}

/// Pose error `[p_target - p; rotation vector of R_target R^T]` restricted to `rows`.
fn pose_error(target: &Isometry3<f64>, pose: &Isometry3<f64>) -> Vector6<f64> {
    let dp = target.translation.vector - pose.translation.vector;
    let dr = (target.rotation * pose.rotation.inverse()).scaled_axis();
    Vector6::new(dp[0], dp[1], dp[2], dr[0], dr[1], dr[2])
}

/// The task-space error norms that count for this robot (position m, orientation rad).
fn error_norms(e: &Vector6<f64>, space: TaskSpace) -> (f64, f64) {
    match space {
        TaskSpace::Spatial => (e.fixed_rows::<3>(0).norm(), e.fixed_rows::<3>(3).norm()),
        TaskSpace::Planar { orientation } => {
            (e[0].hypot(e[1]), if orientation { e[5].abs() } else { 0.0 })
        }
    }
}

/// Solves `fk(q) = target` from `seed`, keeping `q` inside the model's position limits.
/// Converges to the solution in the seed's basin (the IK has many branches; the seed picks
/// one, which is what a continuous trajectory needs).
pub fn solve_ik<const N: usize>(
    model: &dyn RobotModel<N>,
    target: &Isometry3<f64>,
    seed: &JVec<N>,
    config: &IkConfig,
) -> Result<JVec<N>, IkFailure> {
    let limits = model.limits();
    let rows = model.task_space().rows();
    let mut q = *seed;
    for i in 0..N {
        q[i] = q[i].clamp(limits.q_min[i], limits.q_max[i]);
    }
    let m = rows.len();
    let lambda2 = config.damping * config.damping;
    let mut last = (f64::INFINITY, f64::INFINITY);
    for iter in 0..=config.max_iterations {
        let e6 = pose_error(target, &model.fk(&q));
        let (ep, eo) = error_norms(&e6, model.task_space());
        last = (ep, eo);
        if ep <= config.position_tolerance && eo <= config.orientation_tolerance {
            return Ok(q);
        }
        if iter == config.max_iterations {
            break;
        }
        let j6 = model.jacobian(&q);
        // Build the task rows (small dynamic matrices: this runs in the request thread).
        let j = DMatrix::from_fn(m, N, |r, c| j6[(rows[r], c)]);
        let e = DVector::from_fn(m, |r, _| e6[rows[r]]);
        let jjt = &j * j.transpose() + DMatrix::identity(m, m) * lambda2;
        let Some(chol) = jjt.cholesky() else { break };
        let dq = j.transpose() * chol.solve(&e);
        let largest = dq.amax();
        let scale = if largest > config.max_step {
            config.max_step / largest
        } else {
            1.0
        };
        for k in 0..N {
            q[k] = (q[k] + scale * dq[k]).clamp(limits.q_min[k], limits.q_max[k]);
        }
    }
    Err(IkFailure {
        iterations: config.max_iterations,
        position_error: last.0,
        orientation_error: last.1,
    })
}
