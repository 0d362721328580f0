//! `armctl record start [--dir D] | stop | status`: the daemon's MCAP recording, through the
//! control requests `StartRecording`, `StopRecording` and `RecordingStatus`.
//!
//! - `start`: records into D (created by the daemon), or its `[recording] dir`; prints the
//!   first file's path. Already recording: rejected (`already recording to FILE`, exit 4).
//! - `stop`: finishes the file (summary, index) and prints its path (`not recording` when
//!   there was none).
//! - `status`: the `RecordingStatus` request (added for it: the status carries no recording
//!   state): recording or not, the file, bytes and cycles written and files finished since the
//!   daemon started, dropped records, and why a recording stopped on its own.
//!
//! Exit codes (crate::exit_code): 0 done; 1 error; 4 rejected; 6 busy; 7 no daemon.

use std::process::ExitCode;

use anyhow::Result;
use clap::{Args, Subcommand};

use crate::cli_error::CliError;
use crate::client::Reply;
use crate::cmd::send::{connect, report};

#[derive(Subcommand, Debug)]
pub enum RecordCommand {
    /// Start recording (into --dir, or the daemon's [recording] dir).
    Start(RecordStartArgs),
    /// Stop recording: the file is finished (summary, index) and its path printed.
    Stop,
    /// Whether the daemon records, into which file, bytes and cycles written, drops.
    Status,
}

#[derive(Args, Debug)]
pub struct RecordStartArgs {
    /// Directory for the recording (the daemon creates it; relative paths are the daemon's).
    #[arg(long, value_name = "D")]
    pub dir: Option<std::path::PathBuf>,
}

/// An accepted start or stop: the file (`{"recording": BOOL, "file": PATH}`); a rejection is the
/// `rejected` error.
fn print_file(reply: &Reply, json: bool, recording: bool, what: &str) -> Result<ExitCode> {
    let Reply::Accepted { message, .. } = reply else {
        report(reply, json)?;
        return Ok(ExitCode::SUCCESS);
    };
    // `stop` without a recording answers "not recording" (no file).
    let file = (message != "not recording").then_some(message.as_str());
    if json {
        println!(
            "{}",
            serde_json::json!({"recording": recording, "file": file})
        );
    } else {
        match file {
            Some(f) => println!("{what} {f}"),
            None => println!("{message}"),
        }
    }
    Ok(ExitCode::SUCCESS)
}

pub fn run(command: &RecordCommand, instance: &str, json: bool) -> Result<ExitCode> {
    match command {
        RecordCommand::Start(args) => {
            let client = connect(instance)?;
            // An absolute directory: the daemon runs elsewhere than this shell.
            let dir = match &args.dir {
                Some(d) => Some(std::path::absolute(d)?.display().to_string()),
                None => None,
            };
            let reply = client
                .start_recording(dir.as_deref())
                .map_err(CliError::from)?;
            print_file(&reply, json, true, "recording into")
        }
        RecordCommand::Stop => {
            let client = connect(instance)?;
            let reply = client.stop_recording().map_err(CliError::from)?;
            print_file(&reply, json, false, "stopped recording")
        }
        RecordCommand::Status => {
            let client = connect(instance)?;
            let status = client.recording_status().map_err(CliError::from)?;
            if json {
                println!("{status}");
            } else {
                println!("{}", status_text(&status));
            }
            Ok(ExitCode::SUCCESS)
        }
    }
}

/// `recording into FILE | 12.3 MB, 4567 cycles written (2 files finished) | drops 0` (the
/// counts are since the daemon started).
fn status_text(s: &serde_json::Value) -> String {
    let state = match (s["recording"].as_bool(), s["file"].as_str()) {
        (Some(true), Some(file)) => format!("recording into {file}"),
        _ => "not recording".to_string(),
    };
    let mut text = format!(
        "{state} | {:.1} MB, {} cycles written ({} files finished) | drops {}",
        s["bytes_written"].as_f64().unwrap_or(0.0) / 1e6,
        s["cycles_written"],
        s["files_finished"],
        s["drops"]
    );
    if let Some(fault) = s["fault"].as_str() {
        text.push_str(&format!(" | stopped on its own: {fault}"));
    }
    text
}
