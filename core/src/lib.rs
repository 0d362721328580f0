//! armd-core: the pure part of armd.
//!
//! Robot models, controllers, trajectories, wire payloads and record schemas. Nothing in
//! this crate starts threads, opens IPC services, reads clocks or touches files (robot
//! definitions are parsed from strings handed in by the caller), so the same code runs
//! live in the daemon, offline in replays and scenarios, and in benchmarks.

pub mod control;
pub mod model;
pub mod record;
pub mod scenario;
pub mod sim;
pub mod trajectory;
pub mod wire;

/// Largest joint count any payload or model carries.
pub const MAX_DOF: usize = 8;
