//! armd-ipc: the transport every armd process shares.
//!
//! `armd` (daemon), `armd-plant` (simulator, or a robot driver) and `armctl` (client) depend on
//! `armd-core` and this crate only, never on each other. Everything they must agree on to talk
//! to each other, and the process plumbing each of them needs, is defined here once:
//!
//! - [`iceoryx`]: the iceoryx2 configuration every node is created with (one place);
//! - [`node`]: creating nodes, their names, the one-process-per-role check;
//! - [`services`]: one definition per service (name, payload type, QoS, protocol attribute)
//!   and the opening helpers of the side that creates each;
//! - [`link`]: the plant link (state and command services with their events), opened for the
//!   plant side and for the daemon side;
//! - [`client`]: the client side of the status, control and safety services, every failure
//!   described in one line;
//! - [`clock`], [`signals`], [`notify`] (sd_notify), [`rt`] (pinning, SCHED_FIFO, mlockall),
//!   [`cpu_latency`] (the `/dev/cpu_dma_latency` request);
//! - [`bounded_read`], [`config_file`], [`cli`]: reading input and configuration files, and
//!   the command-line flags every process shares; [`logging`]: log set-up of the binaries.

pub mod bounded_read;
pub mod cli;
pub mod client;
pub mod clock;
pub mod config_file;
pub mod cpu_latency;
pub mod iceoryx;
pub mod link;
pub mod logging;
pub mod node;
pub mod notify;
pub mod rt;
pub mod services;
pub mod signals;
