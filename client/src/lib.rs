//! armctl: the client library and command implementations for armd.

pub mod client;
pub mod cmd;
pub mod live_run;
pub mod plot;
pub mod recording;
