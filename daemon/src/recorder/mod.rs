//! The recorder: a thread that drains the loop's cycle ring into rotating MCAP files.
//! See `docs/recording.md`.

mod config;
mod daemon_glue;
mod file_name;
mod thread;
mod writer;

pub use config::{RecordingConfig, RecordingConfigError};
pub use daemon_glue::{
    daemon_metadata, effective_config_toml, spawn_daemon_recorder, RecorderContext,
    RecorderStartError,
};
pub use file_name::{recording_file_name, unix_now_ns, utc_timestamp};
pub use thread::{
    CreateNew, FileFactory, PendingEvent, Recorder, RecorderError, RecorderHandle, RecorderSetup,
    RecorderStatus, RecordingSink,
};
pub use writer::{mcap_sequence, ChunkOptions, CountingWriter, RecordingWriter};

/// Git revision the daemon was built from (`ARMD_GIT_REVISION` at build time), or `unknown`.
pub fn git_revision() -> &'static str {
    option_env!("ARMD_GIT_REVISION").unwrap_or("unknown")
}
