//! Starting the recorder from the daemon (seam (b) of docs/runtime.md).

use super::config::{RecordingConfig, RecordingConfigError};
use super::thread::{CreateNew, Recorder, RecorderError, RecorderSetup};
use crate::config::DaemonConfig;
use armd_core::record::{CycleRecord, RecordingMetadata};
use std::sync::atomic::{AtomicU32, AtomicU64};
use std::sync::Arc;

/// What the recorder gets (seam (b)): the consumer side of the cycle ring.
pub struct RecorderContext {
    pub consumer: rtrb::Consumer<CycleRecord>,
    /// Records the loop dropped (ring full); the loop increments it.
    pub drops: Arc<AtomicU64>,
    pub record_dir: Option<std::path::PathBuf>,
    pub config: DaemonConfig,
    /// Fault bits raised outside the loop (`Shared::external_faults`): the recorder raises
    /// `recorder_error` here.
    pub faults: Arc<AtomicU32>,
    /// `Shared::loop_epoch_unix_ns`: the Unix time of loop time 0, set by the loop.
    pub loop_epoch: Arc<AtomicU64>,
}

/// Why the daemon's recorder did not start.
#[derive(Debug, thiserror::Error)]
pub enum RecorderStartError {
    #[error(transparent)]
    Config(#[from] RecordingConfigError),
    #[error("serialising the effective configuration to TOML: {0}")]
    EffectiveConfig(toml::ser::Error),
    #[error(transparent)]
    Recorder(#[from] RecorderError),
}

/// The daemon's effective configuration (file, defaults and command-line flags merged) as
/// TOML text: what a recording needs to be re-run (`armctl replay --verify`).
pub fn effective_config_toml(cfg: &DaemonConfig) -> Result<String, RecorderStartError> {
    toml::to_string(cfg).map_err(RecorderStartError::EffectiveConfig)
}

/// The metadata template of every file this daemon records.
pub fn daemon_metadata(
    cfg: &DaemonConfig,
    dof: usize,
    controllers: &[&str],
) -> Result<RecordingMetadata, RecorderStartError> {
    Ok(RecordingMetadata {
        armd_version: env!("CARGO_PKG_VERSION").to_owned(),
        git_revision: super::git_revision().to_owned(),
        robot: cfg.robot.clone(),
        // Models carry no joint names; ROS tools want some, so joint1..jointN.
        joint_names: (1..=dof).map(|i| format!("joint{i}")).collect(),
        controllers: controllers.iter().map(|s| (*s).to_owned()).collect(),
        config_toml: effective_config_toml(cfg)?,
        timing_mode: cfg.mode.timing().name().to_owned(),
        period_ns: (cfg.cycle.period * 1e9).round() as u64,
        instance: cfg.instance.clone(),
        start_unix_ns: 0,
        file_index: 0,
        previous_recorder_error: None,
        controller_diagnostics: Vec::new(),
        // Set per file by the recorder thread (the loop publishes it when it starts).
        loop_epoch_unix_ns: None,
    })
}

/// Starts the recorder thread on the loop's ring. Records from start when `--record DIR` or
/// `[recording].dir` is given; otherwise waits for StartRecording. `diagnostics[i]` names the
/// diagnostic slots of `controllers[i]` (`Controller::diagnostic_names`).
pub fn spawn_daemon_recorder(
    ctx: RecorderContext,
    dof: usize,
    controllers: &[&str],
    diagnostics: &[&[&str]],
) -> Result<Recorder, RecorderStartError> {
    let mut config = RecordingConfig::from_section(ctx.config.extra.get("recording"))?;
    if let Some(dir) = ctx.record_dir {
        config.dir = Some(dir);
    }
    let mut metadata = daemon_metadata(&ctx.config, dof, controllers)?;
    metadata.controller_diagnostics = diagnostics
        .iter()
        .map(|names| names.iter().map(|n| (*n).to_owned()).collect())
        .collect();
    let recorder = Recorder::spawn(RecorderSetup {
        config,
        metadata,
        consumer: ctx.consumer,
        drops: ctx.drops,
        files: Box::new(CreateNew),
        cpu: ctx.config.rt.housekeeping_cpu,
        faults: ctx.faults,
        loop_epoch: ctx.loop_epoch,
    })?;
    Ok(recorder)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::LoopMode;

    #[test]
    fn effective_config_round_trips_through_toml() {
        let mut cfg = DaemonConfig::from_toml("[recording]\nrotate_seconds = 60\n").unwrap();
        cfg.controller = "joint".into();
        cfg.mode = LoopMode::Fast;
        cfg.controllers.joint.kp = vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.0];
        let text = effective_config_toml(&cfg).unwrap();
        let back = DaemonConfig::from_toml(&text).unwrap();
        assert_eq!(back.controller, "joint");
        assert_eq!(back.mode, LoopMode::Fast);
        assert_eq!(back.controllers.joint.kp, cfg.controllers.joint.kp);
        assert_eq!(back.controllers.hold.kd, cfg.controllers.hold.kd);
        let rec = RecordingConfig::from_section(back.extra.get("recording")).unwrap();
        assert_eq!(rec.rotate_seconds, 60);
    }

    #[test]
    fn bad_recording_section_is_named() {
        let cfg = DaemonConfig::from_toml("[recording]\nchunk_interval_ms = 5000\n").unwrap();
        let e = RecordingConfig::from_section(cfg.extra.get("recording")).unwrap_err();
        assert_eq!(
            e.to_string(),
            "[recording].chunk_interval_ms: must be in 1..=1000 ms (a SIGKILL loses at most this much), got 5000"
        );
        let cfg = DaemonConfig::from_toml("[recording]\nrotate_secs = 5\n").unwrap();
        let e = RecordingConfig::from_section(cfg.extra.get("recording"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("rotate_secs"), "{e}");
        let cfg = DaemonConfig::from_toml("[recording]\ntf_rate_hz = 2000\n").unwrap();
        let e = RecordingConfig::from_section(cfg.extra.get("recording")).unwrap_err();
        assert_eq!(
            e.to_string(),
            "[recording].tf_rate_hz: must be in 0..=1000 Hz (0 = no /tf), got 2000"
        );
        let off = DaemonConfig::from_toml("[recording]\ntf_rate_hz = 0\n").unwrap();
        let off = RecordingConfig::from_section(off.extra.get("recording")).unwrap();
        assert_eq!(off.tf_period_ns(), 0);
        assert_eq!(RecordingConfig::default().tf_period_ns(), 10_000_000);
    }
}
