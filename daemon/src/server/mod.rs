//! The daemon's non-real-time servers, each on its own thread and owning its context:
//! the control server ([`control`], `armd/<i>/control`, with the [`validation_worker`]), the
//! safety server ([`safety`], `armd/<i>/safety`: hold, cancel, resume) and the status thread
//! ([`status`], `armd/<i>/status` and sd_notify). [`reply`] holds what the two
//! request-response servers share; [`socket`] serves the same requests to operators on a Unix
//! socket.

pub(crate) mod access_class;
pub(crate) mod client_log;
pub mod control;
pub(crate) mod obstacles;
pub mod reply;
pub mod safety;
pub mod socket;
pub mod status;
pub mod validation_worker;

use armd_ipc::node::NodeError;
use armd_ipc::services::CreateError;

use crate::config::trajectory::TrajectoryConfigError;

/// Why a server thread could not start or stopped serving (logged once by the thread, or
/// returned to start-up).
#[derive(Debug, thiserror::Error)]
pub enum ServerError {
    #[error("cannot start the {thread} thread: {error}")]
    Spawn {
        thread: &'static str,
        error: std::io::Error,
    },
    #[error(transparent)]
    Node(#[from] NodeError),
    #[error(transparent)]
    Service(#[from] CreateError),
    #[error(transparent)]
    Config(#[from] TrajectoryConfigError),
    #[error(transparent)]
    Access(#[from] crate::config::access::AccessConfigError),
    /// The controller table was built from the same sections at start: not expected here.
    #[error(transparent)]
    Controllers(#[from] armd_core::control::registry::RegistryError),
}

/// Start thread `name` running `f`.
pub(crate) fn spawn_thread<T: Send + 'static>(
    name: &'static str,
    f: impl FnOnce() -> T + Send + 'static,
) -> Result<std::thread::JoinHandle<T>, ServerError> {
    std::thread::Builder::new()
        .name(name.into())
        .spawn(f)
        .map_err(|error| ServerError::Spawn {
            thread: name,
            error,
        })
}
