//! armd binary: flags, logging, signals; everything else is in the library.
//!
//! Exit codes: 0 stopped normally; 1 error at run time; 2 bad configuration (unreadable or
//! refused file, parse error, value out of range: nothing was started).

use std::process::ExitCode;

use clap::Parser;

/// Serves the loop thread's per-sample iceoryx2 allocations from a fixed pool (see
/// `armd_daemon::control_loop::loop_pool`).
#[global_allocator]
static ALLOCATOR: armd_daemon::control_loop::loop_pool::LoopPool =
    armd_daemon::control_loop::loop_pool::LoopPool;

/// Exit code for a configuration that cannot be used.
const EXIT_BAD_CONFIG: u8 = 2;

fn main() -> ExitCode {
    let args = armd_daemon::DaemonArgs::parse();
    if args.print_default_config {
        print!("{}", armd_daemon::config::DEFAULT_CONFIG_TOML);
        return ExitCode::SUCCESS;
    }
    armd_ipc::logging::init_service();
    armd_ipc::signals::install();
    match armd_daemon::daemon::run(&args) {
        Ok(summary) => {
            if let (true, Some(s)) = (args.summary, summary) {
                println!("{}", armd_daemon::daemon::summary_json(&s));
            }
            ExitCode::SUCCESS
        }
        Err(e) => {
            if e.downcast_ref::<armd_daemon::config::ConfigError>()
                .is_some()
            {
                eprintln!("armd: config: {e:#}");
                ExitCode::from(EXIT_BAD_CONFIG)
            } else {
                eprintln!("armd: {e:#}");
                ExitCode::from(1)
            }
        }
    }
}
