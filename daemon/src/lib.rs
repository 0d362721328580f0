//! armd: the real-time control daemon.
//!
//! Folders by concern:
//! - [`control_loop`]: the loop thread: the clock of the two timing modes and the plant link
//!   ([`control_loop::runner`]) around one control cycle ([`control_loop::ControlLoop`]:
//!   joint-state screening, commands, trajectory sampling, controller step, torque guard,
//!   cycle record), and the loop's allocation pool;
//! - [`server`]: the non-real-time threads that talk to clients and systemd: the control
//!   server (with its validation worker), the safety server, the status thread;
//! - [`recorder`]: the thread that drains the loop's cycle records into MCAP files;
//! - [`commands`]: the rings between the servers and the loop; [`shared`]: the state the
//!   loop publishes to the other threads, lock-free;
//! - [`config`]: the configuration file and command line; [`daemon`]: start-up and shutdown.
//!
//! See docs/runtime.md and docs/architecture.md.

pub mod commands;
pub mod config;
pub mod control_loop;
pub mod daemon;
pub mod recorder;
pub mod server;
pub mod shared;

pub use config::cli::DaemonArgs;
pub use config::DaemonConfig;
