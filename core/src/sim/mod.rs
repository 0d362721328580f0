//! Plant simulation: fixed-step integration of a robot model's forward dynamics.
//!
//! Used by the armd-plant process, by offline scenario runs and by tests, so that all three
//! integrate the same way. Allocation-free.

mod environment;
mod integrator;
mod wall;

pub use environment::{ConstantWrench, Environment, FreeSpace};
pub use integrator::{integrate_period, rk4_step, PlantState};
pub use wall::{Wall, WallContact};
