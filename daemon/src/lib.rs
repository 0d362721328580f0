//! armd: the real-time control daemon.
//!
//! A pinned SCHED_FIFO loop thread (`runner`) runs one [`control_loop::ControlLoop`] cycle
//! per millisecond against a plant process over iceoryx2 (`plant_link`); a status thread
//! publishes [`armd_core::wire::Status`] and talks to systemd; the control server and the
//! recorder plug in through lock-free rings (`commands`, the cycle-record ring). See
//! docs/runtime.md.

pub mod cli;
pub mod commands;
pub mod config;
pub mod control_config;
pub mod control_loop;
pub mod control_server;
pub mod daemon;
pub mod guard;
pub mod histogram;
pub mod loop_pool;
pub mod motion;
pub mod plant_link;
pub mod recorder;
pub mod runner;
pub mod safety_server;
pub mod seqlock;
pub mod shared;
pub mod state_screen;
pub mod status_thread;
pub mod tracking_switch;
pub mod validation_worker;

pub use cli::DaemonArgs;
pub use config::DaemonConfig;
