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
//! Exit codes (crate::exit_code): 0 accepted; 1 error; 4 rejected; 6 busy; 7 no daemon.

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
    let client = connect(instance)?;
    let reply = match verb {
        SafetyVerb::Hold => client.hold(),
        SafetyVerb::Resume => client.resume(),
        SafetyVerb::Cancel => client.cancel(),
    };
    report_request(reply, args.json)
}
