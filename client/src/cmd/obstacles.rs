//! `armctl obstacles set x,y,R,r [x,y,R,r ...] | clear`: the point obstacles the active
//! controller's null-space subtask avoids (the HyRiSo laws, issue 13), changed at run time by
//! the control request `SetObstacles`.
//!
//! - `set`: replaces the obstacles (configured or set before) with these, at most 8: centre
//!   x, y, avoidance distance R and minimum safe distance r, in m, 0 < r < R. Obstacles are
//!   numbered from 0 in the order given (as the daemon's messages name them).
//! - `clear`: removes every obstacle (the joint-limit subtask, if configured, stays).
//!
//! The daemon checks them before the loop sees them and applies them between two cycles; the
//! status shows the count (`armctl status`: `obstacles: 2`), the recording an `obstacles_set`
//! event (re-applied by `armctl replay --verify`).
//!
//! Exit codes (crate::exit_code): 0 accepted; 1 error; 2 usage; 3 an argument that is not
//! four numbers x,y,R,r; 4 rejected (`invalid_obstacle`: not finite, not 0 < r < R, more than 8;
//! `no_obstacle_subtask`: the active controller has none; `read_only`); 6 busy; 7 no daemon.

use std::process::ExitCode;

use anyhow::Result;
use armd_core::wire::{parse_obstacle, Obstacle};
use clap::{Args, Subcommand};

use crate::cli_error::CliError;
use crate::client::Reply;
use crate::cmd::send::{connect, report};

#[derive(Subcommand, Debug)]
pub enum ObstaclesCommand {
    /// Replace the obstacles with these (at most 8): each x,y,R,r in m (centre, avoidance
    /// distance R, minimum safe distance r, 0 < r < R).
    Set(ObstaclesSetArgs),
    /// Remove every obstacle.
    Clear(ObstaclesClearArgs),
}

#[derive(Args, Debug)]
pub struct ObstaclesSetArgs {
    /// Obstacles, each x,y,R,r (m), e.g. `0.62,0.3,0.06,0.03`; one with a negative x after
    /// `--` (`set 0.62,0.3,0.06,0.03 -- -0.1,0.45,0.1,0.02`), else it reads as an option.
    #[arg(required = true, value_name = "x,y,R,r")]
    pub obstacles: Vec<String>,
    /// Print the reply as JSON.
    #[arg(long)]
    pub json: bool,
}

#[derive(Args, Debug)]
pub struct ObstaclesClearArgs {
    /// Print the reply as JSON.
    #[arg(long)]
    pub json: bool,
}

impl ObstaclesCommand {
    /// The verb's own `--json` flag.
    pub fn json_flag(&mut self) -> &mut bool {
        match self {
            ObstaclesCommand::Set(a) => &mut a.json,
            ObstaclesCommand::Clear(a) => &mut a.json,
        }
    }
}

/// The obstacles of the command line, in order (not yet checked for 0 < r < R: the daemon
/// does that, naming the obstacle).
pub fn parse_obstacles(args: &[String]) -> Result<Vec<Obstacle>, CliError> {
    args.iter()
        .enumerate()
        .map(|(i, a)| parse_obstacle(a, i))
        .collect::<Result<Vec<_>, _>>()
        .map_err(|message| CliError::bad_input("obstacles", message))
}

fn print(reply: &Reply, json: bool) -> Result<ExitCode> {
    match reply {
        Reply::Accepted { message, .. } => {
            if json {
                println!("{}", reply.to_json());
            } else {
                println!("{message}");
            }
            Ok(ExitCode::SUCCESS)
        }
        Reply::Rejected { .. } => {
            report(reply, json)?;
            Ok(ExitCode::SUCCESS)
        }
    }
}

pub fn run(command: &ObstaclesCommand, instance: &str) -> Result<ExitCode> {
    match command {
        ObstaclesCommand::Set(args) => {
            let obstacles = parse_obstacles(&args.obstacles)?;
            let client = connect(instance)?;
            let reply = client.set_obstacles(&obstacles).map_err(CliError::from)?;
            print(&reply, args.json)
        }
        ObstaclesCommand::Clear(args) => {
            let client = connect(instance)?;
            let reply = client.clear_obstacles().map_err(CliError::from)?;
            print(&reply, args.json)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn arguments_are_read_in_order_and_bad_ones_named() {
        let got = parse_obstacles(&["0.62,0.3,0.06,0.03".into(), "-0.1, 0.45, 0.1, 0.02".into()])
            .unwrap();
        assert_eq!(
            got,
            [
                Obstacle::new(0.62, 0.3, 0.06, 0.03),
                Obstacle::new(-0.1, 0.45, 0.1, 0.02)
            ]
        );
        let e = parse_obstacles(&["0.62,0.3,0.06,0.03".into(), "0.1,0.2,0.3".into()]).unwrap_err();
        assert_eq!(
            e.to_string(),
            "obstacle 1: \"0.1,0.2,0.3\" has 3 values, expected 4: x,y,R,r (m)"
        );
    }
}
