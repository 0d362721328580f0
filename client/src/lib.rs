//! armctl: the client library and command implementations for armd.

pub mod cli_error;
pub mod client;
pub mod client_name;
pub mod cmd;
pub mod exit_code;
pub mod live_run;
pub mod planar_plot;
pub mod planar_shape;
pub mod plot;
pub mod progress;
pub mod recording;
pub mod socket;
