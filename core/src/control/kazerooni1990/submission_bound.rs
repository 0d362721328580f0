//! The stability bound (14) checked when a trajectory is submitted for the compliance
//! controller: inf σmin(J Kp⁻¹ Jᵀ) along the interpolated path against σmax(Q) of the
//! configured H (its DC gain H0, first order), and what to do when it fails
//! (`[controllers.compliance] bound = "reject" | "warn"`).
//!
//! The path is sampled every [`BOUND_SAMPLE_PERIOD_S`] from 0 to the end (the end included),
//! as the offline scenario samples its commanded path: joint trajectories at their spline;
//! task trajectories at the inverse kinematics of the commanded pose (the paper evaluates the
//! bound "at each point in the commanded trajectory"), seeded with the joint spline (same
//! branch), falling back to the joint spline where the pose has no solution. Runs on the
//! daemon's validation worker, never in the loop (it allocates the IK's and the path's
//! buffers).

use serde::{Deserialize, Serialize};

use super::error::ComplianceError;
use super::params::ComplianceParams;
use crate::control::Reference;
use crate::model::{path_compliance_bound, sigma_max_q_first_order, JVec, PathBound, RobotModel};
use crate::trajectory::{solve_ik, IkConfig, Trajectory, TrajectoryError};

/// Sampling period of the path the bound is evaluated on, s (the offline scenario's).
pub const BOUND_SAMPLE_PERIOD_S: f64 = 0.01;

/// What the validator does when the bound (14) fails along a submitted path.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum BoundPolicy {
    /// Refuse the trajectory, naming where the bound fails and the admissible H0. The
    /// default: the condition is only sufficient (H0 = 0.0005 violates it and is stable), but
    /// a violated bound means nothing guarantees stable contact, and a refused trajectory
    /// moves nothing; `warn` is the explicit opt-in to run outside the guarantee.
    #[default]
    Reject,
    /// Accept, and carry the violation in the accepted reply as a warning.
    Warn,
}

impl BoundPolicy {
    pub fn name(self) -> &'static str {
        match self {
            BoundPolicy::Reject => "reject",
            BoundPolicy::Warn => "warn",
        }
    }
}

/// The check the validator runs for the compliance controller: its Kp and σmax(Q).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SubmissionBound<const N: usize> {
    /// Kp of (2), N m/rad per joint (diagonal).
    pub kp: JVec<N>,
    /// σmax(Q) of the configured H, m/N (H0 for the first-order H of (15)).
    pub sigma_max_q: f64,
    pub policy: BoundPolicy,
}

/// The bound along one submitted trajectory.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SubmittedBound<const N: usize> {
    pub path: PathBound<N>,
    pub sigma_max_q: f64,
    /// Time of the sample where the infimum is, s from the trajectory's start.
    pub at_t: f64,
    /// The client point starting the segment where the infimum is (0 in the approach segment
    /// the daemon prepended).
    pub at_point: usize,
}

impl<const N: usize> SubmittedBound<N> {
    /// inf σmin / σmax(Q): above 1 the sufficient condition (14) holds (infinite for H0 = 0).
    pub fn margin(&self) -> f64 {
        self.path.margin(self.sigma_max_q)
    }

    pub fn satisfied(&self) -> bool {
        self.path.satisfied_by(self.sigma_max_q)
    }

    /// The rejection (also the text of the warning).
    pub fn violation(&self) -> TrajectoryError {
        TrajectoryError::ComplianceBound {
            point: self.at_point,
            t: self.at_t,
            sample: self.path.at_index,
            samples: self.path.samples,
            q: self.path.at_q.as_slice().to_vec(),
            inf_sigma_min: self.path.inf_sigma_min,
            sigma_max_q: self.sigma_max_q,
        }
    }

    /// What the accepted reply says about the bound.
    pub fn summary(&self) -> String {
        if self.satisfied() {
            format!(
                "compliance bound (14) holds: margin {:.3} (inf sigma_min {:.3e} m/N at t = {:.3} s, sigma_max(Q) {:.3e} m/N)",
                self.margin(),
                self.path.inf_sigma_min,
                self.at_t,
                self.sigma_max_q
            )
        } else {
            format!("warning: {}", self.violation())
        }
    }
}

impl<const N: usize> SubmissionBound<N> {
    /// The check for the compliance controller built from `params` (validated as the
    /// controller validates them).
    pub fn from_params(params: &ComplianceParams) -> Result<Self, ComplianceError> {
        params.validate_scalars()?;
        Ok(Self {
            kp: params.kp::<N>()?,
            sigma_max_q: sigma_max_q_first_order(&[params.h0]),
            policy: params.bound,
        })
    }

    /// The bound along `traj`'s interpolated path.
    pub fn evaluate(
        &self,
        model: &dyn RobotModel<N>,
        traj: &Trajectory<N>,
    ) -> Result<SubmittedBound<N>, ComplianceError> {
        let duration = traj.duration();
        let steps = (duration / BOUND_SAMPLE_PERIOD_S).ceil().max(0.0) as usize;
        let times: Vec<f64> = (0..=steps)
            .map(|k| (k as f64 * BOUND_SAMPLE_PERIOD_S).min(duration))
            .collect();
        // Converged to well below a micrometre: σmin is flat where the arm holds still (after
        // the slide), and a looser solve would move the infimum's sample within that plateau.
        let ik = IkConfig {
            position_tolerance: 1e-12,
            ..IkConfig::default()
        };
        let qs = times.iter().map(|&t| {
            let seed = traj.sample_joint(t).q;
            match traj.sample(t) {
                Reference::Task(r) => solve_ik(model, &r.pose, &seed, &ik).unwrap_or(seed),
                Reference::Joint(_) => seed,
            }
        });
        let path = path_compliance_bound(model, &self.kp, qs)?;
        let at_t = times[path.at_index];
        // The knot segment holding `at_t`, as a client point (knots before the client's
        // first point are the approach segment: point 0).
        let knots = traj.knot_times();
        let segment = knots.iter().rposition(|&k| k <= at_t).unwrap_or(0);
        let segment = segment.min(knots.len().saturating_sub(2));
        Ok(SubmittedBound {
            path,
            sigma_max_q: self.sigma_max_q,
            at_t,
            at_point: segment.saturating_sub(traj.prepended()),
        })
    }

    /// Evaluate and apply the policy: `Err` when the bound fails and the policy rejects.
    pub fn check(
        &self,
        model: &dyn RobotModel<N>,
        traj: &Trajectory<N>,
    ) -> Result<SubmittedBound<N>, TrajectoryError> {
        let b = self
            .evaluate(model, traj)
            .map_err(|e| TrajectoryError::Malformed {
                point: None,
                joint: None,
                message: format!("[controllers.compliance]: {e}"),
            })?;
        match self.policy {
            BoundPolicy::Reject if !b.satisfied() => Err(b.violation()),
            _ => Ok(b),
        }
    }
}
