//! `armctl send FILE`: submit a trajectory file (CSV or JSON, see docs/protocol.md).
//!
//! Exit codes: 0 accepted (with `--wait`: succeeded); 1 error talking to the daemon; 2 no
//! daemon; 3 unreadable or malformed file; 4 rejected (by the daemon, or by armctl before
//! sending: too many points); 5 (`--wait`) the trajectory ended otherwise than succeeded
//! (aborted, cancelled, preempted, refused by the loop after a fault, daemon stopping);
//! 6 busy (every slot of the service in use).

use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

use anyhow::Result;
use armd_core::trajectory::{parse_trajectory_reach, AbortReason, ReachPolicy, Space};
use armd_core::wire::TrajectoryState;
use armd_ipc::bounded_read::{read_input, InputFile};

use crate::client::{ArmClient, Outcome, Reply};

pub const EXIT_NO_DAEMON: u8 = 2;
pub const EXIT_BAD_FILE: u8 = 3;
pub const EXIT_REJECTED: u8 = 4;
pub const EXIT_NOT_SUCCEEDED: u8 = 5;
pub const EXIT_BUSY: u8 = 6;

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

/// Prints a reply the way every armctl command does and returns the exit code for it.
pub fn report(reply: &Reply, json: bool) -> ExitCode {
    if json {
        println!("{}", reply.to_json());
    } else {
        match reply {
            Reply::Accepted { id, message, .. } => {
                println!("accepted (trajectory {id}): {message}")
            }
            Reply::Rejected { message, .. } => {
                eprintln!(
                    "rejected ({}): {message}",
                    reply.code_name().unwrap_or("unknown")
                )
            }
        }
    }
    if reply.is_accepted() {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(EXIT_REJECTED)
    }
}

/// Print a failure to reach the daemon or to get an answer, on one line (JSON:
/// `{"accepted": false, "code": ..., "message": ...}`), and return its exit code.
pub fn fail(code: &str, message: &str, exit: u8, json: bool) -> ExitCode {
    if json {
        println!(
            "{}",
            serde_json::json!({"accepted": false, "code": code, "message": message})
        );
    } else {
        eprintln!("armctl: {message}");
    }
    ExitCode::from(exit)
}

/// A client of `instance`, or the exit code after printing why there is none.
pub fn connect(instance: &str, json: bool) -> std::result::Result<ArmClient, ExitCode> {
    ArmClient::connect(instance)
        .map_err(|e| fail(e.code_name(), &e.to_string(), e.exit_code(), json))
}

/// Print the outcome of a request the way every armctl command does; its exit code.
pub fn report_request(
    result: std::result::Result<Reply, crate::client::RequestError>,
    json: bool,
) -> ExitCode {
    match result {
        Ok(reply) => report(&reply, json),
        Err(e) => fail(e.code_name(), &e.to_string(), e.exit_code(), json),
    }
}

fn bad_file(message: String, point: Option<usize>, json: bool) -> ExitCode {
    if json {
        println!(
            "{}",
            serde_json::json!({"accepted": false, "code": "malformed", "message": message, "point": point, "joint": null})
        );
    } else {
        eprintln!("armctl: {message}");
    }
    ExitCode::from(EXIT_BAD_FILE)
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

/// A one-line progress bar on stderr.
pub fn progress_bar(fraction: f64, error: f64) {
    let width = 40;
    // A non-finite fraction (never sent by armd) draws an empty bar; clamp keeps NaN.
    let shown = if fraction.is_finite() {
        fraction.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let filled = (shown * width as f64).round() as usize;
    eprint!(
        "\r[{}{}] {:5.1} %  tracking error {:.2e}",
        "#".repeat(filled),
        " ".repeat(width - filled),
        100.0 * fraction,
        error
    );
    // A progress bar that cannot be flushed is only shown late.
    let _ = std::io::stderr().flush();
}

pub fn run(args: &SendArgs, instance: &str) -> Result<ExitCode> {
    // Bounded: a regular file of at most TRAJECTORY_FILE_MAX_BYTES (the error names the path).
    let bytes = match read_input(&args.file, InputFile::Trajectory) {
        Ok(b) => b,
        Err(e) => return Ok(bad_file(e.to_string(), None, args.json)),
    };
    let space = args.space.map(|s| match s {
        SpaceArg::Joint => Space::Joint,
        SpaceArg::Task => Space::Task,
        SpaceArg::Planar => Space::Planar,
    });
    let (waypoints, file_reach) = match parse_trajectory_reach(&bytes, space) {
        Ok(w) => w,
        Err(e) => {
            return Ok(bad_file(
                format!("{}: {e}", args.file.display()),
                e.point,
                args.json,
            ))
        }
    };
    let client = match connect(instance, args.json) {
        Ok(c) => c,
        Err(code) => return Ok(code),
    };
    let reach = args.reach.map_or(file_reach, ReachPolicy::from);
    let reply = match client.submit_with_reach(&waypoints, reach) {
        Ok(r) => r,
        Err(e) => {
            return Ok(fail(
                e.code_name(),
                &e.to_string(),
                e.exit_code(),
                args.json,
            ))
        }
    };
    let code = report(&reply, args.json);
    let Reply::Accepted { id, .. } = reply else {
        return Ok(code);
    };
    if !args.wait {
        return Ok(code);
    }
    let outcome = match client.wait(id, args.timeout, |p| {
        if !args.json {
            progress_bar(p.fraction, p.tracking_error);
        }
    }) {
        Ok(o) => o,
        Err(e) => {
            if !args.json {
                eprintln!();
            }
            return Ok(fail(
                e.code_name(),
                &e.to_string(),
                e.exit_code(),
                args.json,
            ));
        }
    };
    if args.json {
        println!("{}", outcome_json(&outcome));
    } else {
        eprintln!();
        match outcome.abort_reason {
            AbortReason::None => println!("trajectory {id}: {}", outcome.state.name()),
            r => println!("trajectory {id}: {} ({})", outcome.state.name(), r.name()),
        }
    }
    Ok(if outcome.state == TrajectoryState::Succeeded {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(EXIT_NOT_SUCCEEDED)
    })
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
