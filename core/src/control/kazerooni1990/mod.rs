//! Compliance control in contact with a stiff environment after Kazerooni (1990), "Contact
//! instability of the direct drive robot when constrained by a rigid environment", IEEE TAC
//! 35(6): the joint-space trajectory controller (2) on `θ_d = kin⁻¹(e)`, `e = r − H f`, with
//! the compliance `H = H0 / (T s + 1)` normal to the wall (15), one law in free space and in
//! contact (no switch: the paper's point), and the online margin of the sufficient stability
//! condition (14) `σmax(Q) < inf σmin(J Kp⁻¹ Jᵀ)`.
//!
//! The equations are the spec's reading (shared/specs/kazerooni-1990-contact-instability-direct-drive.md),
//! checked against the seed; docs/kazerooni1990.md lists every interpretation.

pub mod controller;
pub mod error;
pub mod params;
pub mod submission_bound;

pub use controller::{Compliance, COMPLIANCE_DIAGNOSTICS};
pub use error::ComplianceError;
pub use params::{ComplianceParams, DesiredRates};
pub use submission_bound::{BoundPolicy, SubmissionBound, SubmittedBound, BOUND_SAMPLE_PERIOD_S};
