//! Command-line flags every long-running armd process takes (`armd`, `armd-plant`).

use std::path::PathBuf;

/// `--config`, `--robot`, `--instance`: flattened into each process's own flags.
#[derive(clap::Args, Debug, Clone, Default)]
pub struct ProcessArgs {
    /// TOML configuration file (every key optional; defaults are built in).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Robot registry name (default puma560).
    #[arg(long)]
    pub robot: Option<String>,
    /// Instance name: services armd/<instance>/... (default arm0).
    #[arg(long)]
    pub instance: Option<String>,
}

impl ProcessArgs {
    /// The flags over a loaded configuration's robot and instance.
    pub fn override_identity(&self, robot: &mut String, instance: &mut String) {
        if let Some(r) = &self.robot {
            robot.clone_from(r);
        }
        if let Some(i) = &self.instance {
            instance.clone_from(i);
        }
    }
}
