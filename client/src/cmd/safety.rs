//! `armctl hold`, `armctl resume`, `armctl cancel`: the safety commands.
//!
//! - `hold`: decelerate along the path and wait there (`resume` continues);
//! - `resume`: continue after a hold (also leaves a fault hold, holding at the measured
//!   position);
//! - `cancel`: decelerate along the path to a stop, drop the trajectory, hold.
//!
//! Sent on the safety service (`armd/<i>/safety`): capacity of its own, no status
//! subscription, never behind a validation. Accepted = taken by the loop.
//!
//! Exit codes: 0 accepted; 1 error; 2 no daemon; 4 rejected; 6 busy.

use std::process::ExitCode;

use anyhow::Result;

use crate::cmd::send::{connect, report_request};

/// Which safety command.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SafetyVerb {
    Hold,
    Resume,
    Cancel,
}

#[derive(clap::Args, Debug)]
pub struct SafetyArgs {
    /// Print the reply as JSON.
    #[arg(long)]
    pub json: bool,
}

pub fn run(verb: SafetyVerb, args: &SafetyArgs, instance: &str) -> Result<ExitCode> {
    let client = match connect(instance, args.json) {
        Ok(c) => c,
        Err(code) => return Ok(code),
    };
    let reply = match verb {
        SafetyVerb::Hold => client.hold(),
        SafetyVerb::Resume => client.resume(),
        SafetyVerb::Cancel => client.cancel(),
    };
    Ok(report_request(reply, args.json))
}
