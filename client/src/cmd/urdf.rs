//! `armctl urdf <robot> [--out FILE]`: the URDF of a robot model (core::model::robot_urdf),
//! for ROS tools, Foxglove and Pinocchio.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context;
use clap::Args;

use crate::cli_error::CliError;
use crate::cmd::model::load_robot;

#[derive(Args, Debug)]
pub struct UrdfArgs {
    /// Robot name (puma560, elbow2, ddarm, hyriso) or a path to a robot file (*.toml).
    pub robot: String,
    /// Write the URDF to this file instead of standard output.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// Bad input (an unknown robot, an unreadable robot file) is one line and exit code 3, as for
/// `armctl model`; a failed write is an error (exit 1). The URDF is XML, not JSON: with
/// `--json` it is wrapped, `{"robot": NAME, "urdf": XML}` on one line (or, with `--out`,
/// `{"robot": NAME, "file": PATH}`), so a script reading JSON lines gets one object.
pub fn run(args: &UrdfArgs, json: bool) -> anyhow::Result<ExitCode> {
    let robot = load_robot(&args.robot).map_err(|e| CliError::bad_input("urdf", e))?;
    let urdf = armd_core::model::robot_urdf(&robot);
    match &args.out {
        Some(path) => {
            std::fs::write(path, &urdf)
                .with_context(|| format!("writing the URDF to {}", path.display()))?;
            if json {
                println!(
                    "{}",
                    serde_json::json!({"robot": robot.name(), "file": path.display().to_string()})
                );
            }
        }
        None if json => println!(
            "{}",
            serde_json::json!({"robot": robot.name(), "urdf": urdf})
        ),
        None => print!("{urdf}"),
    }
    Ok(ExitCode::SUCCESS)
}
