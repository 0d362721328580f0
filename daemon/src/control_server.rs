//! The control server: the iceoryx2 request-response server on `armd/<instance>/control`.
//!
//! Runs on its own normal-priority thread. Every request is answered: trajectories are decoded,
//! validated and built *here* (never in the loop), then handed to the loop as a boxed
//! [`Trajectory`] through the command ring (seam (a) of docs/runtime.md); the boxes the loop
//! hands back are freed here. Bad requests are answered with `Rejected {code, point, joint,
//! message}` and change nothing.
//!
//! Wire types: see [`armd_core::wire::ControlPoint`] and the headers (docs/protocol.md).

use std::path::PathBuf;
use std::sync::Arc;
use std::time::Duration;

use anyhow::{anyhow, Context, Result};
use armd_core::model::{JVec, JointLimits, RobotModel};
use armd_core::trajectory::{
    ExecutorConfig, RejectCode, SettingsError, TrajectoryError, ValidationConfig, Validator,
};
use armd_core::wire::{
    decode_trajectory, ControlPoint, ControlRequestHeader, ControlResponseHeader, DaemonState,
    RequestKind, ServiceKind, PROTOCOL_VERSION,
};
use iceoryx2::active_request::ActiveRequest;
use iceoryx2::prelude::*;

use crate::commands::{LoopCommand, ServerEnds};
use crate::daemon::ControlContext;
use crate::plant_link::{node, service_name};
use crate::recorder::RecorderHandle;

/// Largest slice (points) a server accepts to preallocate for; larger requests grow the
/// client's segment (PowerOfTwo strategy), not ours.
const RESPONSE_INITIAL_BYTES: usize = 4096;

/// The request-response service type shared with clients.
pub type ControlService = iceoryx2::service::port_factory::request_response::PortFactory<
    ipc::Service,
    [ControlPoint],
    ControlRequestHeader,
    [u8],
    ControlResponseHeader,
>;

type Active =
    ActiveRequest<ipc::Service, [ControlPoint], ControlRequestHeader, [u8], ControlResponseHeader>;

/// A `[trajectory]` or `[executor]` section the daemon refuses. The message carries the
/// whole cause (no `source()`), so `{:#}` does not repeat it.
#[derive(Debug, thiserror::Error)]
pub enum TrajectoryConfigError {
    /// Not the expected shape (unknown key, wrong type).
    #[error("config [{section}]: {error}")]
    Parse {
        section: &'static str,
        error: toml::de::Error,
    },
    /// A value outside its range (names the key, the value and the range).
    #[error("config: {0}")]
    OutOfRange(SettingsError),
}

impl From<SettingsError> for TrajectoryConfigError {
    fn from(e: SettingsError) -> Self {
        TrajectoryConfigError::OutOfRange(e)
    }
}

/// Trajectory settings of the daemon config: `[trajectory]` (validation) and `[executor]`
/// (tolerances, blends), both optional (defaults in `armd_core::trajectory`), each setting
/// range-checked for a loop of period `period` s (no segment, blend or ramp shorter than a
/// cycle; no tolerance NaN, zero or beyond its bound). Called at start-up, before any thread
/// runs, so that a bad section stops the daemon instead of disabling a check.
pub fn trajectory_configs(
    extra: &toml::Table,
    period: f64,
) -> Result<(ValidationConfig, ExecutorConfig), TrajectoryConfigError> {
    let validation: ValidationConfig = match extra.get("trajectory") {
        Some(v) => v
            .clone()
            .try_into()
            .map_err(|error| TrajectoryConfigError::Parse {
                section: "trajectory",
                error,
            })?,
        None => ValidationConfig::default(),
    };
    let executor: ExecutorConfig = match extra.get("executor") {
        Some(v) => v
            .clone()
            .try_into()
            .map_err(|error| TrajectoryConfigError::Parse {
                section: "executor",
                error,
            })?,
        None => ExecutorConfig::default(),
    };
    validation.validate(period)?;
    executor.validate(period)?;
    Ok((validation, executor))
}

/// An answer to one request.
struct Reply {
    header: ControlResponseHeader,
    text: String,
}

impl Reply {
    fn accepted(id: u64, text: impl Into<String>) -> Self {
        Self {
            header: ControlResponseHeader::accepted(id),
            text: text.into(),
        }
    }

    fn rejected(code: RejectCode, text: impl Into<String>) -> Self {
        Self {
            header: ControlResponseHeader::rejected(code, None, None),
            text: text.into(),
        }
    }

    fn from_error(e: &TrajectoryError) -> Self {
        Self {
            header: ControlResponseHeader::from_error(e),
            text: e.to_string(),
        }
    }
}

/// Start the server thread. It runs until the loop is done.
pub fn spawn<const N: usize>(
    ctx: ControlContext<N>,
    recorder: Option<RecorderHandle>,
) -> Result<std::thread::JoinHandle<()>> {
    let (validation, _) = trajectory_configs(&ctx.config.extra, ctx.config.cycle.period)?;
    std::thread::Builder::new()
        .name("armd-control".into())
        .spawn(move || {
            if let Err(e) = run(ctx, validation, recorder) {
                tracing::error!("control server stopped: {e:#}");
            }
        })
        .context("spawning the control server thread")
}

struct Server<const N: usize> {
    model: Arc<dyn RobotModel<N>>,
    limits: JointLimits<N>,
    validation: ValidationConfig,
    controller_names: Vec<&'static str>,
    ends: ServerEnds<N>,
    shared: Arc<crate::shared::Shared>,
    recorder: Option<RecorderHandle>,
    record_dir: Option<PathBuf>,
    config_json: String,
    next_id: u64,
}

fn run<const N: usize>(
    ctx: ControlContext<N>,
    validation: ValidationConfig,
    recorder: Option<RecorderHandle>,
) -> Result<()> {
    if let Err(e) = crate::rt::pin_current_thread(ctx.config.rt.housekeeping_cpu) {
        tracing::debug!("control server not pinned: {e}");
    }
    let node = node(&format!("armd-{}-control", ctx.instance))?;
    let name = service_name(&ctx.instance, ServiceKind::Control)?;
    let service = node
        .service_builder(&name)
        .request_response::<[ControlPoint], [u8]>()
        .request_user_header::<ControlRequestHeader>()
        .response_user_header::<ControlResponseHeader>()
        .max_servers(1)
        .max_clients(16)
        .max_active_requests_per_client(2)
        .max_response_buffer_size(2)
        .open_or_create_with_attributes(&armd_plant::link::protocol_verifier()?)
        .with_context(|| {
            format!("opening service {name} (is another armd running as this instance?)")
        })?;
    let server = service
        .server_builder()
        .initial_max_slice_len(RESPONSE_INITIAL_BYTES)
        .allocation_strategy(AllocationStrategy::PowerOfTwo)
        .create()
        .context("creating the control server port")?;

    let model = ctx.model.clone();
    let limits = *model.limits();
    let (_, executor) = trajectory_configs(&ctx.config.extra, ctx.config.cycle.period)?;
    let config_json = serde_json::json!({
        "protocol": PROTOCOL_VERSION,
        "instance": ctx.instance,
        "robot": model.name(),
        "dof": N,
        "controllers": ctx.controller_names,
        "limits": {
            "q_min": limits.q_min.as_slice(),
            "q_max": limits.q_max.as_slice(),
            "qd_max": limits.qd_max.as_slice(),
            "qdd_max": limits.qdd_max.as_slice(),
            "tau_max": limits.tau_max.as_slice(),
        },
        "trajectory": validation,
        "executor": executor,
        "numbering": {"point": "0-based", "joint": "1-based"},
    })
    .to_string();
    let record_dir = ctx
        .config
        .extra
        .get("recording")
        .and_then(|r| r.get("dir"))
        .and_then(|d| d.as_str())
        .map(PathBuf::from);
    let mut s = Server {
        model,
        limits,
        validation,
        controller_names: ctx.controller_names,
        ends: ctx.ends,
        shared: ctx.shared,
        recorder,
        record_dir,
        config_json,
        next_id: 1,
    };
    // The loop starts with the executor defaults; hand it the configured ones.
    if s.ends
        .send(LoopCommand::ConfigureExecutor(executor))
        .is_err()
    {
        tracing::warn!("control: command ring full, [executor] settings not applied");
    }
    tracing::info!(service = %name, "control server ready");
    while !s
        .shared
        .loop_done
        .load(std::sync::atomic::Ordering::Acquire)
    {
        s.ends.collect_returns();
        let mut busy = false;
        while let Some(active) = server.receive().context("receiving a control request")? {
            busy = true;
            let reply = s.handle(&active);
            if let Err(e) = respond(&active, &reply) {
                tracing::warn!("control: could not answer a request: {e:#}");
            }
        }
        if !busy {
            std::thread::sleep(Duration::from_millis(2));
        }
    }
    s.ends.collect_returns();
    Ok(())
}

fn respond(active: &Active, reply: &Reply) -> Result<()> {
    let bytes = reply.text.as_bytes();
    let mut response = active
        .loan_slice_uninit(bytes.len())
        .map_err(|e| anyhow!("loaning a response: {e:?}"))?;
    *response.user_header_mut() = reply.header;
    let response = response.write_from_slice(bytes);
    response
        .send()
        .map_err(|e| anyhow!("sending a response: {e:?}"))?;
    Ok(())
}

impl<const N: usize> Server<N> {
    fn handle(&mut self, active: &Active) -> Reply {
        let h = *active.user_header();
        if h.protocol != PROTOCOL_VERSION {
            return Reply::rejected(
                RejectCode::Malformed,
                format!("request speaks armd protocol version {}, this daemon speaks {PROTOCOL_VERSION}", h.protocol),
            );
        }
        let Some(kind) = RequestKind::from_u32(h.kind) else {
            return Reply::rejected(
                RejectCode::Malformed,
                format!("unknown request kind {}", h.kind),
            );
        };
        match kind {
            RequestKind::SubmitTrajectory => self.submit(&h, active.payload()),
            RequestKind::Cancel => self.command(LoopCommand::Cancel, "cancelling"),
            RequestKind::Hold => self.command(LoopCommand::Hold, "holding"),
            RequestKind::Resume => self.command(LoopCommand::Resume, "resuming"),
            RequestKind::SwitchController => {
                let name = h.name();
                match self.controller_names.iter().position(|c| *c == name) {
                    Some(i) => self.command(
                        LoopCommand::SwitchController(i),
                        format!("switching to {name}"),
                    ),
                    None => Reply::rejected(
                        RejectCode::UnknownController,
                        format!(
                            "unknown controller {name:?} (available: {})",
                            self.controller_names.join(", ")
                        ),
                    ),
                }
            }
            RequestKind::StartRecording => self.start_recording(h.name()),
            RequestKind::StopRecording => match &self.recorder {
                None => Reply::rejected(
                    RejectCode::Internal,
                    "recording is not available in this daemon",
                ),
                Some(r) => match r.stop() {
                    Ok(Some(path)) => Reply::accepted(0, path.display().to_string()),
                    Ok(None) => Reply::accepted(0, "not recording"),
                    Err(e) => Reply::rejected(
                        RejectCode::Internal,
                        format!("stopping the recording: {e}"),
                    ),
                },
            },
            RequestKind::GetConfig => Reply::accepted(0, self.config_json.clone()),
        }
    }

    fn start_recording(&mut self, dir: &str) -> Reply {
        let Some(r) = &self.recorder else {
            return Reply::rejected(
                RejectCode::Internal,
                "recording is not available in this daemon",
            );
        };
        let dir = if dir.is_empty() {
            self.record_dir.clone()
        } else {
            Some(PathBuf::from(dir))
        };
        let Some(dir) = dir else {
            return Reply::rejected(
                RejectCode::Malformed,
                "no recording directory given and none configured ([recording] dir)",
            );
        };
        match r.start(&dir) {
            Ok(path) => Reply::accepted(0, path.display().to_string()),
            Err(e) => Reply::rejected(
                RejectCode::Internal,
                format!("starting the recording in {}: {e}", dir.display()),
            ),
        }
    }

    fn command(&mut self, cmd: LoopCommand<N>, what: impl Into<String>) -> Reply {
        let id = self.shared.status.read().trajectory.id;
        match self.ends.send(cmd) {
            Ok(()) => Reply::accepted(id, what),
            Err(_) => Reply::rejected(
                RejectCode::Busy,
                "the loop's command ring is full; try again",
            ),
        }
    }

    /// The position trajectories start from: the newest measured state.
    fn current_q(&self) -> Result<JVec<N>, Reply> {
        let status = self.shared.status.read();
        match DaemonState::from_u8(status.state) {
            Some(DaemonState::Running) | Some(DaemonState::FaultHold) => {}
            Some(DaemonState::WaitingForPlant) => {
                return Err(Reply::rejected(
                    RejectCode::Busy,
                    "no plant connected yet: the daemon is waiting for joint states",
                ))
            }
            _ => return Err(Reply::rejected(RejectCode::Busy, "the daemon is stopping")),
        }
        if status.dof as usize != N {
            return Err(Reply::rejected(
                RejectCode::Internal,
                "status has no joint state yet",
            ));
        }
        Ok(JVec::<N>::from_fn(|j, _| status.q[j]))
    }

    fn submit(&mut self, h: &ControlRequestHeader, points: &[ControlPoint]) -> Reply {
        let waypoints = match decode_trajectory(h, points) {
            Ok(w) => w,
            Err(e) => return Reply::from_error(&e),
        };
        let q_now = match self.current_q() {
            Ok(q) => q,
            Err(reply) => return reply,
        };
        let id = self.next_id;
        let started = std::time::Instant::now();
        let validator = Validator::new(self.model.as_ref(), self.limits, self.validation);
        let traj = match validator.validate(id, &waypoints, &q_now) {
            Ok(t) => Box::new(t),
            Err(e) => {
                tracing::info!(code = e.code().name(), "trajectory rejected: {e}");
                return Reply::from_error(&e);
            }
        };
        let duration = traj.duration();
        let knots = traj.knot_count();
        match self.ends.send(LoopCommand::Execute(traj)) {
            Ok(()) => {
                self.next_id += 1;
                let validation_ms = started.elapsed().as_secs_f64() * 1e3;
                tracing::info!(
                    id,
                    points = points.len(),
                    duration,
                    validation_ms,
                    "trajectory accepted"
                );
                Reply::accepted(
                    id,
                    format!(
                        "trajectory {id}: {} points ({knots} knots), {duration:.3} s",
                        points.len()
                    ),
                )
            }
            Err(_) => Reply::rejected(
                RejectCode::Busy,
                "the loop's command ring is full; try again",
            ),
        }
    }
}
