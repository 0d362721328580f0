//! Hybrid singularity-free motion control after Tan, Xi & Wang (2004), "A singularity-free
//! motion control algorithm for robot manipulators — a hybrid system approach",
//! Automatica 40, 1239–1245. See docs/tan2004.md for every interpretation of the paper.
//!
//! Continuous layer: task computed torque `u_t` ([`TaskComputedTorque`], `task`),
//! damped-least-squares `u_d` ([`DampedLeastSquares`], `dls`), and the lead's joint computed
//! torque `u_j`. Discrete layer: [`Switching`] (ms1, ms2 in max-plus form). Replanning at
//! switches: [`replanning`]. The combination: [`HybridController`] (`hybrid`).

pub mod damped_least_squares;
pub mod hybrid;
pub mod hybrid_selector;
pub mod max_plus;
pub mod params;
pub mod replanning;
pub mod switching;
pub mod task_computed_torque;

pub use damped_least_squares::DampedLeastSquares;
pub use hybrid::HybridController;
pub use hybrid_selector::{HybridSelector, Selection, Target};
pub use max_plus::MaxPlus;
pub use params::{DampingSource, Tan2004Params, Tan2004ParamsError};
pub use replanning::{JointProfile, JointReplan, TaskReturn};
pub use switching::{SwitchDecision, Switching};
pub use task_computed_torque::{pose_error, TaskComputedTorque, TaskGains};

use super::registry::ControllerTable;

/// Add `hybrid`, `task` and `dls` with the same parameters to a controller table.
pub fn register<const N: usize>(table: &mut ControllerTable<N>, params: &Tan2004Params) {
    table.push(Box::new(HybridController::<N>::new(params)));
    table.push(Box::new(TaskComputedTorque::new(params)));
    table.push(Box::new(DampedLeastSquares::new(params)));
}
