//! armd-plant: the simulated robot process.
//!
//! Integrates the full plant model (armature, friction) with `armd_core::sim` under
//! zero-order-hold torque, adds the environment (end-effector wrench, stiff wall measured by
//! the force sensor), brakes when commands stop, injects faults for tests, and exchanges
//! `JointState` / `TorqueCommand` with the daemon over iceoryx2. See docs/runtime.md.

pub mod bounded_read;
pub mod cli;
pub mod clock;
pub mod config;
pub mod environment;
pub mod link;
pub mod noise;
pub mod notify;
pub mod robots;
pub mod run;
pub mod signals;
pub mod sim_plant;

use anyhow::Result;

pub use config::{PlantConfig, PlantMode};
pub use sim_plant::SimPlant;

/// Build the configured robot and run the plant until asked to stop.
pub fn run(cfg: &PlantConfig) -> Result<()> {
    match robots::robot(&cfg.robot)? {
        robots::Robot::N2(model, default_q0) => {
            let q0 = run::initial_pose(model.as_ref(), &cfg.q0, default_q0)?;
            run::run(SimPlant::new(model, q0, cfg), cfg)
        }
        robots::Robot::N6(model, default_q0) => {
            let q0 = run::initial_pose(model.as_ref(), &cfg.q0, default_q0)?;
            run::run(SimPlant::new(model, q0, cfg), cfg)
        }
    }
}
