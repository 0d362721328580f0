//! `armctl resume`: Continue after a hold (also leaves a fault hold).
//!
//! Sent on the safety service (`armd/<i>/safety`): capacity of its own, no status
//! subscription, never behind a validation. Accepted = taken by the loop.
//!
//! Exit codes: 0 accepted; 1 error; 2 no daemon; 4 rejected; 6 busy.

use std::process::ExitCode;

use anyhow::Result;

use crate::cmd::send::{connect, report_request};

#[derive(clap::Args, Debug)]
pub struct ResumeArgs {
    /// Print the reply as JSON.
    #[arg(long)]
    pub json: bool,
}

pub fn run(args: &ResumeArgs, instance: &str) -> Result<ExitCode> {
    let client = match connect(instance, args.json) {
        Ok(c) => c,
        Err(code) => return Ok(code),
    };
    Ok(report_request(client.resume(), args.json))
}
