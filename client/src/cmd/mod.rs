//! One module per armctl subcommand (`hold`, `resume` and `cancel` share [`safety`]; `replay`
//! is a folder); each exposes its clap `Args` and a `run` function returning the process exit
//! code.

pub mod bench;
pub mod demo;
pub mod model;
pub mod model_bounds;
pub mod obstacles;
pub mod record;
pub mod replay;
pub mod safety;
pub mod scenario;
pub mod scenario_live;
pub mod scenario_live_kazerooni1990;
pub mod scenario_live_sharifi2015;
pub mod scenario_live_soltanpour2009;
pub mod scenario_sweep;
pub mod send;
pub mod status;
pub mod switch;
pub mod urdf;
