//! `armctl hold`: Decelerate along the path and wait there (resume continues).
//!
//! Sent on the safety service (`armd/<i>/safety`): capacity of its own, no status
//! subscription, never behind a validation. Accepted = taken by the loop.
//!
//! Exit codes: 0 accepted; 1 error; 2 no daemon; 4 rejected; 6 busy.

use std::process::ExitCode;

use anyhow::Result;

use crate::cmd::send::{connect, report_request};

#[derive(clap::Args, Debug)]
pub struct HoldArgs {
    /// Print the reply as JSON.
    #[arg(long)]
    pub json: bool,
}

pub fn run(args: &HoldArgs, instance: &str) -> Result<ExitCode> {
    let client = match connect(instance, args.json) {
        Ok(c) => c,
        Err(code) => return Ok(code),
    };
    Ok(report_request(client.hold(), args.json))
}
