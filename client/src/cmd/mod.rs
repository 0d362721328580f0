//! One module per armctl subcommand; each exposes its clap `Args` and a `run` function
//! returning the process exit code.

pub mod bench;
pub mod model;
pub mod status;
pub mod cancel;
pub mod hold;
pub mod resume;
pub mod send;
pub mod switch;
pub mod demo;
pub mod replay;
pub mod scenario;
