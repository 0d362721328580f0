//! `armctl switch CONTROLLER`: bumpless switch to another controller (the reference is
//! re-anchored at the measured state).
//!
//! Exit codes (crate::exit_code): 0 accepted; 1 error; 4 rejected (unknown controller);
//! 6 busy; 7 no daemon.

use std::process::ExitCode;

use anyhow::Result;

use crate::cmd::send::{connect, report_request};

#[derive(clap::Args, Debug)]
pub struct SwitchArgs {
    /// Controller registry name (`hold`, `joint`, `hybrid`, ...; a rejection lists them all).
    pub controller: String,
    /// Print the reply as JSON.
    #[arg(long)]
    pub json: bool,
}

pub fn run(args: &SwitchArgs, instance: &str) -> Result<ExitCode> {
    let client = connect(instance)?;
    report_request(client.switch_controller(&args.controller), args.json)
}
