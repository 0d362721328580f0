//! The `[recording]` section of the daemon configuration.

use serde::{Deserialize, Serialize};
use std::path::PathBuf;
use thiserror::Error;

/// A `[recording]` section that does not parse or makes no sense. (The TOML error is part of
/// the message, not also a `source()`, so that `{:#}` prints it once.)
#[derive(Debug, Error)]
pub enum RecordingConfigError {
    #[error("[recording]: {message}")]
    Toml { message: String },
    #[error("[recording].{key}: {why}")]
    Invalid { key: &'static str, why: String },
}

/// Largest `chunk_bytes`: the open chunk is buffered in memory until it is closed.
pub const CHUNK_BYTES_MAX: u64 = 64 << 20;
/// Smallest non-zero `rotate_bytes`.
pub const ROTATE_BYTES_MIN: u64 = 1 << 20;
/// Largest `rotate_seconds` (a week).
pub const ROTATE_SECONDS_MAX: u64 = 7 * 86_400;
/// Largest `status_interval_ms`.
pub const STATUS_INTERVAL_MS_MAX: u64 = 60_000;
/// Largest `tf_rate_hz` (1 kHz: one `/tf` per cycle of the default loop).
pub const TF_RATE_HZ_MAX: u32 = 1000;
/// Largest `poll_interval_ms`: the ring (`[loop].recorder_ring` = 32 768 cycles by default)
/// must be drained well before it fills.
pub const POLL_INTERVAL_MS_MAX: u64 = 100;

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
    /// Rate of the `/tf` topic (every link frame from the recorded q, computed on the
    /// recorder thread), Hz of recorded time; 0 = no `/tf`. At or above the loop's rate, one
    /// per cycle.
    pub tf_rate_hz: u32,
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
            tf_rate_hz: 100,
        }
    }
}

impl RecordingConfig {
    /// Parses the `[recording]` table of the daemon configuration (kept raw by the runtime's
    /// config in `DaemonConfig::extra`); None gives the defaults.
    pub fn from_section(section: Option<&toml::Value>) -> Result<Self, RecordingConfigError> {
        let config: Self =
            match section {
                Some(v) => v.clone().try_into().map_err(|e: toml::de::Error| {
                    RecordingConfigError::Toml {
                        message: e.to_string().trim_end().to_owned(),
                    }
                })?,
                None => Self::default(),
            };
        config.validate()?;
        Ok(config)
    }

    /// Every numeric key in its documented range (docs/recording.md).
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
        if !(1024..=CHUNK_BYTES_MAX).contains(&self.chunk_bytes) {
            return Err(RecordingConfigError::Invalid {
                key: "chunk_bytes",
                why: format!(
                    "must be in 1024..={CHUNK_BYTES_MAX} bytes (a chunk is held in memory), got {}",
                    self.chunk_bytes
                ),
            });
        }
        if self.rotate_bytes != 0 && self.rotate_bytes < ROTATE_BYTES_MIN {
            return Err(RecordingConfigError::Invalid {
                key: "rotate_bytes",
                why: format!(
                    "must be 0 (never) or at least {ROTATE_BYTES_MIN} bytes, got {}",
                    self.rotate_bytes
                ),
            });
        }
        if self.rotate_seconds > ROTATE_SECONDS_MAX {
            return Err(RecordingConfigError::Invalid {
                key: "rotate_seconds",
                why: format!(
                    "must be in 0..={ROTATE_SECONDS_MAX} s (0 = never), got {}",
                    self.rotate_seconds
                ),
            });
        }
        if !(1..=POLL_INTERVAL_MS_MAX).contains(&self.poll_interval_ms) {
            return Err(RecordingConfigError::Invalid {
                key: "poll_interval_ms",
                why: format!(
                    "must be in 1..={POLL_INTERVAL_MS_MAX} ms, got {}",
                    self.poll_interval_ms
                ),
            });
        }
        if self.zstd_level > 19 {
            return Err(RecordingConfigError::Invalid {
                key: "zstd_level",
                why: format!("must be in 0..=19, got {}", self.zstd_level),
            });
        }
        if !(1..=STATUS_INTERVAL_MS_MAX).contains(&self.status_interval_ms) {
            return Err(RecordingConfigError::Invalid {
                key: "status_interval_ms",
                why: format!(
                    "must be in 1..={STATUS_INTERVAL_MS_MAX} ms, got {}",
                    self.status_interval_ms
                ),
            });
        }
        if self.tf_rate_hz > TF_RATE_HZ_MAX {
            return Err(RecordingConfigError::Invalid {
                key: "tf_rate_hz",
                why: format!(
                    "must be in 0..={TF_RATE_HZ_MAX} Hz (0 = no /tf), got {}",
                    self.tf_rate_hz
                ),
            });
        }
        Ok(())
    }

    /// Period of `/tf` in loop time, ns (0 = no `/tf`).
    pub fn tf_period_ns(&self) -> u64 {
        if self.tf_rate_hz == 0 {
            0
        } else {
            (1e9 / f64::from(self.tf_rate_hz)).round() as u64
        }
    }
}
