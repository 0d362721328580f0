//! armd-plant: the simulated robot process.
//!
//! Integrates the full plant model (armature, friction) with `armd_core::sim` under
//! zero-order-hold torque, adds the environment (end-effector wrench, stiff wall measured by
//! the force sensor), brakes when commands stop, injects faults for tests, and exchanges
//! `JointState` / `TorqueCommand` with the daemon over the plant link of `armd_ipc`. See
//! docs/runtime.md.

pub mod cli;
pub mod config;
pub mod environment;
pub mod link;
pub mod noise;
pub mod rt_config;
pub mod run;
pub mod sim_plant;

use armd_core::model::{OwnedRobotVisitor, RobotModel};

pub use run::PlantError;

pub use config::{PlantConfig, PlantMode};
pub use sim_plant::SimPlant;

/// The simulated plant of `cfg`'s robot at its configured initial pose (or the robot's
/// default pose), not yet connected.
pub struct BuildPlant<'a> {
    pub cfg: &'a PlantConfig,
}

impl OwnedRobotVisitor for BuildPlant<'_> {
    type Output = Result<(), run::InitialPoseError>;

    fn visit_owned<const N: usize>(self, model: Box<dyn RobotModel<N>>) -> Self::Output {
        let q0 = run::initial_pose(model.as_ref(), &self.cfg.q0)?;
        SimPlant::new(model, q0, self.cfg);
        Ok(())
    }
}

/// Runs the plant of one robot until asked to stop.
struct RunPlant<'a> {
    cfg: &'a PlantConfig,
}

impl OwnedRobotVisitor for RunPlant<'_> {
    type Output = Result<(), PlantError>;

    fn visit_owned<const N: usize>(self, model: Box<dyn RobotModel<N>>) -> Self::Output {
        let q0 = run::initial_pose(model.as_ref(), &self.cfg.q0)?;
        run::run(SimPlant::new(model, q0, self.cfg), self.cfg)
    }
}

/// Build the configured robot and run the plant until asked to stop.
pub fn run(cfg: &PlantConfig) -> Result<(), PlantError> {
    cfg.plant_robot()?.into_visit(RunPlant { cfg })
}
