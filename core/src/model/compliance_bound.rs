//! Kazerooni's (1990) sufficient condition for stable contact of a compliance-controlled arm
//! against a stiff environment, eq. (14):
//!
//! ```text
//! σmax(Q) < inf over the commanded path of σmin(J Kp⁻¹ Jᵀ)
//! ```
//!
//! `J` is the square position Jacobian (the task space's translational rows, one per joint:
//! the planar arms), `Kp` the torque-level position gain (N m/rad, symmetric positive
//! definite), so `J Kp⁻¹ Jᵀ` is the arm's Cartesian compliance under its PD, m/N; `Q` the
//! matrix of peak gains of the compliance `H(s)` (`Q_ij = sup_ω |H_ij(jω)|`; for a first-order
//! low pass its DC gain H0). σmin of a symmetric positive semi-definite matrix is its smallest
//! eigenvalue (cyclic Jacobi, `symmetric_eigen.rs`): fixed-size and allocation-free, so the
//! loop can evaluate it every cycle (the online margin).
//!
//! (13) and (14) are the same condition when `J` is invertible: `J Kp⁻¹ Jᵀ` is the inverse of
//! `J⁻ᵀ Kp J⁻¹`, so `σmin(J Kp⁻¹ Jᵀ) = 1 / σmax(J⁻ᵀ Kp J⁻¹)` (claim K2, tested).

use super::symmetric_eigen::{max_eigenvalue, min_eigenvalue};
use super::{JMat, JVec, RobotModel};
use thiserror::Error;

/// Why the bound cannot be evaluated.
#[derive(Clone, Debug, PartialEq, Error)]
pub enum ComplianceBoundError {
    #[error(
        "compliance bound: robot {robot} has {rows} translational task rows for {joints} joints \
         (the bound needs a square position Jacobian: a planar arm with 2 joints)"
    )]
    TaskDimension {
        robot: String,
        rows: usize,
        joints: usize,
    },
    #[error("compliance bound: kp must be symmetric positive definite (N m/rad); got {kp}")]
    Gain { kp: String },
    #[error("compliance bound: the path is empty")]
    EmptyPath,
}

/// The compliance `C = J Kp⁻¹ Jᵀ` (m/N) at `q`, with the rows it was taken from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CartesianCompliance<const N: usize> {
    pub matrix: JMat<N>,
    /// Task rows of the 6-row Jacobian (`[v; ω]`) the matrix's rows and columns are.
    pub rows: [usize; N],
}

impl<const N: usize> CartesianCompliance<N> {
    /// σmin(J Kp⁻¹ Jᵀ), m/N (0 at a singularity).
    pub fn sigma_min(&self) -> f64 {
        min_eigenvalue(&self.matrix).max(0.0)
    }

    /// σmax(J Kp⁻¹ Jᵀ), m/N.
    pub fn sigma_max(&self) -> f64 {
        max_eigenvalue(&self.matrix)
    }

    /// The compliance along the unit direction `n` of the task rows, `nᵀ C n`, m/N (the static
    /// normal compliance against a frictionless wall with normal `n`).
    pub fn along(&self, n: &JVec<N>) -> f64 {
        (n.transpose() * self.matrix * n)[0]
    }
}

/// The inverse of a position gain (N m/rad), checked symmetric positive definite.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GainInverse<const N: usize>(JMat<N>);

impl<const N: usize> GainInverse<N> {
    /// Invert `kp`: it must be finite, symmetric (to 1e-12 relative) and positive definite.
    pub fn new(kp: &JMat<N>) -> Result<Self, ComplianceBoundError> {
        let bad = || ComplianceBoundError::Gain {
            kp: format!("{:?}", kp.as_slice()),
        };
        let scale = kp.norm();
        if !kp.iter().all(|v| v.is_finite())
            || (kp - kp.transpose()).norm() > 1e-12 * scale
            || min_eigenvalue(kp).partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater)
        {
            return Err(bad());
        }
        kp.try_inverse().map(Self).ok_or_else(bad)
    }

    /// A diagonal gain `diag(kp)`.
    pub fn diagonal(kp: &JVec<N>) -> Result<Self, ComplianceBoundError> {
        Self::new(&JMat::from_diagonal(kp))
    }

    pub fn matrix(&self) -> &JMat<N> {
        &self.0
    }
}

/// The task rows of `model` the bound uses (its translational rows, exactly `N` of them).
pub fn compliance_rows<const N: usize>(
    model: &dyn RobotModel<N>,
) -> Result<[usize; N], ComplianceBoundError> {
    let ts = model.task_space();
    ts.position_rows::<N>()
        .ok_or_else(|| ComplianceBoundError::TaskDimension {
            robot: model.name().to_string(),
            rows: ts.position_row_count(),
            joints: N,
        })
}

/// `J Kp⁻¹ Jᵀ` at `q` on `rows` (from [`compliance_rows`]). No allocation.
pub fn cartesian_compliance<const N: usize>(
    model: &dyn RobotModel<N>,
    rows: &[usize; N],
    kp_inv: &GainInverse<N>,
    q: &JVec<N>,
) -> CartesianCompliance<N> {
    let j6 = model.jacobian(q);
    let j = JMat::<N>::from_fn(|r, c| j6[(rows[r], c)]);
    let m = j * kp_inv.0 * j.transpose();
    CartesianCompliance {
        // Exactly symmetric (the product is only up to rounding).
        matrix: (m + m.transpose()) * 0.5,
        rows: *rows,
    }
}

/// The infimum of σmin(J Kp⁻¹ Jᵀ) over a path and where it occurs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PathBound<const N: usize> {
    /// inf σmin, m/N: the largest admissible σmax(Q) (H0 of a first-order compliance).
    pub inf_sigma_min: f64,
    /// Index of the sample where it occurs, and that sample's joint position.
    pub at_index: usize,
    pub at_q: JVec<N>,
    /// sup σmax along the path, m/N (Fig. 5's upper curve).
    pub sup_sigma_max: f64,
    pub samples: usize,
}

impl<const N: usize> PathBound<N> {
    /// The margin `inf σmin / σmax(Q)`: above 1 the sufficient condition (14) holds.
    pub fn margin(&self, sigma_max_q: f64) -> f64 {
        self.inf_sigma_min / sigma_max_q
    }

    /// Whether (14) holds for `sigma_max_q` (strictly).
    pub fn satisfied_by(&self, sigma_max_q: f64) -> bool {
        sigma_max_q < self.inf_sigma_min
    }
}

/// Relative difference below which two σmin along a path count as equal (the infimum's
/// location is the first of them).
const PLATEAU_REL: f64 = 1e-9;

/// inf σmin(J Kp⁻¹ Jᵀ) over the joint positions `path` (the commanded path through inverse
/// kinematics, as the paper evaluates it "at each point in the commanded trajectory").
pub fn path_compliance_bound<const N: usize, I>(
    model: &dyn RobotModel<N>,
    kp: &JVec<N>,
    path: I,
) -> Result<PathBound<N>, ComplianceBoundError>
where
    I: IntoIterator<Item = JVec<N>>,
{
    let rows = compliance_rows(model)?;
    let inv = GainInverse::diagonal(kp)?;
    let mut best: Option<PathBound<N>> = None;
    let mut sup_max = f64::NEG_INFINITY;
    let mut count = 0;
    for (k, q) in path.into_iter().enumerate() {
        let c = cartesian_compliance(model, &rows, &inv, &q);
        let s = c.sigma_min();
        sup_max = sup_max.max(c.sigma_max());
        count += 1;
        // Where the path holds still σmin is flat to rounding: keep the first sample of such a
        // plateau (the earliest point the infimum is reached), not one picked by rounding.
        if best.is_none_or(|b| s < b.inf_sigma_min * (1.0 - PLATEAU_REL)) {
            best = Some(PathBound {
                inf_sigma_min: s,
                at_index: k,
                at_q: q,
                sup_sigma_max: 0.0,
                samples: 0,
            });
        }
    }
    let mut b = best.ok_or(ComplianceBoundError::EmptyPath)?;
    b.sup_sigma_max = sup_max;
    b.samples = count;
    Ok(b)
}

/// σmax(Q) of a compliance that is first-order low pass `H0_i / (T_i s + 1)` per axis of an
/// orthonormal contact frame: the peak gain of each entry is its DC gain, so `Q` is the DC
/// matrix `R diag(H0) Rᵀ` up to signs, and its σmax is `max |H0_i|` (claim K1).
pub fn sigma_max_q_first_order(h0: &[f64]) -> f64 {
    h0.iter().fold(0.0f64, |m, h| m.max(h.abs()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{ddarm, elbow2};

    #[test]
    fn the_spatial_puma_has_no_square_position_jacobian() {
        let err = compliance_rows(&crate::model::puma560()).unwrap_err();
        assert_eq!(
            err.to_string(),
            "compliance bound: robot puma560 has 3 translational task rows for 6 joints (the \
             bound needs a square position Jacobian: a planar arm with 2 joints)"
        );
        assert!(compliance_rows(&ddarm()).is_ok() && compliance_rows(&elbow2()).is_ok());
    }

    #[test]
    fn a_gain_that_is_not_positive_definite_is_refused() {
        let err = GainInverse::<2>::diagonal(&JVec::<2>::new(300.0, 0.0)).unwrap_err();
        assert_eq!(
            err.to_string(),
            "compliance bound: kp must be symmetric positive definite (N m/rad); got [300.0, 0.0, \
             0.0, 0.0]"
        );
        assert!(GainInverse::<2>::diagonal(&JVec::<2>::new(300.0, f64::NAN)).is_err());
        assert!(GainInverse::<2>::new(&JMat::<2>::new(300.0, 10.0, 0.0, 150.0)).is_err());
    }

    #[test]
    fn an_empty_path_is_refused() {
        let e = path_compliance_bound(&ddarm(), &JVec::<2>::new(300.0, 150.0), []);
        assert_eq!(e.unwrap_err(), ComplianceBoundError::EmptyPath);
    }

    #[test]
    fn the_first_order_peak_gain_is_the_largest_dc_gain() {
        assert_eq!(sigma_max_q_first_order(&[0.0003, 0.0, 0.0]), 0.0003);
        assert_eq!(sigma_max_q_first_order(&[-0.002, 0.001]), 0.002);
        assert_eq!(sigma_max_q_first_order(&[]), 0.0);
    }
}
