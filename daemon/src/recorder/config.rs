//! The `[recording]` section of the daemon configuration.

use serde::{Deserialize, Serialize};
use std::path::PathBuf;
use thiserror::Error;

/// A `[recording]` section that does not parse or makes no sense.
#[derive(Debug, Error)]
pub enum RecordingConfigError {
    #[error("[recording]: {0}")]
    Toml(#[from] toml::de::Error),
    #[error("[recording].{key}: {why}")]
    Invalid { key: &'static str, why: String },
}

/// How and where cycles are recorded. The loop-to-recorder ring capacity is
/// `[loop].recorder_ring` (owned by the runtime).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RecordingConfig {
    /// Record from start into this directory (`armd --record DIR` sets it). None: record
    /// only when a StartRecording request arrives.
    pub dir: Option<PathBuf>,
    /// Close the current chunk (and hand it to the OS) at least this often, ms, so that a
    /// SIGKILL loses at most this much.
    pub chunk_interval_ms: u64,
    /// Target uncompressed chunk size, bytes (a chunk is also closed when it reaches this).
    pub chunk_bytes: u64,
    /// zstd level (0 = zstd's default, 3). Levels 1 and 9 give the same size on cycle data
    /// (float mantissas do not compress further).
    pub zstd_level: u32,
    /// Write MCAP message-index records after each chunk (16 bytes per message, uncompressed:
    /// about 30 % of the file). Readers (Foxglove, `mcap` Python, armctl replay) work from the
    /// chunk index without them; turn on for tools that seek by message index.
    pub message_indexes: bool,
    /// Start a new file when the current one reaches this many bytes (0 = never).
    pub rotate_bytes: u64,
    /// Start a new file after this many seconds of recorded time (0 = never).
    pub rotate_seconds: u64,
    /// Period of the `/status` topic in recorded time, ms.
    pub status_interval_ms: u64,
    /// How long the recorder thread sleeps when the ring is empty, ms.
    pub poll_interval_ms: u64,
}

impl Default for RecordingConfig {
    fn default() -> Self {
        Self {
            dir: None,
            chunk_interval_ms: 500,
            chunk_bytes: 4 * 1024 * 1024,
            zstd_level: 0,
            message_indexes: false,
            rotate_bytes: 2 * 1024 * 1024 * 1024,
            rotate_seconds: 3600,
            status_interval_ms: 100,
            poll_interval_ms: 2,
        }
    }
}

impl RecordingConfig {
    /// Parses the `[recording]` table of the daemon configuration (kept raw by the runtime's
    /// config in `DaemonConfig::extra`); None gives the defaults.
    pub fn from_section(section: Option<&toml::Value>) -> Result<Self, RecordingConfigError> {
        let config: Self = match section {
            Some(v) => v.clone().try_into()?,
            None => Self::default(),
        };
        config.validate()?;
        Ok(config)
    }

    pub fn validate(&self) -> Result<(), RecordingConfigError> {
        if self.chunk_interval_ms == 0 || self.chunk_interval_ms > 1000 {
            return Err(RecordingConfigError::Invalid {
                key: "chunk_interval_ms",
                why: format!(
                    "must be in 1..=1000 ms (a SIGKILL loses at most this much), got {}",
                    self.chunk_interval_ms
                ),
            });
        }
        if self.chunk_bytes < 1024 {
            return Err(RecordingConfigError::Invalid {
                key: "chunk_bytes",
                why: format!("must be at least 1024, got {}", self.chunk_bytes),
            });
        }
        if self.zstd_level > 19 {
            return Err(RecordingConfigError::Invalid {
                key: "zstd_level",
                why: format!("must be in 0..=19, got {}", self.zstd_level),
            });
        }
        if self.status_interval_ms == 0 {
            return Err(RecordingConfigError::Invalid {
                key: "status_interval_ms",
                why: "must be >= 1".into(),
            });
        }
        Ok(())
    }
}
