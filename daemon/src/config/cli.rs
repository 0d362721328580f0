//! Command line of armd.

use std::path::PathBuf;

use armd_ipc::cli::ProcessArgs;
use clap::Parser;

use crate::config::{check_f64, ConfigError, DaemonConfig, LoopMode};

/// Longest `--duration`, s (a year of loop time: the loop time counts in u64 ns).
const DURATION_MAX_S: f64 = 3.2e7;

#[derive(Parser, Debug, Clone, Default)]
#[command(
    name = "armd",
    version,
    about = "armd: real-time motion-control daemon (1 kHz loop over iceoryx2)"
)]
pub struct DaemonArgs {
    #[command(flatten)]
    pub process: ProcessArgs,
    /// realtime: 1 ms absolute deadlines; fast: no sleeping, simulated time (stepped plant).
    #[arg(long, value_enum)]
    pub mode: Option<LoopMode>,
    /// Controller active at start (default hold).
    #[arg(long)]
    pub controller: Option<String>,
    /// Record every cycle to MCAP files in DIR from the start.
    #[arg(long, value_name = "DIR")]
    pub record: Option<PathBuf>,
    /// Refuse to run when SCHED_FIFO / mlockall / pinning are not permitted.
    #[arg(long)]
    pub strict_rt: bool,
    /// Stop (hold, exit 0) after this much loop time, s: simulated time in fast mode.
    #[arg(long, value_name = "SECONDS")]
    pub duration: Option<f64>,
    /// Print a JSON summary (cycles, wall time, timing, final state, state digest) on exit.
    #[arg(long)]
    pub summary: bool,
    /// Print the built-in default configuration and exit.
    #[arg(long)]
    pub print_default_config: bool,
}

impl DaemonArgs {
    /// File (if any) over the defaults, then the flags, then the robot's default gains where
    /// none are set. Range-checked ([`DaemonConfig::validate`]); the checks that need the
    /// robot model and other components' sections are [`DaemonConfig::check`].
    pub fn config(&self) -> Result<DaemonConfig, ConfigError> {
        let mut cfg = match &self.process.config {
            Some(path) => DaemonConfig::from_file(path)?,
            None => DaemonConfig::default(),
        };
        self.process
            .override_identity(&mut cfg.robot, &mut cfg.instance);
        if let Some(m) = self.mode {
            cfg.mode = m;
        }
        if let Some(c) = &self.controller {
            cfg.controller = c.clone();
        }
        if self.strict_rt {
            cfg.rt.strict = true;
        }
        cfg.resolve_robot_defaults();
        cfg.validate()?;
        if let Some(d) = self.duration {
            check_f64("--duration", d, 1e-3, DURATION_MAX_S, " s")?;
        }
        Ok(cfg)
    }
}
