//! `armctl send FILE`: submit a trajectory file (CSV or JSON, see docs/protocol.md).
//!
//! Exit codes: 0 accepted (with `--wait`: succeeded); 1 error talking to the daemon; 2 no
//! daemon; 3 unreadable or malformed file; 4 rejected by the daemon; 5 (`--wait`) the
//! trajectory ended otherwise than succeeded (aborted, cancelled, preempted).

use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

use anyhow::Result;
use armd_core::trajectory::{parse_trajectory, AbortReason, Space};
use armd_core::wire::TrajectoryState;
use armd_plant::bounded_read::{read_input, InputFile};

use crate::client::{ArmClient, Outcome, Reply};
use crate::cmd::status::NoDaemon;

pub const EXIT_NO_DAEMON: u8 = 2;
pub const EXIT_BAD_FILE: u8 = 3;
pub const EXIT_REJECTED: u8 = 4;
pub const EXIT_NOT_SUCCEEDED: u8 = 5;

#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum SpaceArg {
    Joint,
    Task,
}

#[derive(clap::Args, Debug)]
pub struct SendArgs {
    /// Trajectory file: CSV (`t,q1,...,qn` or `t,x,y,z,qw,qx,qy,qz`) or JSON.
    pub file: PathBuf,
    /// Expected space of the file (an error if the file holds the other one).
    #[arg(long, value_enum)]
    pub space: Option<SpaceArg>,
    /// Show progress until the trajectory ends; exit non-zero unless it succeeded.
    #[arg(long)]
    pub wait: bool,
    /// Print the reply (and, with --wait, the outcome) as JSON lines.
    #[arg(long)]
    pub json: bool,
    /// Longest wait for the trajectory to end, s.
    #[arg(long, default_value_t = 3600.0)]
    pub timeout: f64,
}

/// Prints a reply the way every armctl command does and returns the exit code for it.
pub fn report(reply: &Reply, json: bool) -> ExitCode {
    if json {
        println!("{}", reply.to_json());
    } else {
        match reply {
            Reply::Accepted { id, message } => println!("accepted (trajectory {id}): {message}"),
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

/// Connects, mapping "no daemon" to its exit code.
pub fn connect(instance: &str, json: bool) -> Result<std::result::Result<ArmClient, ExitCode>> {
    match ArmClient::connect(instance) {
        Ok(c) => Ok(Ok(c)),
        Err(e) if e.downcast_ref::<NoDaemon>().is_some() => {
            if json {
                println!(
                    "{}",
                    serde_json::json!({"accepted": false, "code": "no_daemon", "message": e.to_string()})
                );
            } else {
                eprintln!("armctl: {e}");
            }
            Ok(Err(ExitCode::from(EXIT_NO_DAEMON)))
        }
        Err(e) => Err(e),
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
    let filled = ((fraction.clamp(0.0, 1.0)) * width as f64).round() as usize;
    eprint!(
        "\r[{}{}] {:5.1} %  tracking error {:.2e}",
        "#".repeat(filled),
        " ".repeat(width - filled),
        100.0 * fraction,
        error
    );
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
    });
    let waypoints = match parse_trajectory(&bytes, space) {
        Ok(w) => w,
        Err(e) => {
            return Ok(bad_file(
                format!("{}: {e}", args.file.display()),
                e.point,
                args.json,
            ))
        }
    };
    let client = match connect(instance, args.json)? {
        Ok(c) => c,
        Err(code) => return Ok(code),
    };
    let reply = client.submit(&waypoints)?;
    let code = report(&reply, args.json);
    let Reply::Accepted { id, .. } = reply else {
        return Ok(code);
    };
    if !args.wait {
        return Ok(code);
    }
    let outcome = client.wait(id, Duration::from_secs_f64(args.timeout), |p| {
        if !args.json {
            progress_bar(p.fraction, p.tracking_error);
        }
    })?;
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
