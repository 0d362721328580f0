//! armd-plant binary: parse flags, load config, run. Everything else lives in the library.
//!
//! Exit codes: 0 stopped (SIGTERM, `faults.exit_after`); 1 error at run time; 2 bad
//! configuration (unreadable or refused file, parse error, value out of range).

use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    let args = armd_plant::cli::PlantArgs::parse();
    armd_ipc::logging::init_service();
    armd_ipc::signals::install();
    let cfg = match args.config() {
        Ok(cfg) => cfg,
        Err(e) => {
            eprintln!("armd-plant: config: {e}");
            return ExitCode::from(EXIT_BAD_CONFIG);
        }
    };
    match armd_plant::run(&cfg) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("armd-plant: {:#}", anyhow::Error::new(e));
            ExitCode::from(1)
        }
    }
}

/// Exit code for a configuration that cannot be used.
const EXIT_BAD_CONFIG: u8 = 2;
