//! Every exit code armctl returns, with its meaning (listed in `armctl --help` and in
//! docs/cli.md). Scripts branch on these, so a code never changes meaning.
//!
//! 2 is clap's: only a command line that does not parse (an unknown verb or option, a missing
//! or malformed argument value). A well-formed command whose input turns out unusable (an
//! unknown robot, a malformed trajectory file) is [`BAD_INPUT`].

use armd_ipc::client::ConnectError;

/// The command did what was asked.
pub const SUCCESS: u8 = 0;
/// Any other failure (an unreadable file, a failed write, an unexpected daemon answer).
pub const FAILURE: u8 = 1;
/// The command line does not parse (clap's convention; clap exits with it itself).
pub const USAGE: u8 = 2;
/// The input named on the command line is unusable: an unknown robot, a malformed or
/// unreadable trajectory file, a value out of range that clap cannot check.
pub const BAD_INPUT: u8 = 3;
/// The daemon (or armctl before sending, e.g. too many points) refused the request; the
/// reject code (`position_limit`, ...) is in the message and in the JSON.
pub const REJECTED: u8 = 4;
/// A run ended otherwise than succeeded: `send --wait` / `demo` (aborted, cancelled,
/// preempted, refused after a fault, still running at `--timeout`), `scenario run` (diverged
/// or did not complete).
pub const NOT_SUCCEEDED: u8 = 5;
/// Every slot of the daemon's service is in use (try again later).
pub const BUSY: u8 = 6;
/// No daemon answers: no instance of that name runs, its status is silent, or a request got
/// no answer within the timeout.
pub const NOT_ANSWERING: u8 = 7;
/// `replay --verify`: a recomputed command differs from the recorded one.
pub const VERIFY_MISMATCH: u8 = 8;

/// Every code with a one-line meaning, in order (for `--help` and the docs test).
pub const ALL: [(u8, &str); 9] = [
    (SUCCESS, "success"),
    (FAILURE, "failure (any error not listed below)"),
    (USAGE, "command-line usage error"),
    (
        BAD_INPUT,
        "unusable input (unknown robot, malformed trajectory file, bad value)",
    ),
    (
        REJECTED,
        "the daemon rejected the request (the reject code is in the message)",
    ),
    (
        NOT_SUCCEEDED,
        "the run did not succeed (send --wait, demo, scenario run)",
    ),
    (BUSY, "the daemon's service is busy (every slot in use)"),
    (
        NOT_ANSWERING,
        "no daemon answering (no such instance, silent, timed out)",
    ),
    (VERIFY_MISMATCH, "replay --verify found a mismatch"),
];

/// The exit-code table of `armctl --help`.
pub fn help_text() -> String {
    let mut text = String::from("Exit codes:\n");
    for (code, meaning) in ALL {
        text.push_str(&format!("  {code}  {meaning}\n"));
    }
    text.push_str(
        "\nWith --json every result is one JSON object per line on stdout, and an error is\n\
         {\"error\": CODE, \"message\": TEXT} on stdout with the exit code above.",
    );
    text
}

/// The exit code of a failure to open a daemon's service.
pub fn of_connect(e: &ConnectError) -> u8 {
    match e {
        ConnectError::NoDaemon { .. } => NOT_ANSWERING,
        ConnectError::Busy { .. } => BUSY,
        _ => FAILURE,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn codes_are_distinct_and_listed_in_order() {
        for (i, (code, _)) in ALL.iter().enumerate() {
            assert_eq!(*code as usize, i);
        }
    }

    #[test]
    fn no_daemon_is_not_answering_not_usage() {
        let e = ConnectError::NoDaemon {
            instance: "x".into(),
            service: "armd/x/control".into(),
        };
        assert_eq!(of_connect(&e), NOT_ANSWERING);
    }
}
