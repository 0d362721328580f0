//! The loop thread: [`runner`] owns the clock (absolute deadlines in realtime mode, the
//! plant's answers in fast mode) and the plant link, and runs one [`ControlLoop::cycle`] per
//! period: screen the joint state ([`state_screen`]), apply the servers' commands, sample the
//! trajectory ([`motion`], switching to the tracking controller for it:
//! [`tracking_switch`]), step the controller, guard the torque ([`guard`]; the measured wrench: [`wrench_guard`]), fill the cycle
//! record. Nothing here allocates, locks or logs once the loop runs ([`loop_pool`] serves the
//! few allocations iceoryx2 makes per sample).

mod cycle;
pub mod guard;
pub mod loop_pool;
pub mod motion;
pub mod plant_link;
pub mod runner;
pub mod state_screen;
pub mod tracking_switch;
pub mod wrench_guard;

pub use cycle::{ControlLoop, CycleTiming, LoopSetup};
