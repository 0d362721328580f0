//! The daemon's non-real-time servers, each on its own thread and owning its context:
//! the control server ([`control`], `armd/<i>/control`, with the [`validation_worker`]), the
//! safety server ([`safety`], `armd/<i>/safety`: hold, cancel, resume) and the status thread
//! ([`status`], `armd/<i>/status` and sd_notify). [`reply`] holds what the two
//! request-response servers share.

pub mod control;
pub mod reply;
pub mod safety;
pub mod status;
pub mod validation_worker;
