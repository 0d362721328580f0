//! The error a command returns when it fails in a way a script must tell apart: its exit code
//! ([`crate::exit_code`]), a machine-readable `code` for `--json` and the one-line message.
//!
//! Commands return it inside `anyhow::Error`; `main` turns every error into text or JSON and
//! an exit code in one place ([`CliError::of`] finds it under any added context; an error
//! without one is a generic failure, exit 1).

use crate::client::{RequestError, WaitError};
use crate::cmd::status::StatusError;
use crate::exit_code;
use armd_ipc::client::ConnectError;

/// How the one-line text form of an error starts.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Prefix {
    /// `armctl: ...`
    Armctl,
    /// `armctl VERB: ...`
    Verb(&'static str),
    /// `rejected (REJECT_CODE): ...` (the daemon's message follows verbatim).
    Rejected(&'static str),
}

/// A failure with its exit class.
#[derive(Debug, thiserror::Error)]
#[error("{message}")]
pub struct CliError {
    /// Process exit code (one of [`crate::exit_code`]).
    pub exit: u8,
    /// The `"error"` value under `--json` (`no_daemon`, `rejected`, `bad_input`, ...).
    pub code: &'static str,
    pub message: String,
    /// How the text form starts.
    pub prefix: Prefix,
    /// More keys of the JSON object (a rejection's `point`, `joint`, reject `code`, ...).
    pub details: serde_json::Map<String, serde_json::Value>,
}

impl CliError {
    pub fn new(exit: u8, code: &'static str, message: impl Into<String>) -> Self {
        Self {
            exit,
            code,
            message: message.into(),
            prefix: Prefix::Armctl,
            details: serde_json::Map::new(),
        }
    }

    /// Unusable input named on the command line (exit 3).
    pub fn bad_input(verb: &'static str, message: impl std::fmt::Display) -> Self {
        Self::new(exit_code::BAD_INPUT, "bad_input", message.to_string()).in_verb(verb)
    }

    /// Prefix the text form with the verb (`armctl VERB: message`).
    pub fn in_verb(mut self, verb: &'static str) -> Self {
        self.prefix = Prefix::Verb(verb);
        self
    }

    /// Add the keys of `object` (a JSON object; anything else is ignored) to the JSON form.
    pub fn with_details(mut self, object: serde_json::Value) -> Self {
        if let serde_json::Value::Object(map) = object {
            self.details.extend(map);
        }
        self
    }

    /// The daemon (or armctl before sending) refused a request: exit 4, `"error":
    /// "rejected"`, the reply's keys (`accepted`, reject `code`, `point`, `joint`) in the JSON
    /// and its message verbatim.
    pub fn rejected(code: &'static str, message: &str, reply: serde_json::Value) -> Self {
        let mut e = Self::new(exit_code::REJECTED, "rejected", message).with_details(reply);
        e.details.remove("message");
        e.prefix = Prefix::Rejected(code);
        e
    }

    /// A run that ended otherwise than succeeded (exit 5, `"error": "not_succeeded"`).
    pub fn not_succeeded(message: impl Into<String>) -> Self {
        Self::new(exit_code::NOT_SUCCEEDED, "not_succeeded", message)
    }

    /// The [`CliError`] inside `err` (under any context), if any.
    pub fn of(err: &anyhow::Error) -> Option<&CliError> {
        err.downcast_ref::<CliError>()
    }

    /// `err`'s exit code and JSON code: its [`CliError`]'s, or those of the client error
    /// inside it (a request, wait, status or connection failure passed up with `?`).
    fn class(err: &anyhow::Error) -> Option<(u8, &'static str)> {
        if let Some(e) = Self::of(err) {
            return Some((e.exit, e.code));
        }
        if let Some(e) = err.downcast_ref::<RequestError>() {
            return Some((e.exit_code(), e.code_name()));
        }
        if let Some(e) = err.downcast_ref::<WaitError>() {
            return Some((e.exit_code(), e.code_name()));
        }
        if let Some(e) = err.downcast_ref::<StatusError>() {
            return Some((e.exit_code(), e.code_name()));
        }
        err.downcast_ref::<ConnectError>()
            .map(|e| (exit_code::of_connect(e), e.code_name()))
    }

    /// `err`'s exit code: its class's, else [`exit_code::FAILURE`].
    pub fn exit_of(err: &anyhow::Error) -> u8 {
        Self::class(err).map_or(exit_code::FAILURE, |(exit, _)| exit)
    }

    /// The JSON object printed for `err` under `--json`: `{"error": code, "message": text}`
    /// plus the details (the message includes any context added on the way up).
    pub fn json_of(err: &anyhow::Error) -> serde_json::Value {
        let mut map = serde_json::Map::new();
        if let Some(e) = Self::of(err) {
            map.extend(e.details.clone());
        }
        let code = Self::class(err).map_or("error", |(_, code)| code);
        map.insert("error".into(), code.into());
        // `code` is the older key of the same value (scripts read it); a rejection's details
        // already carry its reject code there.
        map.entry("code").or_insert(code.into());
        map.insert("message".into(), format!("{err:#}").into());
        serde_json::Value::Object(map)
    }

    /// The one line printed on stderr for `err` without `--json`.
    pub fn text_of(err: &anyhow::Error) -> String {
        match Self::of(err).map(|e| &e.prefix) {
            Some(Prefix::Verb(verb)) => format!("armctl {verb}: {err:#}"),
            Some(Prefix::Rejected(code)) => format!("rejected ({code}): {err:#}"),
            _ => format!("armctl: {err:#}"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use anyhow::Context;

    #[test]
    fn the_class_survives_added_context() {
        let err = Err::<(), _>(CliError::new(exit_code::NOT_ANSWERING, "no_daemon", "gone"))
            .context("reading the status")
            .unwrap_err();
        assert_eq!(CliError::exit_of(&err), exit_code::NOT_ANSWERING);
        assert_eq!(
            CliError::json_of(&err),
            serde_json::json!({"error": "no_daemon", "code": "no_daemon", "message": "reading the status: gone"})
        );
        assert_eq!(CliError::text_of(&err), "armctl: reading the status: gone");
    }

    #[test]
    fn an_unclassified_error_is_a_failure() {
        let err = anyhow::anyhow!("disk full");
        assert_eq!(CliError::exit_of(&err), exit_code::FAILURE);
        assert_eq!(CliError::json_of(&err)["error"], "error");
    }
}
