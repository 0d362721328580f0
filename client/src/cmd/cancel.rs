//! `armctl cancel`: Decelerate along the path to a stop, drop the trajectory, hold.
//!
//! Exit codes: 0 accepted; 1 error; 2 no daemon; 4 rejected.

use std::process::ExitCode;

use anyhow::Result;

use crate::cmd::send::{connect, report};

#[derive(clap::Args, Debug)]
pub struct CancelArgs {
    /// Print the reply as JSON.
    #[arg(long)]
    pub json: bool,
}

pub fn run(args: &CancelArgs, instance: &str) -> Result<ExitCode> {
    let client = match connect(instance, args.json)? {
        Ok(c) => c,
        Err(code) => return Ok(code),
    };
    Ok(report(&client.cancel()?, args.json))
}
