//! A small client library for armd: connect to an instance, submit trajectories, hold,
//! resume, cancel, switch controllers, record, and follow progress in the status.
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

use std::time::{Duration, Instant};

use anyhow::{anyhow, Context, Result};
use armd_core::trajectory::{AbortReason, RejectCode, Waypoints};
use armd_core::wire::{
    self, encode_trajectory, ControlPoint, ControlRequestHeader, ControlResponseHeader,
    RequestKind, ServiceKind, Status, TrajectoryProgress, TrajectoryState, PROTOCOL_VERSION,
};
use iceoryx2::port::client::Client;
use iceoryx2::prelude::*;

use crate::cmd::status::{NoDaemon, StatusReader};

/// The daemon's answer to a request.
#[derive(Clone, Debug, PartialEq)]
pub enum Reply {
    /// `id` is the new trajectory's id for a submission, else the current trajectory's (0 =
    /// none). `message` says what happened (for `GetConfig`: the JSON document).
    Accepted { id: u64, message: String },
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
            Reply::Accepted { id, message } => {
                serde_json::json!({"accepted": true, "id": id, "message": message})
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

type ControlClient =
    Client<ipc::Service, [ControlPoint], ControlRequestHeader, [u8], ControlResponseHeader>;

/// A connection to one armd instance.
pub struct ArmClient {
    // Ports before the node: they are dropped first.
    client: ControlClient,
    status: StatusReader,
    instance: String,
    timeout: Duration,
    _node: Node<ipc::Service>,
}

impl ArmClient {
    /// Connects to instance `instance` (`armd/<instance>/control`). Fails with [`NoDaemon`]
    /// when no daemon serves it.
    pub fn connect(instance: &str) -> Result<Self> {
        let node = crate::service::client_node()?;
        let name = wire::service_name(instance, ServiceKind::Control);
        let service_name = crate::service::service_name(instance, ServiceKind::Control)?;
        let verifier = crate::service::protocol_verifier()?;
        use iceoryx2::service::builder::request_response::RequestResponseOpenError as E;
        let service = match node
            .service_builder(&service_name)
            .request_response::<[ControlPoint], [u8]>()
            .request_user_header::<ControlRequestHeader>()
            .response_user_header::<ControlResponseHeader>()
            .open_with_attributes(&verifier)
        {
            Ok(s) => s,
            Err(E::DoesNotExist) => {
                return Err(NoDaemon { instance: instance.into(), service: name, why: "does not exist" }.into())
            }
            Err(E::IncompatibleAttributes) => {
                return Err(anyhow!(
                    "armd instance {instance:?} speaks another protocol version (this armctl speaks {PROTOCOL_VERSION})"
                ))
            }
            Err(e) => return Err(anyhow!("opening {name}: {e:?}")),
        };
        let client = service
            .client_builder()
            .initial_max_slice_len(1024)
            .allocation_strategy(AllocationStrategy::PowerOfTwo)
            .create()
            .context("creating the control client port")?;
        let status = StatusReader::open(instance)?;
        Ok(Self {
            client,
            status,
            instance: instance.into(),
            timeout: Duration::from_secs(30),
            _node: node,
        })
    }

    /// How long to wait for an answer (validation of very large trajectories takes a while).
    pub fn set_timeout(&mut self, timeout: Duration) {
        self.timeout = timeout;
    }

    pub fn instance(&self) -> &str {
        &self.instance
    }

    fn request(&self, header: ControlRequestHeader, points: &[ControlPoint]) -> Result<Reply> {
        let mut request = self
            .client
            .loan_slice_uninit(points.len())
            .map_err(|e| anyhow!("loaning a request: {e:?}"))?;
        *request.user_header_mut() = header;
        let request = request.write_from_slice(points);
        let pending = request
            .send()
            .map_err(|e| anyhow!("sending the request: {e:?}"))?;
        let start = Instant::now();
        loop {
            if let Some(response) = pending
                .receive()
                .map_err(|e| anyhow!("receiving the answer: {e:?}"))?
            {
                let h = *response.user_header();
                let message = String::from_utf8_lossy(response.payload()).into_owned();
                if h.protocol != PROTOCOL_VERSION {
                    return Err(anyhow!(
                        "daemon answered in protocol {}, this armctl speaks {PROTOCOL_VERSION}",
                        h.protocol
                    ));
                }
                return Ok(if h.accepted != 0 {
                    Reply::Accepted { id: h.id, message }
                } else {
                    Reply::Rejected {
                        code: h.code as u16,
                        point: usize::try_from(h.point).ok(),
                        joint: usize::try_from(h.joint).ok(),
                        message,
                    }
                });
            }
            if start.elapsed() > self.timeout {
                return Err(anyhow!(
                    "armd instance {:?} did not answer within {:?}",
                    self.instance,
                    self.timeout
                ));
            }
            std::thread::sleep(Duration::from_millis(1));
        }
    }

    fn command(&self, kind: RequestKind, name: &str) -> Result<Reply> {
        self.request(ControlRequestHeader::command(kind, name), &[])
    }

    /// Submit a trajectory; it preempts the running one.
    pub fn submit(&self, waypoints: &Waypoints) -> Result<Reply> {
        let (header, points) = encode_trajectory(waypoints);
        self.request(header, &points)
    }

    /// Decelerate along the path, stop, drop the trajectory.
    pub fn cancel(&self) -> Result<Reply> {
        self.command(RequestKind::Cancel, "")
    }

    /// Decelerate along the path and wait there.
    pub fn hold(&self) -> Result<Reply> {
        self.command(RequestKind::Hold, "")
    }

    /// Continue after a hold (also leaves a fault hold).
    pub fn resume(&self) -> Result<Reply> {
        self.command(RequestKind::Resume, "")
    }

    /// Bumpless switch to controller `name`.
    pub fn switch_controller(&self, name: &str) -> Result<Reply> {
        self.command(RequestKind::SwitchController, name)
    }

    /// Start recording into `dir` (or the daemon's configured directory).
    pub fn start_recording(&self, dir: Option<&str>) -> Result<Reply> {
        self.command(RequestKind::StartRecording, dir.unwrap_or(""))
    }

    pub fn stop_recording(&self) -> Result<Reply> {
        self.command(RequestKind::StopRecording, "")
    }

    /// The daemon's configuration (robot, limits, controllers, tolerances).
    pub fn config(&self) -> Result<serde_json::Value> {
        match self.command(RequestKind::GetConfig, "")? {
            Reply::Accepted { message, .. } => {
                serde_json::from_str(&message).context("parsing the daemon's config")
            }
            Reply::Rejected { message, .. } => Err(anyhow!("GetConfig rejected: {message}")),
        }
    }

    /// The newest status, waiting up to `timeout`.
    pub fn status(&self, timeout: Duration) -> Result<Status> {
        self.status
            .next(timeout)?
            .ok_or_else(|| anyhow!("armd instance {:?} publishes no status", self.instance))
    }

    /// Follows trajectory `id` in the status until it ends (or `timeout`), calling `progress`
    /// on every status. A trajectory whose id is replaced by a newer one was preempted.
    pub fn wait(
        &self,
        id: u64,
        timeout: Duration,
        mut progress: impl FnMut(&TrajectoryProgress),
    ) -> Result<Outcome> {
        let start = Instant::now();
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
            let Some(s) = self
                .status
                .next(remaining.min(Duration::from_millis(500)))?
            else {
                if start.elapsed() >= timeout {
                    return Err(anyhow!("trajectory {id} still running after {timeout:?}"));
                }
                continue;
            };
            let p = s.trajectory;
            if p.id < id {
                // The loop has not taken the trajectory yet.
                continue;
            }
            outcome.max_torque_step = outcome.max_torque_step.max(s.torque_step_max);
            if p.id > id {
                outcome.state = TrajectoryState::Preempted;
                return Ok(outcome);
            }
            progress(&p);
            outcome.fraction = p.fraction;
            outcome.max_tracking_error = outcome.max_tracking_error.max(p.tracking_error);
            let state = TrajectoryState::from_u8(p.state).unwrap_or(TrajectoryState::None);
            if !matches!(state, TrajectoryState::Executing | TrajectoryState::None) {
                outcome.state = state;
                outcome.abort_reason = AbortReason::from_u8(p.abort_reason);
                return Ok(outcome);
            }
            if start.elapsed() >= timeout {
                return Err(anyhow!("trajectory {id} still running after {timeout:?}"));
            }
        }
    }
}
