//! A small client library for armd: connect to an instance, submit trajectories, hold,
//! resume, cancel, switch controllers, record, and follow progress in the status.
//!
//! Each service is opened when it is first needed, so a command takes only the capacity it
//! uses: `hold()`, `cancel()` and `resume()` go to `armd/<i>/safety` (capacity reserved for
//! them; no status subscription), submissions and the other requests to `armd/<i>/control`,
//! and only `status()` and `wait()` subscribe to `armd/<i>/status`. Submissions longer than
//! the daemon's `[trajectory] max_points` are refused here, before any request is built
//! ([`PointLimit`]; the daemon checks again before decoding anything).
//!
//! ```no_run
//! use armctl::client::{ArmClient, Reply};
//! use armd_core::trajectory::{JointWaypoint, Waypoints};
//! use std::time::Duration;
//!
//! # fn main() -> anyhow::Result<()> {
//! let arm = ArmClient::connect("arm0")?;
//! let q = arm.status(Duration::from_secs(1))?.q; // start where the robot is
//! let start: Vec<f64> = q[..6].to_vec();
//! let mut goal = start.clone();
//! goal[0] += 0.5;
//! let points = vec![JointWaypoint::new(0.0, &start), JointWaypoint::new(2.0, &goal)];
//! match arm.submit(&Waypoints::Joint(points))? {
//!     Reply::Accepted { id, .. } => {
//!         let outcome = arm.wait(id, Duration::from_secs(30), |p| println!("{:.0} %", 100.0 * p.fraction))?;
//!         println!("trajectory {id}: {}", outcome.state.name());
//!     }
//!     Reply::Rejected { message, .. } => eprintln!("rejected: {message}"),
//! }
//! # Ok(())
//! # }
//! ```

use std::cell::{Cell, OnceCell};
use std::path::Path;
use std::time::{Duration, Instant};

use armd_core::trajectory::{AbortReason, ReachPolicy, RejectCode, TrajectoryError, Waypoints};
use armd_core::wire::{
    self, encode_header, encode_point, ControlPoint, ControlRequestHeader, ControlResponseHeader,
    DaemonState, RequestKind, Status, TrajectoryProgress, TrajectoryState, PROTOCOL_VERSION,
};
use iceoryx2::prelude::*;

use crate::cmd::status::{StatusError, StatusReader};
use crate::exit_code;
use crate::socket::{SocketClient, SocketFailure};
use armd_ipc::client::{ConnectError, RequestClient};
use armd_ipc::services::{service_name, ServiceKind};

/// The daemon's answer to a request.
#[derive(Clone, Debug, PartialEq)]
pub enum Reply {
    /// `id` is the new trajectory's id for a submission, else the current trajectory's (0 =
    /// none). `message` says what happened (for `GetConfig`: the JSON document).
    /// `compliance_margin`: a trajectory checked for the compliance controller, the margin of
    /// the bound (14) along it (inf σmin(J Kp⁻¹ Jᵀ) / σmax(Q); where it is: in `message`).
    Accepted {
        id: u64,
        message: String,
        compliance_margin: Option<f64>,
    },
    /// `point` 0-based, `joint` 1-based (see docs/protocol.md).
    Rejected {
        code: u16,
        point: Option<usize>,
        joint: Option<usize>,
        message: String,
    },
}

impl Reply {
    pub fn is_accepted(&self) -> bool {
        matches!(self, Reply::Accepted { .. })
    }

    /// Name of the rejection code (`position_limit`, ...), `None` when accepted.
    pub fn code_name(&self) -> Option<&'static str> {
        match self {
            Reply::Accepted { .. } => None,
            Reply::Rejected { code, .. } => {
                Some(RejectCode::from_u16(*code).map_or("unknown", RejectCode::name))
            }
        }
    }

    /// The JSON form printed by `armctl ... --json`.
    pub fn to_json(&self) -> serde_json::Value {
        match self {
            Reply::Accepted {
                id,
                message,
                compliance_margin,
            } => {
                let mut v = serde_json::json!({"accepted": true, "id": id, "message": message});
                if let Some(m) = compliance_margin {
                    // H0 = 0: an infinite margin, printed as a number JSON can hold.
                    v["compliance_margin"] = serde_json::json!(m.min(f64::MAX));
                }
                v
            }
            Reply::Rejected {
                point,
                joint,
                message,
                ..
            } => serde_json::json!({
                "accepted": false,
                "code": self.code_name(),
                "message": message,
                "point": point,
                "joint": joint,
            }),
        }
    }
}

/// How a trajectory ended, as seen in the status.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Outcome {
    pub id: u64,
    pub state: TrajectoryState,
    pub abort_reason: AbortReason,
    /// Fraction done when it ended.
    pub fraction: f64,
    /// Largest tracking error seen while waiting (joint rad, or task m).
    pub max_tracking_error: f64,
    /// Largest per-cycle torque change reported by the status while waiting, N m.
    pub max_torque_step: f64,
}

/// How the client checks a submission's length before building the request.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PointLimit {
    /// Ask the daemon (`GetConfig`, once per client) for its `[trajectory] max_points`.
    FromDaemon,
    /// Use this limit without asking.
    Fixed(usize),
    /// No check in the client: the daemon's own check (before it decodes anything) decides.
    /// For tests of that check, or a daemon that does not publish its limit.
    DaemonOnly,
}

/// Failure of a request (the service could not be opened, or no usable answer came).
#[derive(Debug, thiserror::Error)]
pub enum RequestError {
    #[error(transparent)]
    Connect(#[from] ConnectError),
    #[error("armd instance {instance:?} did not answer on {service} within {seconds:.1} s")]
    NoAnswer {
        instance: String,
        service: String,
        seconds: f64,
    },
    #[error("armd instance {instance:?}, {service}: {what}")]
    Transport {
        instance: String,
        service: String,
        what: String,
    },
    #[error(
        "armd instance {instance:?} answered in protocol version {got}, this armctl speaks {PROTOCOL_VERSION}"
    )]
    Protocol { instance: String, got: u32 },
    #[error("armd instance {instance:?}: its configuration is not readable: {what}")]
    BadConfig { instance: String, what: String },
    #[error("armd instance {instance:?}: its recording status is not readable: {what}")]
    BadRecordingStatus { instance: String, what: String },
}

impl RequestError {
    /// armctl's exit code for this failure ([`crate::exit_code`]).
    pub fn exit_code(&self) -> u8 {
        match self {
            RequestError::Connect(e) => exit_code::of_connect(e),
            RequestError::NoAnswer { .. } => exit_code::NOT_ANSWERING,
            _ => exit_code::FAILURE,
        }
    }

    pub fn code_name(&self) -> &'static str {
        match self {
            RequestError::Connect(e) => e.code_name(),
            RequestError::NoAnswer { .. } => "no_answer",
            _ => "error",
        }
    }
}

/// Failure of [`ArmClient::wait`].
#[derive(Debug, thiserror::Error)]
pub enum WaitError {
    #[error(transparent)]
    Status(#[from] StatusError),
    #[error("trajectory {id} still running after {seconds:.0} s")]
    Timeout { id: u64, seconds: f64 },
    #[error(
        "armd instance {instance:?} published no status for {seconds:.0} s while trajectory {id} ran (the daemon stopped?)"
    )]
    DaemonSilent {
        instance: String,
        id: u64,
        seconds: f64,
    },
}

impl WaitError {
    /// armctl's exit code for this failure ([`crate::exit_code`]): a trajectory still running
    /// at the timeout did not succeed; a daemon gone silent is not answering.
    pub fn exit_code(&self) -> u8 {
        match self {
            WaitError::Status(e) => e.exit_code(),
            WaitError::Timeout { .. } => exit_code::NOT_SUCCEEDED,
            WaitError::DaemonSilent { .. } => exit_code::NOT_ANSWERING,
        }
    }

    pub fn code_name(&self) -> &'static str {
        match self {
            WaitError::Status(e) => e.code_name(),
            WaitError::Timeout { .. } => "timeout",
            WaitError::DaemonSilent { .. } => "daemon_silent",
        }
    }
}

/// The larger of `a` and `b`, NaN if either is (`f64::max` would hide a NaN error).
fn nan_max(a: f64, b: f64) -> f64 {
    if a.is_nan() || b.is_nan() {
        f64::NAN
    } else {
        a.max(b)
    }
}

/// How long `wait` accepts a silent status service before it concludes the daemon is gone
/// (the status comes at ~50 Hz; this leaves room for stalls of a loaded machine).
const STATUS_SILENCE: Duration = Duration::from_secs(5);

enum Transport {
    Iceoryx(Node<armd_ipc::iceoryx::Service>),
    Socket(SocketClient),
}

/// A connection to one armd instance.
pub struct ArmClient {
    // Ports before the node: they are dropped first.
    control: OnceCell<RequestClient>,
    safety: OnceCell<RequestClient>,
    status: OnceCell<StatusReader>,
    /// iceoryx2 (the service user), or the operators' socket ([`crate::socket`]).
    transport: Transport,
    instance: String,
    timeout: Duration,
    point_limit: PointLimit,
    /// `[trajectory] max_points` of the daemon, once asked.
    daemon_max_points: Cell<Option<Option<usize>>>,
    /// Who this client says it is, in every request ([`crate::client_name`]).
    identity: wire::ClientIdentity,
}

impl ArmClient {
    /// A client of instance `instance`. Fails with [`ConnectError::NoDaemon`] when no daemon
    /// serves it; opens no port yet (each is opened on first use).
    ///
    /// The transport: the socket when forced (`--socket`, `ARMD_SOCKET`), else iceoryx2 when
    /// this user's root serves the instance, else the daemon's socket at its default place
    /// ([`crate::socket`]).
    pub fn connect(instance: &str) -> Result<Self, ConnectError> {
        let transport = match crate::socket::forced_socket() {
            Some(path) => Transport::Socket(SocketClient::open(path, instance)?),
            None => match Self::iceoryx_node(instance) {
                Ok(node) => Transport::Iceoryx(node),
                Err(e) => Transport::Socket(crate::socket::fallback(instance, e)?),
            },
        };
        Ok(Self {
            control: OnceCell::new(),
            safety: OnceCell::new(),
            status: OnceCell::new(),
            transport,
            instance: instance.into(),
            timeout: Duration::from_secs(30),
            point_limit: PointLimit::FromDaemon,
            daemon_max_points: Cell::new(None),
            identity: crate::client_name::this_process(crate::client_name::client_name()),
        })
    }

    /// Declare `name` in this client's requests (instead of the process's
    /// [`crate::client_name::client_name`]); checked as `--client-name` is.
    pub fn set_client_name(&mut self, name: &str) -> Result<(), wire::ClientNameError> {
        wire::check_client_name(name)?;
        self.identity = crate::client_name::this_process(name);
        Ok(())
    }

    fn iceoryx_node(instance: &str) -> Result<Node<armd_ipc::iceoryx::Service>, ConnectError> {
        let node = armd_ipc::client::client_node()?;
        if !armd_ipc::client::service_exists(instance, ServiceKind::Control)? {
            return Err(ConnectError::NoDaemon {
                instance: instance.into(),
                service: service_name(instance, ServiceKind::Control),
            });
        }
        Ok(node)
    }

    /// The socket this client talks through, if not iceoryx2.
    pub fn socket(&self) -> Option<&Path> {
        match &self.transport {
            Transport::Socket(s) => Some(s.path()),
            Transport::Iceoryx(_) => None,
        }
    }

    /// How long to wait for an answer (validation of very large trajectories takes a while).
    pub fn set_timeout(&mut self, timeout: Duration) {
        self.timeout = timeout;
    }

    /// How submissions are checked against the point limit before a request is built.
    pub fn set_point_limit(&mut self, limit: PointLimit) {
        self.point_limit = limit;
    }

    pub fn instance(&self) -> &str {
        &self.instance
    }

    fn port(
        &self,
        node: &Node<armd_ipc::iceoryx::Service>,
        kind: ServiceKind,
    ) -> Result<&RequestClient, ConnectError> {
        let cell = match kind {
            ServiceKind::Safety => &self.safety,
            _ => &self.control,
        };
        if let Some(p) = cell.get() {
            return Ok(p);
        }
        let port = armd_ipc::client::open_request_client(node, &self.instance, kind)?;
        Ok(cell.get_or_init(|| port))
    }

    fn status_reader(&self) -> Result<&StatusReader, ConnectError> {
        if let Some(r) = self.status.get() {
            return Ok(r);
        }
        let reader = match &self.transport {
            Transport::Iceoryx(node) => StatusReader::open_on(node, &self.instance)?,
            Transport::Socket(socket) => StatusReader::over_socket(socket.clone(), &self.instance),
        };
        Ok(self.status.get_or_init(|| reader))
    }

    fn transport(&self, kind: ServiceKind, what: String) -> RequestError {
        RequestError::Transport {
            instance: self.instance.clone(),
            service: service_name(&self.instance, kind),
            what,
        }
    }

    /// One request with `len` points written straight into the shared-memory loan.
    fn request(
        &self,
        kind: ServiceKind,
        header: ControlRequestHeader,
        len: usize,
        point: impl FnMut(usize) -> ControlPoint,
    ) -> Result<Reply, RequestError> {
        let header = ControlRequestHeader {
            client: self.identity,
            ..header
        };
        let node = match &self.transport {
            Transport::Iceoryx(node) => node,
            Transport::Socket(socket) => {
                return self.request_on_socket(socket, kind, header, len, point)
            }
        };
        let client = self.port(node, kind)?;
        let mut request = client.loan_slice_uninit(len).map_err(|_| {
            self.transport(
                kind,
                format!(
                    "no shared memory for a request of {len} points ({:.1} MB; is /dev/shm full?)",
                    (len * std::mem::size_of::<ControlPoint>()) as f64 / 1e6
                ),
            )
        })?;
        *request.user_header_mut() = header;
        let request = request.write_from_fn(point);
        let pending = request.send().map_err(|_| {
            self.transport(
                kind,
                "the request could not be delivered (the daemon's server is gone or has too many requests of this client in flight)".into(),
            )
        })?;
        let start = Instant::now();
        loop {
            let received = pending.receive().map_err(|_| {
                self.transport(
                    kind,
                    "receiving the answer failed (the daemon stopped?)".into(),
                )
            })?;
            if let Some(response) = received {
                return self.reply(response.user_header(), response.payload());
            }
            if start.elapsed() > self.timeout {
                return Err(RequestError::NoAnswer {
                    instance: self.instance.clone(),
                    service: service_name(&self.instance, kind),
                    seconds: self.timeout.as_secs_f64(),
                });
            }
            std::thread::sleep(Duration::from_millis(1));
        }
    }

    /// The answer in a response header and its text.
    fn reply(&self, h: &ControlResponseHeader, text: &[u8]) -> Result<Reply, RequestError> {
        let message = String::from_utf8_lossy(text).into_owned();
        if h.protocol != PROTOCOL_VERSION {
            return Err(RequestError::Protocol {
                instance: self.instance.clone(),
                got: h.protocol,
            });
        }
        Ok(if h.accepted != 0 {
            Reply::Accepted {
                id: h.id,
                message,
                compliance_margin: h.compliance_margin(),
            }
        } else {
            Reply::Rejected {
                code: h.code as u16,
                point: usize::try_from(h.point).ok(),
                joint: usize::try_from(h.joint).ok(),
                message,
            }
        })
    }

    /// [`ArmClient::request`] on the operators' socket (the daemon hands it to the same
    /// handler; `kind` only names the service in messages).
    fn request_on_socket(
        &self,
        socket: &SocketClient,
        kind: ServiceKind,
        header: ControlRequestHeader,
        len: usize,
        point: impl FnMut(usize) -> ControlPoint,
    ) -> Result<Reply, RequestError> {
        let points: Vec<ControlPoint> = (0..len).map(point).collect();
        match socket.exchange(&header, &points, self.timeout) {
            Ok((h, text)) => self.reply(&h, &text),
            Err(SocketFailure::Connect(e)) => Err(e.into()),
            Err(SocketFailure::NoAnswer) => Err(RequestError::NoAnswer {
                instance: self.instance.clone(),
                service: socket.service(),
                seconds: self.timeout.as_secs_f64(),
            }),
            Err(SocketFailure::Broken(what)) => Err(RequestError::Transport {
                instance: self.instance.clone(),
                service: format!(
                    "{} ({})",
                    socket.service(),
                    service_name(&self.instance, kind)
                ),
                what,
            }),
        }
    }

    fn command(&self, kind: RequestKind, name: &str) -> Result<Reply, RequestError> {
        let service = if kind.is_safety() {
            ServiceKind::Safety
        } else {
            ServiceKind::Control
        };
        self.request(
            service,
            ControlRequestHeader::command(kind, name),
            0,
            |_| ControlPoint::default(),
        )
    }

    /// The point limit submissions are checked against here (None: no check).
    fn max_points(&self) -> Result<Option<usize>, RequestError> {
        match self.point_limit {
            PointLimit::DaemonOnly => Ok(None),
            PointLimit::Fixed(n) => Ok(Some(n)),
            PointLimit::FromDaemon => {
                if let Some(known) = self.daemon_max_points.get() {
                    return Ok(known);
                }
                let config = self.config()?;
                let limit = config["trajectory"]["max_points"]
                    .as_u64()
                    .and_then(|n| usize::try_from(n).ok());
                self.daemon_max_points.set(Some(limit));
                Ok(limit)
            }
        }
    }

    /// Submit a trajectory; it preempts the running one. Longer than the daemon's point limit:
    /// refused here (`too_many_points`) before any request is built.
    pub fn submit(&self, waypoints: &Waypoints) -> Result<Reply, RequestError> {
        self.submit_with_reach(waypoints, ReachPolicy::Strict)
    }

    /// [`ArmClient::submit`] declaring a reach policy: `ReachPolicy::Boundary` lets a
    /// task-space trajectory command poses beyond the workspace (the daemon checks the limits
    /// on the reachable projection and says in its reply how far outside the points are).
    pub fn submit_with_reach(
        &self,
        waypoints: &Waypoints,
        reach: ReachPolicy,
    ) -> Result<Reply, RequestError> {
        if let Err(e) = wire::check_encodable(waypoints) {
            return Ok(Reply::Rejected {
                code: e.code() as u16,
                point: e.point(),
                joint: None,
                message: format!("{e} (refused by armctl before sending)"),
            });
        }
        let mut header = encode_header(waypoints);
        header.reach = reach as u8;
        self.submit_encoded(header, waypoints.len(), |i| encode_point(waypoints, i))
    }

    /// Submit `len` points produced by `point` (written straight into shared memory, no
    /// intermediate copy) under `header` (see [`armd_core::wire::encode_header`]). Checked
    /// against the point limit like [`ArmClient::submit`].
    pub fn submit_encoded(
        &self,
        header: ControlRequestHeader,
        len: usize,
        point: impl FnMut(usize) -> ControlPoint,
    ) -> Result<Reply, RequestError> {
        if let Some(limit) = self.max_points()? {
            if len > limit {
                let e = TrajectoryError::TooManyPoints {
                    point: limit,
                    count: len,
                    limit,
                };
                return Ok(Reply::Rejected {
                    code: e.code() as u16,
                    point: e.point(),
                    joint: None,
                    message: format!(
                        "{e} (the daemon's [trajectory] max_points; refused by armctl before sending)"
                    ),
                });
            }
        }
        self.request(ServiceKind::Control, header, len, point)
    }

    /// Decelerate along the path, stop, drop the trajectory (safety service).
    pub fn cancel(&self) -> Result<Reply, RequestError> {
        self.command(RequestKind::Cancel, "")
    }

    /// Decelerate along the path and wait there (safety service).
    pub fn hold(&self) -> Result<Reply, RequestError> {
        self.command(RequestKind::Hold, "")
    }

    /// Continue after a hold (also leaves a fault hold) (safety service).
    pub fn resume(&self) -> Result<Reply, RequestError> {
        self.command(RequestKind::Resume, "")
    }

    /// Bumpless switch to controller `name`.
    pub fn switch_controller(&self, name: &str) -> Result<Reply, RequestError> {
        self.command(RequestKind::SwitchController, name)
    }

    /// Start recording into `dir` (or the daemon's configured directory).
    pub fn start_recording(&self, dir: Option<&str>) -> Result<Reply, RequestError> {
        self.command(RequestKind::StartRecording, dir.unwrap_or(""))
    }

    pub fn stop_recording(&self) -> Result<Reply, RequestError> {
        self.command(RequestKind::StopRecording, "")
    }

    /// Replace the point obstacles the active controller's null-space subtask avoids (the
    /// HyRiSo laws; issue 13), at most [`wire::MAX_OBSTACLES`]; the daemon checks them (finite,
    /// 0 < r < R; rejected `invalid_obstacle` naming the obstacle and field) and that the
    /// active controller has such a subtask (`no_obstacle_subtask`). Sent as given: nothing is
    /// checked here, the daemon's word is the one that counts.
    pub fn set_obstacles(&self, obstacles: &[wire::Obstacle]) -> Result<Reply, RequestError> {
        self.request(
            ServiceKind::Control,
            wire::encode_obstacles_header(),
            obstacles.len(),
            |i| wire::encode_obstacle(&obstacles[i]),
        )
    }

    /// Remove every run-time and configured obstacle (a `SetObstacles` without any).
    pub fn clear_obstacles(&self) -> Result<Reply, RequestError> {
        self.set_obstacles(&[])
    }

    /// A request answered with a JSON document; `bad` names what is wrong with the answer (not
    /// JSON, or rejected: `KIND rejected: MESSAGE`).
    fn json_answer(
        &self,
        kind: RequestKind,
        bad: impl Fn(String) -> RequestError,
    ) -> Result<serde_json::Value, RequestError> {
        match self.command(kind, "")? {
            Reply::Accepted { message, .. } => {
                serde_json::from_str(&message).map_err(|e| bad(format!("not JSON: {e}")))
            }
            Reply::Rejected { message, .. } => {
                Err(bad(format!("{} rejected: {message}", kind.name())))
            }
        }
    }

    /// The daemon's configuration (robot, limits, controllers, tolerances, service limits).
    pub fn config(&self) -> Result<serde_json::Value, RequestError> {
        self.json_answer(RequestKind::GetConfig, |what| RequestError::BadConfig {
            instance: self.instance.clone(),
            what,
        })
    }

    /// The recorder's state (`RecordingStatus`): `recording`, `file`, `files_finished`,
    /// `cycles_written`, `bytes_written`, `drops`, `fault` (docs/protocol.md).
    pub fn recording_status(&self) -> Result<serde_json::Value, RequestError> {
        self.json_answer(RequestKind::RecordingStatus, |what| {
            RequestError::BadRecordingStatus {
                instance: self.instance.clone(),
                what,
            }
        })
    }

    /// The newest status, waiting up to `timeout` (subscribes to the status on first use).
    pub fn status(&self, timeout: Duration) -> Result<Status, StatusError> {
        let reader = self.status_reader()?;
        reader.next(timeout)?.ok_or_else(|| reader.silent())
    }

    /// Follows trajectory `id` in the status until it ends or can no longer succeed (aborted,
    /// cancelled, preempted, refused by the loop after a fault, the daemon stopping or gone),
    /// or until `timeout`, calling `progress` on every status.
    pub fn wait(
        &self,
        id: u64,
        timeout: Duration,
        mut progress: impl FnMut(&TrajectoryProgress),
    ) -> Result<Outcome, WaitError> {
        let reader = self.status_reader().map_err(StatusError::from)?;
        let start = Instant::now();
        let mut last_status = Instant::now();
        let mut outcome = Outcome {
            id,
            state: TrajectoryState::Executing,
            abort_reason: AbortReason::None,
            fraction: 0.0,
            max_tracking_error: 0.0,
            max_torque_step: 0.0,
        };
        loop {
            let remaining = timeout.saturating_sub(start.elapsed());
            let Some(s) = reader.next(remaining.min(Duration::from_millis(500)))? else {
                if start.elapsed() >= timeout {
                    return Err(WaitError::Timeout {
                        id,
                        seconds: timeout.as_secs_f64(),
                    });
                }
                if last_status.elapsed() >= STATUS_SILENCE {
                    return Err(WaitError::DaemonSilent {
                        instance: self.instance.clone(),
                        id,
                        seconds: last_status.elapsed().as_secs_f64(),
                    });
                }
                continue;
            };
            last_status = Instant::now();
            let p = s.trajectory;
            outcome.max_torque_step = nan_max(outcome.max_torque_step, s.torque_step_max);
            if p.id > id {
                outcome.state = TrajectoryState::Preempted;
                return Ok(outcome);
            }
            let stopping = DaemonState::from_u8(s.state) == Some(DaemonState::Stopping);
            if p.id < id {
                // The loop has not taken it yet (it takes commands every cycle, and reports
                // a trajectory it refuses as aborted); a stopping daemon never will.
                if stopping {
                    outcome.state = TrajectoryState::Aborted;
                    outcome.abort_reason = AbortReason::Shutdown;
                    return Ok(outcome);
                }
                continue;
            }
            progress(&p);
            outcome.fraction = p.fraction;
            outcome.max_tracking_error = nan_max(outcome.max_tracking_error, p.tracking_error);
            let state = TrajectoryState::from_u8(p.state).unwrap_or(TrajectoryState::None);
            if !matches!(state, TrajectoryState::Executing | TrajectoryState::None) {
                outcome.state = state;
                outcome.abort_reason = AbortReason::from_u8(p.abort_reason);
                return Ok(outcome);
            }
            if start.elapsed() >= timeout {
                return Err(WaitError::Timeout {
                    id,
                    seconds: timeout.as_secs_f64(),
                });
            }
        }
    }
}
