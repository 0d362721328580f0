//! Controllers.
//!
//! Every controller is a plain struct implementing [`Controller`]: construction allocates
//! whatever it needs, then [`Controller::step`] runs once per control period without
//! allocating, locking or doing I/O. The model is passed in on every call so that the same
//! controller value can run against the nominal model live and a perturbed one in tests.

pub mod boundary_layer;
pub mod compliance_filter;
mod diagnostics;
pub mod first_order_filter;
mod friction_compensation;
mod hold;
pub mod hyriso;
mod joint_computed_torque;
pub mod kazerooni1990;
mod reference;
pub mod registry;
pub mod sharifi2015;
pub mod soltanpour2009;
pub mod tan2004;

pub use boundary_layer::{RobustForm, RobustTerm};
pub use compliance_filter::ComplianceFilter;
pub use diagnostics::{
    ControlDiagnostics, ControlMode, Region, CONTACT_MARGIN_DIAGNOSTIC, DIAGNOSTIC_SLOTS,
};
pub use first_order_filter::FirstOrderFilter;
pub use friction_compensation::{friction_at_reference, FRICTION_BLEND_VELOCITY};
pub use hold::{Hold, HoldGains};
pub use joint_computed_torque::{JointComputedTorque, JointGains};
pub use kazerooni1990::{Compliance, ComplianceParams};
pub use reference::{JointReference, Reference, TaskReference};
pub use registry::ControllerTable;
pub use sharifi2015::{Sharifi2015, Sharifi2015Params};
pub use soltanpour2009::{BacksteppingParams, RobustBackstepping};
pub use tan2004::{DampedLeastSquares, HybridController, Tan2004Params, TaskComputedTorque};

use crate::model::{JVec, RobotModel};
use nalgebra::Vector6;

/// What the loop hands a controller each cycle.
#[derive(Clone, Copy, Debug)]
pub struct ControlInput<const N: usize> {
    /// Time since the loop started, s.
    pub t: f64,
    /// Control period, s.
    pub dt: f64,
    /// Measured joint positions, rad (m for prismatic joints).
    pub q: JVec<N>,
    /// Measured joint velocities, rad/s.
    pub qd: JVec<N>,
    /// Measured joint torques, N m (zeros when the plant has no torque sensing).
    pub tau_measured: JVec<N>,
    /// Wrench the environment applies to the end effector as measured by a force sensor,
    /// `[f; n]` in base coordinates (zeros without a sensor).
    pub wrench: Vector6<f64>,
    /// The desired motion sampled for this cycle.
    pub reference: Reference<N>,
    /// The end point of the active trajectory (equal to `reference` when holding). Used by
    /// controllers that replan, such as the hybrid controller at a switch.
    pub goal: Reference<N>,
}

/// What a controller returns each cycle.
#[derive(Clone, Copy, Debug)]
pub struct ControlOutput<const N: usize> {
    /// Commanded joint torques, N m, before the daemon's torque guard.
    pub tau: JVec<N>,
    /// Values worth recording and plotting (mode, switching variables, errors).
    pub diagnostics: ControlDiagnostics,
}

/// A control law.
pub trait Controller<const N: usize>: Send {
    /// Registry name, as used by `--controller` and the switch request.
    fn name(&self) -> &'static str;
    /// Re-anchor internal state at the measured state (bumpless start or switch). Called
    /// before the first step and whenever the controller becomes active.
    fn reset(&mut self, model: &dyn RobotModel<N>, q: &JVec<N>, qd: &JVec<N>);
    /// One control period.
    fn step(&mut self, model: &dyn RobotModel<N>, input: &ControlInput<N>) -> ControlOutput<N>;
    /// Whether the controller brings the arm onto a trajectory and its goal within the
    /// executor's tolerances. A controller that only holds (the `hold` PD, which friction
    /// leaves short of the goal) says no, and the daemon runs submitted trajectories on its
    /// configured tracking controller instead (`[controllers] tracking`, docs/runtime.md).
    fn tracks_trajectories(&self) -> bool {
        true
    }
    /// Names of the controller-specific diagnostic slots it fills in
    /// [`ControlDiagnostics::extra`], in slot order, snake_case with the unit (`w1_nm`); at
    /// most [`DIAGNOSTIC_SLOTS`]. Recorded in `/controller` (`extra`), named in the recording's
    /// metadata (`controller_diagnostics`), exported as columns by `armctl replay --export csv`.
    fn diagnostic_names(&self) -> &'static [&'static str] {
        &[]
    }
    /// Whether the controller takes task-space references (task trajectories are then passed
    /// on as such; otherwise the loop hands it their joint-space companion).
    fn takes_task_references(&self) -> bool {
        false
    }
    /// The point obstacles its null-space subtask avoids now, if it has one (the HyRiSo laws,
    /// issue 13); `None`: it avoids no obstacles and `SetObstacles` is refused while it is
    /// active.
    fn obstacles(&self) -> Option<crate::wire::ObstacleSet> {
        None
    }
    /// Replace the point obstacles avoided (between cycles: a `Copy` set, no allocation). A
    /// controller without an obstacle subtask ignores it.
    fn set_obstacles(&mut self, _obstacles: &crate::wire::ObstacleSet) {}
}
