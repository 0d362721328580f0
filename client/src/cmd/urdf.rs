//! `armctl urdf <robot> [--out FILE]`: the URDF of a robot model (core::model::robot_urdf),
//! for ROS tools, Foxglove and Pinocchio.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context;
use clap::Args;

use crate::cmd::model::load_robot;

#[derive(Args, Debug)]
pub struct UrdfArgs {
    /// Robot name (puma560, elbow2, ddarm, hyriso) or a path to a robot file (*.toml).
    pub robot: String,
    /// Write the URDF to this file instead of standard output.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// Bad input (an unknown robot, an unreadable robot file) is one line and exit code 2, as for
/// `armctl model`; a failed write is an error (exit 1).
pub fn run(args: &UrdfArgs) -> anyhow::Result<ExitCode> {
    let robot = match load_robot(&args.robot) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("armctl urdf: {e}");
            return Ok(ExitCode::from(2));
        }
    };
    let urdf = armd_core::model::robot_urdf(&robot);
    match &args.out {
        Some(path) => std::fs::write(path, &urdf)
            .with_context(|| format!("writing the URDF to {}", path.display()))?,
        None => print!("{urdf}"),
    }
    Ok(ExitCode::SUCCESS)
}
