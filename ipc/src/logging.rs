//! Log set-up of the binaries, the same in every process.
//!
//! armd's own messages go through `tracing` to stderr (`RUST_LOG` selects, default `info`).
//! iceoryx2 logs its own failures with internal type names; each armd program reports every
//! failure itself, in its own words, so iceoryx2's log is kept to what armd cannot report
//! (`IOX2_LOG_LEVEL` still overrides, for debugging).

use iceoryx2::prelude::{set_log_level_from_env_or, LogLevel};

/// A long-running process (`armd`, `armd-plant`): armd's log at `info`, iceoryx2's at `error`.
pub fn init_service() {
    tracing_subscriber::fmt()
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env().unwrap_or_else(|_| "info".into()),
        )
        .with_writer(std::io::stderr)
        .init();
    set_log_level_from_env_or(LogLevel::Error);
}

/// A command-line client (`armctl`): every failure is reported by the command, in one line;
/// iceoryx2 prints only what would end the process.
pub fn init_client() {
    set_log_level_from_env_or(LogLevel::Fatal);
}
