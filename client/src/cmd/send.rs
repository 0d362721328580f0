//! `armctl send FILE`: submit a trajectory file (CSV or JSON, see docs/protocol.md).
//!
//! Exit codes (crate::exit_code): 0 accepted (with `--wait`: succeeded); 1 error talking to
//! the daemon; 3 unreadable or malformed file; 4 rejected (by the daemon, or by armctl before
//! sending: too many points); 5 (`--wait`) the trajectory ended otherwise than succeeded
//! (aborted, cancelled, preempted, refused by the loop after a fault, daemon stopping, still
//! running at `--timeout`); 6 busy (every slot of the service in use); 7 no daemon answering.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

use anyhow::Result;
use armd_core::trajectory::{parse_trajectory_reach, AbortReason, ReachPolicy, Space};
use armd_core::wire::TrajectoryState;
use armd_ipc::bounded_read::{read_input, InputFile};

use crate::cli_error::CliError;
use crate::client::{ArmClient, Outcome, Reply, RequestError, WaitError};
use crate::exit_code;
use crate::progress::Progress;

#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum SpaceArg {
    Joint,
    Task,
    /// Planar task space (`t,x,y`), for robots moving in the base x-y plane (elbow2).
    Planar,
}

/// `--reach`: what a task-space trajectory declares about poses beyond the workspace.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum ReachArg {
    /// Every pose must be reachable (the default).
    Strict,
    /// Poses beyond the workspace are accepted; the arm goes to the boundary and stays.
    Boundary,
}

impl From<ReachArg> for ReachPolicy {
    fn from(r: ReachArg) -> Self {
        match r {
            ReachArg::Strict => ReachPolicy::Strict,
            ReachArg::Boundary => ReachPolicy::Boundary,
        }
    }
}

#[derive(clap::Args, Debug)]
pub struct SendArgs {
    /// Trajectory file: CSV (`t,q1,...,qn`, `t,x,y,z,qw,qx,qy,qz` or, for a planar robot,
    /// `t,x,y`) or JSON.
    pub file: PathBuf,
    /// Expected space of the file (an error if the file holds the other one).
    #[arg(long, value_enum)]
    pub space: Option<SpaceArg>,
    /// Reach policy (task space): overrides the file's `# reach = ...` / `"reach"`.
    #[arg(long, value_enum)]
    pub reach: Option<ReachArg>,
    /// Show progress until the trajectory ends; exit non-zero unless it succeeded.
    #[arg(long)]
    pub wait: bool,
    /// Print the reply (and, with --wait, the outcome) as JSON lines.
    #[arg(long)]
    pub json: bool,
    /// Longest wait for the trajectory to end, s (0 < S <= 1e6).
    #[arg(long, default_value = "3600", value_parser = parse_wait_seconds)]
    pub timeout: Duration,
}

/// Why a duration argument was refused.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("must be a number of seconds in (0, {max}], got {got:?}")]
pub struct BadSeconds {
    pub max: f64,
    pub got: String,
}

/// A duration in seconds, `0 < s <= max`. NaN, infinities, negative or huge values are
/// refused here: `Duration::from_secs_f64` panics on them.
pub fn parse_seconds(text: &str, max: f64) -> Result<Duration, BadSeconds> {
    let bad = || BadSeconds {
        max,
        got: text.to_string(),
    };
    let s: f64 = text.trim().parse().map_err(|_| bad())?;
    if !(s > 0.0 && s <= max) {
        return Err(bad());
    }
    Ok(Duration::from_secs_f64(s))
}

fn parse_wait_seconds(text: &str) -> Result<Duration, BadSeconds> {
    parse_seconds(text, 1e6)
}

/// Prints an accepted reply the way every armctl command does; a rejection is the `rejected`
/// error (exit 4; under `--json` the reply's keys with `"error": "rejected"`).
pub fn report(reply: &Reply, json: bool) -> Result<()> {
    match reply {
        Reply::Accepted { id, message, .. } => {
            if json {
                println!("{}", reply.to_json());
            } else {
                println!("accepted (trajectory {id}): {message}");
            }
            Ok(())
        }
        Reply::Rejected { message, .. } => Err(CliError::rejected(
            reply.code_name().unwrap_or("unknown"),
            message,
            reply.to_json(),
        )
        .into()),
    }
}

/// A failure to reach the daemon or to get an answer, with its exit class; its JSON form
/// keeps the `"accepted": false` of a reply.
fn request_failure(code: &'static str, message: String, exit: u8) -> CliError {
    CliError::new(exit, code, message).with_details(serde_json::json!({"accepted": false}))
}

impl From<RequestError> for CliError {
    fn from(e: RequestError) -> Self {
        request_failure(e.code_name(), e.to_string(), e.exit_code())
    }
}

impl From<WaitError> for CliError {
    fn from(e: WaitError) -> Self {
        request_failure(e.code_name(), e.to_string(), e.exit_code())
    }
}

/// A client of `instance` (no daemon: exit 7, busy: 6).
pub fn connect(instance: &str) -> std::result::Result<ArmClient, CliError> {
    ArmClient::connect(instance)
        .map_err(|e| request_failure(e.code_name(), e.to_string(), exit_code::of_connect(&e)))
}

/// Print the outcome of a request the way every armctl command does.
pub fn report_request(
    result: std::result::Result<Reply, RequestError>,
    json: bool,
) -> Result<ExitCode> {
    report(&result.map_err(CliError::from)?, json)?;
    Ok(ExitCode::SUCCESS)
}

/// An unreadable or malformed trajectory file (exit 3).
fn bad_file(message: String, point: Option<usize>) -> CliError {
    CliError::new(exit_code::BAD_INPUT, "bad_input", message).with_details(serde_json::json!(
        {"accepted": false, "code": "malformed", "point": point, "joint": null}
    ))
}

pub fn outcome_json(o: &Outcome) -> serde_json::Value {
    serde_json::json!({
        "id": o.id,
        "state": o.state.name(),
        "abort_reason": (o.abort_reason != AbortReason::None).then(|| o.abort_reason.name()),
        "fraction": o.fraction,
        "max_tracking_error": o.max_tracking_error,
        "max_torque_step": o.max_torque_step,
    })
}

pub fn run(args: &SendArgs, instance: &str) -> Result<ExitCode> {
    // Bounded: a regular file of at most TRAJECTORY_FILE_MAX_BYTES (the error names the path).
    let bytes =
        read_input(&args.file, InputFile::Trajectory).map_err(|e| bad_file(e.to_string(), None))?;
    let space = args.space.map(|s| match s {
        SpaceArg::Joint => Space::Joint,
        SpaceArg::Task => Space::Task,
        SpaceArg::Planar => Space::Planar,
    });
    let (waypoints, file_reach) = parse_trajectory_reach(&bytes, space)
        .map_err(|e| bad_file(format!("{}: {e}", args.file.display()), e.point))?;
    let client = connect(instance)?;
    let reach = args.reach.map_or(file_reach, ReachPolicy::from);
    let reply = client
        .submit_with_reach(&waypoints, reach)
        .map_err(CliError::from)?;
    report(&reply, args.json)?;
    let Reply::Accepted { id, .. } = reply else {
        unreachable!("report returns the rejection as an error")
    };
    if !args.wait {
        return Ok(ExitCode::SUCCESS);
    }
    // Progress for a person only: not with --json (stdout holds the JSON lines).
    let mut progress = (!args.json).then(Progress::on_stderr);
    let waited = client.wait(id, args.timeout, |p| {
        if let Some(bar) = progress.as_mut() {
            bar.trajectory(p.fraction, p.tracking_error);
        }
    });
    drop(progress);
    let outcome = waited.map_err(CliError::from)?;
    let ended = match outcome.abort_reason {
        AbortReason::None => format!("trajectory {id}: {}", outcome.state.name()),
        r => format!("trajectory {id}: {} ({})", outcome.state.name(), r.name()),
    };
    if outcome.state != TrajectoryState::Succeeded {
        return Err(CliError::not_succeeded(ended)
            .with_details(outcome_json(&outcome))
            .into());
    }
    if args.json {
        println!("{}", outcome_json(&outcome));
    } else {
        println!("{ended}");
    }
    Ok(ExitCode::SUCCESS)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn regression_nan_or_infinite_timeout_is_refused_not_a_panic() {
        assert_eq!(
            parse_seconds("2.5", 10.0).unwrap(),
            Duration::from_millis(2500)
        );
        for bad in ["nan", "NaN", "inf", "-1", "0", "1e300", "11", "abc", ""] {
            assert_eq!(
                parse_seconds(bad, 10.0).unwrap_err().to_string(),
                format!("must be a number of seconds in (0, 10], got {bad:?}"),
                "{bad}"
            );
        }
    }
}
