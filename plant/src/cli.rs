//! Command line of armd-plant.

use armd_ipc::cli::ProcessArgs;
use clap::Parser;

use crate::config::{PlantConfig, PlantConfigError, PlantMode};

#[derive(Parser, Debug)]
#[command(
    name = "armd-plant",
    version,
    about = "Simulated robot for armd: integrates the plant model and exchanges joint states and torques over iceoryx2"
)]
pub struct PlantArgs {
    #[command(flatten)]
    pub process: ProcessArgs,
    /// stepped: advance one period per command; freerun: own 1 kHz clock.
    #[arg(long, value_enum)]
    pub mode: Option<PlantMode>,
    /// Initial joint positions, rad, comma separated.
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
    pub q0: Option<Vec<f64>>,
    /// Refuse to run without the full real-time set-up of `[rt]` (pinning, SCHED_FIFO,
    /// memory locking, the CPU idle-latency request).
    #[arg(long)]
    pub strict_rt: bool,
}

impl PlantArgs {
    /// The configuration: file (if any) on top of the defaults, then the flags; checked.
    pub fn config(&self) -> Result<PlantConfig, PlantConfigError> {
        let mut cfg = match &self.process.config {
            Some(path) => PlantConfig::from_file(path)?,
            None => PlantConfig::default(),
        };
        self.process
            .override_identity(&mut cfg.robot, &mut cfg.instance);
        if let Some(m) = self.mode {
            cfg.mode = m;
        }
        if let Some(q) = &self.q0 {
            cfg.q0 = q.clone();
        }
        if self.strict_rt {
            cfg.rt.strict = true;
        }
        cfg.validate()?;
        Ok(cfg)
    }
}
