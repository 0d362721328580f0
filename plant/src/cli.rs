//! Command line of armd-plant.

use std::path::PathBuf;

use clap::Parser;

use crate::config::{PlantConfig, PlantConfigError, PlantMode};

#[derive(Parser, Debug)]
#[command(
    name = "armd-plant",
    version,
    about = "Simulated robot for armd: integrates the plant model and exchanges joint states and torques over iceoryx2"
)]
pub struct PlantArgs {
    /// TOML configuration file (every field optional; defaults are built in).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Robot registry name (default puma560).
    #[arg(long)]
    pub robot: Option<String>,
    /// Instance name: services armd/<instance>/... (default arm0).
    #[arg(long)]
    pub instance: Option<String>,
    /// stepped: advance one period per command; freerun: own 1 kHz clock.
    #[arg(long, value_enum)]
    pub mode: Option<PlantMode>,
    /// Initial joint positions, rad, comma separated.
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
    pub q0: Option<Vec<f64>>,
}

impl PlantArgs {
    /// The configuration: file (if any) on top of the defaults, then the flags; checked.
    pub fn config(&self) -> Result<PlantConfig, PlantConfigError> {
        let mut cfg = match &self.config {
            Some(path) => PlantConfig::from_file(path)?,
            None => PlantConfig::default(),
        };
        if let Some(r) = &self.robot {
            cfg.robot = r.clone();
        }
        if let Some(i) = &self.instance {
            cfg.instance = i.clone();
        }
        if let Some(m) = self.mode {
            cfg.mode = m;
        }
        if let Some(q) = &self.q0 {
            cfg.q0 = q.clone();
        }
        cfg.validate()?;
        Ok(cfg)
    }
}
