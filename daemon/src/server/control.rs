//! The control server: the iceoryx2 request-response server on `armd/<instance>/control`.
//!
//! Runs on its own normal-priority thread and stays responsive whatever is submitted: a
//! submission is checked in O(1) here (its point count against `[trajectory] max_points`
//! *before anything is decoded or allocated*, then the daemon's state), and decoded, validated
//! and built by the validation worker ([`crate::server::validation_worker`], SCHED_BATCH, nice 19);
//! the valid trajectory is handed to the loop as a boxed [`Trajectory`] through the command
//! ring (seam (a) of docs/runtime.md) and the boxes the loop hands back are freed here.
//!
//! Hold, cancel and resume have a path of their own: the safety server
//! ([`crate::server::safety`], `armd/<instance>/safety`) with its own thread, client limits and
//! reserved ring slots. A hold or cancel *supersedes* every submission not yet handed to the
//! loop: it is answered `superseded` at once and never executed (a hold means "stop moving";
//! a trajectory accepted behind it would start the arm again). A newer submission supersedes
//! an older one still being validated the same way (it would have preempted it anyway).
//!
//! Bad requests are answered with `Rejected {code, point, joint, message}` and change nothing.
//! Wire types: see [`armd_core::wire::ControlPoint`] and the headers (docs/protocol.md).

use std::path::PathBuf;
use std::sync::Arc;
use std::time::Duration;

use armd_core::model::{JVec, JointLimits, RobotModel};
use armd_core::trajectory::{ExecutorConfig, RejectCode, TrajectoryError, ValidationConfig};
use armd_core::wire::{DaemonState, Fault, Faults, RequestKind, Status, PROTOCOL_VERSION};
use armd_ipc::node::{self, NodeRole};
use armd_ipc::services::{create_request_server, service_name, ServiceKind};

use armd_core::control::registry::compliance_submission_bound;

use crate::commands::{LoopCommand, SendError, ServerEnds, StopKind};
use crate::config::access::AccessConfig;
use crate::config::trajectory::trajectory_configs;
use crate::config::DaemonConfig;
use crate::recorder::RecorderHandle;
use crate::server::client_log::ClientLog;
use crate::server::obstacles::{self, check_set_obstacles};
use crate::server::reply::{
    check_request, issue_safety, Incoming, Reply, SafetyCommand, SocketRequest,
};
use crate::server::validation_worker::{
    Done, Job, JobError, PointsView, ValidationWorker, WorkerPlacement,
};
use crate::server::{spawn_thread, ServerError};
use crate::shared::Shared;

/// The compliance controller's name in the table.
const COMPLIANCE: &str = "compliance";

/// What the control server gets from start-up (seam (a) of docs/runtime.md).
pub struct ControlContext<const N: usize> {
    pub instance: String,
    pub model: Arc<dyn RobotModel<N>>,
    /// Controller names, in table order (`SwitchController(index)`).
    pub controller_names: Vec<&'static str>,
    /// Per controller, in table order: whether it has an obstacle subtask
    /// (`Controller::obstacles` is `Some`; `SetObstacles` needs the active one to).
    pub obstacle_controllers: Vec<bool>,
    pub ends: ServerEnds<N>,
    /// The loop's status snapshot (current q, trajectory progress, faults).
    pub shared: Arc<Shared>,
    pub config: DaemonConfig,
}

/// Why the loop cannot execute a trajectory now (checked when a submission arrives and again
/// when it has been validated), from the loop's status.
pub fn trajectory_blocker(s: &Status) -> Option<(RejectCode, String)> {
    let faults = Faults(s.faults);
    match DaemonState::from_u8(s.state) {
        Some(DaemonState::WaitingForPlant) => {
            return Some((
                RejectCode::Busy,
                "no plant connected yet: the daemon is waiting for joint states".into(),
            ))
        }
        Some(DaemonState::Stopping) | None => {
            return Some((RejectCode::Busy, "the daemon is stopping".into()))
        }
        _ => {}
    }
    if faults.contains(Fault::PlantLost) {
        return Some((
            RejectCode::PlantLost,
            format!(
                "the plant is not answering (plant_lost since cycle {}, last joint state at cycle {}): there is nothing to execute a trajectory on; the daemon holds and takes trajectories again once the plant is back",
                s.plant_lost_cycle, s.last_state_cycle
            ),
        ));
    }
    if faults.contains(Fault::NonFiniteTorque)
        || faults.contains(Fault::BadState)
        || faults.contains(Fault::WrenchLimit)
    {
        let names: Vec<&str> = Faults(
            s.faults
                & (Fault::NonFiniteTorque.bit() | Fault::BadState.bit() | Fault::WrenchLimit.bit()),
        )
        .names()
        .collect();
        return Some((
            RejectCode::FaultHold,
            format!(
                "resume first: the daemon is in a fault hold ({}); `armctl resume` clears it and holds at the measured position",
                names.join(", ")
            ),
        ));
    }
    None
}

/// Start the control server thread (and the safety server thread it owns). They run until the
/// loop is done.
pub fn spawn<const N: usize>(
    ctx: ControlContext<N>,
    recorder: Option<RecorderHandle>,
) -> Result<std::thread::JoinHandle<()>, ServerError> {
    let (validation, _) = trajectory_configs(&ctx.config.extra, ctx.config.cycle.period)?;
    let log = Arc::new(ClientLog::new(ctx.shared.clone(), recorder.clone()));
    let safety = crate::server::safety::spawn(crate::server::safety::SafetyContext {
        instance: ctx.instance.clone(),
        sender: ctx.ends.commands.clone(),
        shared: ctx.shared.clone(),
        limits: ctx.config.control.safety_limits(),
        housekeeping_cpu: ctx.config.rt.housekeeping_cpu,
        log: log.clone(),
    })?;
    let (to_control, socket_requests) = std::sync::mpsc::sync_channel(SOCKET_QUEUE);
    let socket = spawn_socket(&ctx, validation.max_points, to_control, &log)?;
    spawn_thread("armd-control", move || {
        if let Err(e) = run(ctx, validation, recorder, socket_requests, log) {
            tracing::error!("control server stopped: {e}");
        }
        if safety.join().is_err() {
            tracing::error!("the safety server thread panicked");
        }
        if socket.is_some_and(|s| s.stop_and_join().is_err()) {
            tracing::error!("the socket server thread panicked");
        }
    })
}

/// Socket requests waiting for the control server at most (one more is answered `busy`).
const SOCKET_QUEUE: usize = 16;

/// The operators' socket ([`crate::server::socket`]), unless `[access] socket_enabled` is
/// false (or it cannot be created: logged, the daemon runs without it).
fn spawn_socket<const N: usize>(
    ctx: &ControlContext<N>,
    max_points: usize,
    control: std::sync::mpsc::SyncSender<SocketRequest>,
    log: &Arc<ClientLog>,
) -> Result<Option<crate::server::socket::SocketThread>, ServerError> {
    let access = AccessConfig::from_section(ctx.config.extra.get("access"))?;
    if !access.socket_enabled {
        tracing::info!("operators' socket disabled ([access] socket_enabled = false)");
        return Ok(None);
    }
    let root = armd_ipc::iceoryx::chosen_root()
        .map(std::path::Path::to_path_buf)
        .unwrap_or_else(armd_ipc::iceoryx::root::default_root);
    Ok(crate::server::socket::spawn(
        crate::server::socket::SocketContext {
            instance: ctx.instance.clone(),
            path: access.socket_path(&ctx.instance, &root),
            access,
            sender: ctx.ends.commands.clone(),
            shared: ctx.shared.clone(),
            control,
            max_points,
            housekeeping_cpu: ctx.config.rt.housekeeping_cpu,
            log: log.clone(),
        },
    ))
}

/// A submission the server holds: its request (the payload the worker reads lives in it), the
/// stop generation when it arrived, and whether it has been answered already (superseded).
struct Submission<const N: usize> {
    ticket: u64,
    active: Incoming,
    generation: u64,
    answered: bool,
    q_now: JVec<N>,
    /// It will run on the compliance controller (the bound (14) is checked along it).
    compliance: bool,
}

struct Server<const N: usize> {
    instance: String,
    validation: ValidationConfig,
    controller_names: Vec<&'static str>,
    obstacle_controllers: Vec<bool>,
    /// `[controllers] tracking`: what a trajectory runs on under `hold`.
    tracking: String,
    ends: ServerEnds<N>,
    shared: Arc<Shared>,
    recorder: Option<RecorderHandle>,
    record_dir: Option<PathBuf>,
    config_json: String,
    next_id: u64,
    next_ticket: u64,
    // The worker before the submissions: dropping it waits until it no longer reads them.
    worker: ValidationWorker<N>,
    /// Being validated by the worker.
    in_flight: Option<Submission<N>>,
    /// Next to validate (the newest submission; older waiting ones are superseded).
    waiting: Option<Submission<N>>,
}

fn run<const N: usize>(
    ctx: ControlContext<N>,
    validation: ValidationConfig,
    recorder: Option<RecorderHandle>,
    socket_requests: std::sync::mpsc::Receiver<SocketRequest>,
    log: Arc<ClientLog>,
) -> Result<(), ServerError> {
    if let Err(e) = armd_ipc::rt::pin_current_thread(ctx.config.rt.housekeeping_cpu) {
        tracing::debug!("control server not pinned: {e}");
    }
    let node = node::for_role(NodeRole::Control, &ctx.instance)?;
    let limits = ctx.config.control.control_limits();
    let server = create_request_server(&node, &ctx.instance, ServiceKind::Control, limits)?;

    let model = ctx.model.clone();
    let joint_limits: JointLimits<N> = *model.limits();
    let (_, executor) = trajectory_configs(&ctx.config.extra, ctx.config.cycle.period)?;
    let config_json = config_json(&ctx, model.as_ref(), &validation, &executor);
    let record_dir = ctx
        .config
        .extra
        .get("recording")
        .and_then(|r| r.get("dir"))
        .and_then(|d| d.as_str())
        .map(PathBuf::from);
    let compliance = compliance_submission_bound::<N>(
        ctx.config.controllers.extra.get("compliance"),
        &ctx.config.robot,
    )?;
    let worker = ValidationWorker::spawn(
        model,
        joint_limits,
        validation,
        compliance,
        WorkerPlacement {
            cpu: ctx.config.rt.housekeeping_cpu,
            nice: ctx.config.control.validation_nice,
        },
    )?;
    let mut s = Server {
        instance: ctx.instance.clone(),
        validation,
        controller_names: ctx.controller_names,
        obstacle_controllers: ctx.obstacle_controllers,
        tracking: ctx.config.controllers.tracking.clone(),
        ends: ctx.ends,
        shared: ctx.shared,
        recorder,
        record_dir,
        config_json,
        next_id: 1,
        next_ticket: 1,
        worker,
        in_flight: None,
        waiting: None,
    };
    // The loop starts with the executor defaults; hand it the configured ones.
    if s.ends
        .send(LoopCommand::ConfigureExecutor(executor))
        .is_err()
    {
        tracing::warn!("control: command ring full, [executor] settings not applied");
    }
    tracing::info!(
        service = %service_name(&s.instance, ServiceKind::Control),
        max_clients = limits.max_ports,
        max_nodes = limits.max_nodes,
        "control server ready"
    );
    while !s
        .shared
        .loop_done
        .load(std::sync::atomic::Ordering::Acquire)
    {
        s.ends.collect_returns();
        let mut busy = false;
        loop {
            match server.receive() {
                Ok(Some(active)) => {
                    busy = true;
                    s.handle(Incoming::Iceoryx(active, log.clone()));
                }
                Ok(None) => break,
                Err(e) => {
                    // A broken connection of one client must not stop the server.
                    tracing::warn!("control: receiving a request: {e}");
                    break;
                }
            }
        }
        while let Ok(request) = socket_requests.try_recv() {
            busy = true;
            s.handle(Incoming::Socket(Box::new(request), log.clone()));
        }
        busy |= s.poll_validation();
        s.supersede_on_stop();
        s.dispatch();
        if !busy {
            // Nothing here is urgent (hold has its own server): a 2 ms poll.
            std::thread::sleep(Duration::from_millis(2));
        }
    }
    s.shutdown();
    // Socket requests that arrived at the end: answered like the pending ones.
    while let Ok(request) = socket_requests.try_recv() {
        Incoming::Socket(Box::new(request), log.clone())
            .respond(&Reply::rejected(RejectCode::Busy, "the daemon is stopping"));
    }
    Ok(())
}

fn config_json<const N: usize>(
    ctx: &ControlContext<N>,
    model: &dyn RobotModel<N>,
    validation: &ValidationConfig,
    executor: &ExecutorConfig,
) -> String {
    let limits = model.limits();
    serde_json::json!({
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
        "control": ctx.config.control,
        "numbering": {"point": "0-based", "joint": "1-based"},
    })
    .to_string()
}

impl<const N: usize> Server<N> {
    fn handle(&mut self, active: Incoming) {
        let h = active.header();
        let kind = match check_request(&h) {
            Ok(k) => k,
            Err(reply) => return active.respond(&reply),
        };
        let reply = match kind {
            RequestKind::SubmitTrajectory => return self.receive_submission(active),
            RequestKind::Cancel | RequestKind::Hold | RequestKind::Resume => {
                let command = SafetyCommand::of(kind).expect("a safety request");
                let reply = issue_safety(&self.ends.commands, &self.shared, command);
                // Answer submissions a hold or cancel superseded before this one's reply.
                self.supersede_on_stop();
                reply
            }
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
            RequestKind::SetObstacles => self.set_obstacles(&active),
            RequestKind::GetConfig => Reply::accepted(0, self.config_json.clone()),
            RequestKind::RecordingStatus => match &self.recorder {
                None => Reply::rejected(
                    RejectCode::Internal,
                    "recording is not available in this daemon",
                ),
                Some(r) => Reply::accepted(0, r.status().to_json().to_string()),
            },
        };
        active.respond(&reply);
    }

    /// `SetObstacles`: checked here in O(1) (at most `MAX_OBSTACLES` points, the count
    /// compared first), then applied by the loop between two cycles. The active controller is
    /// the status's: a switch still in the ring is not seen, which is harmless (the loop gives
    /// the set to every controller with an obstacle subtask).
    fn set_obstacles(&mut self, active: &Incoming) -> Reply {
        let index = self.shared.status.read().controller_index as usize;
        match check_set_obstacles(
            &active.header(),
            active.points(),
            &self.controller_names,
            &self.obstacle_controllers,
            index,
        ) {
            Ok(set) => {
                let text = obstacles::accepted_text(&set);
                tracing::info!(obstacles = set.len(), "set_obstacles: {text}");
                self.command(LoopCommand::SetObstacles(set), text)
            }
            Err(reply) => reply,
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
        match self.ends.commands.send(cmd) {
            Ok(_) => Reply::accepted(id, what),
            Err(_) => Reply::rejected(
                RejectCode::Busy,
                "the loop's command ring is full; try again",
            ),
        }
    }

    /// Whether a trajectory submitted now runs on the compliance controller: it is active, or
    /// `hold` is and `[controllers] tracking` is `compliance`. (A switch after acceptance does
    /// not re-check: the bound is a submission check.)
    fn runs_on_compliance(&self) -> bool {
        let status = self.shared.status.read();
        let active = self
            .controller_names
            .get(status.controller_index as usize)
            .copied()
            .unwrap_or("");
        active == COMPLIANCE || (active == "hold" && self.tracking == COMPLIANCE)
    }

    /// The measured position, or why no trajectory can be taken now.
    fn ready_for_trajectory(&self) -> Result<JVec<N>, Reply> {
        let status = self.shared.status.read();
        if let Some((code, message)) = trajectory_blocker(&status) {
            return Err(Reply::rejected(code, message));
        }
        if status.dof as usize != N {
            return Err(Reply::rejected(
                RejectCode::Internal,
                "status has no joint state yet",
            ));
        }
        Ok(JVec::<N>::from_fn(|j, _| status.q[j]))
    }

    /// A new submission: O(1) checks, then it waits for the worker (superseding any older one
    /// not yet handed to the loop).
    fn receive_submission(&mut self, active: Incoming) {
        let points = active.points().len();
        let limit = self.validation.max_points;
        // Before anything is decoded or allocated: the request's length is all we look at.
        if points > limit {
            tracing::info!(
                points,
                limit,
                "submission refused before decoding: too many points"
            );
            let e = TrajectoryError::TooManyPoints {
                point: limit,
                count: points,
                limit,
            };
            let mut reply = Reply::from_error(&e);
            reply.text.push_str(" ([trajectory] max_points)");
            return active.respond(&reply);
        }
        let q_now = match self.ready_for_trajectory() {
            Ok(q) => q,
            Err(reply) => return active.respond(&reply),
        };
        let (generation, _) = self.ends.commands.stop_generation();
        let ticket = self.next_ticket;
        self.next_ticket += 1;
        let newer = format!("a newer submission ({ticket})");
        if let Some(old) = self.waiting.take() {
            supersede(&old, &newer);
        }
        if let Some(old) = self.in_flight.as_mut() {
            if !old.answered {
                supersede(old, &newer);
                old.answered = true;
            }
        }
        tracing::info!(submission = ticket, points, "submission {ticket} received");
        self.waiting = Some(Submission {
            ticket,
            active,
            generation,
            answered: false,
            q_now,
            compliance: self.runs_on_compliance(),
        });
        self.dispatch();
    }

    /// Give the waiting submission to the worker when it is free.
    fn dispatch(&mut self) {
        if self.in_flight.is_some() || self.worker.busy() {
            return;
        }
        let Some(sub) = self.waiting.take() else {
            return;
        };
        let job = Job {
            ticket: sub.ticket,
            id: self.next_id,
            header: sub.active.header(),
            // SAFETY: `sub.active` (which holds the payload) moves into `in_flight` and stays
            // there until the worker hands this job back (`poll_validation`, `shutdown`).
            points: unsafe { PointsView::new(sub.active.points()) },
            q_now: sub.q_now,
            compliance: sub.compliance,
        };
        match self.worker.start(job) {
            Ok(()) => self.in_flight = Some(sub),
            Err(e) => sub
                .active
                .respond(&Reply::rejected(RejectCode::Internal, e.to_string())),
        }
    }

    /// Answer submissions a hold or cancel issued after their arrival supersedes.
    fn supersede_on_stop(&mut self) {
        let (generation, kind) = self.ends.commands.stop_generation();
        let by = format!("a {}", kind.map_or("hold", StopKind::name));
        if let Some(sub) = self.waiting.take_if(|s| s.generation != generation) {
            supersede(&sub, &by);
        }
        if let Some(sub) = self.in_flight.as_mut() {
            if !sub.answered && sub.generation != generation {
                supersede(sub, &by);
                sub.answered = true;
            }
        }
    }

    /// Finish the job the worker is done with, if any.
    fn poll_validation(&mut self) -> bool {
        let done = match self.worker.finished() {
            None => return false,
            Some(Ok(done)) => done,
            Some(Err(e)) => {
                // The worker has gone with this job: it no longer reads its request.
                if let Some(sub) = self.in_flight.take() {
                    tracing::error!(submission = sub.ticket, "{e}");
                    if !sub.answered {
                        sub.active
                            .respond(&Reply::rejected(RejectCode::Internal, e.to_string()));
                    }
                }
                return true;
            }
        };
        match self.in_flight.take() {
            Some(sub) if sub.ticket == done.ticket => self.finish(sub, done),
            other => {
                tracing::error!(
                    submission = done.ticket,
                    "validation result without its submission; discarded"
                );
                self.in_flight = other;
            }
        }
        true
    }

    fn finish(&mut self, sub: Submission<N>, done: Done<N>) {
        let ticket = sub.ticket;
        if sub.answered {
            tracing::info!(
                submission = ticket,
                "submission {ticket} was superseded while it was validated; its result is discarded"
            );
            return;
        }
        let traj = match done.result {
            Ok(t) => t,
            Err(JobError::Rejected(e)) => {
                tracing::info!(code = e.code().name(), "trajectory rejected: {e}");
                return sub.active.respond(&Reply::from_error(&e));
            }
            Err(JobError::Panicked(what)) => {
                return sub.active.respond(&Reply::rejected(
                    RejectCode::Internal,
                    format!(
                        "internal error while validating (a bug in armd, please report it): {what}"
                    ),
                ));
            }
        };
        // The state may have changed while it was validated (a fault, the plant lost).
        if let Some((code, message)) = trajectory_blocker(&self.shared.status.read()) {
            tracing::info!(
                code = code.name(),
                "validated trajectory refused: {message}"
            );
            return sub.active.respond(&Reply::rejected(code, message));
        }
        let id = self.next_id;
        let duration = traj.duration();
        let knots = traj.knot_count();
        // A reach = boundary trajectory with poses beyond the workspace says so on acceptance.
        let beyond = traj
            .boundary_reach()
            .map(|b| format!("; {b}"))
            .unwrap_or_default();
        // The bound (14) for the compliance controller: its margin in the header, where (and
        // a warning when it fails under bound = "warn") in the text.
        let bound = done
            .bound
            .map(|b| format!("; {}", b.summary()))
            .unwrap_or_default();
        let margin = done.bound.map(|b| b.margin() as f32);
        let reply = match self.ends.commands.execute_if_current(traj, sub.generation) {
            Ok(_) => {
                self.next_id += 1;
                tracing::info!(
                    id,
                    submission = ticket,
                    points = done.points,
                    duration,
                    validation_ms = done.validation_ms,
                    "trajectory accepted"
                );
                let mut reply = Reply::accepted(
                    id,
                    format!(
                        "trajectory {id}: {} points ({knots} knots), {duration:.3} s{beyond}{bound}",
                        done.points
                    ),
                );
                if let Some(m) = margin {
                    reply.header.compliance_margin = m;
                }
                reply
            }
            Err(SendError::Superseded(_, kind)) => superseded_reply(&format!("a {}", kind.name())),
            Err(SendError::Full(_)) => Reply::rejected(
                RejectCode::Busy,
                "the loop's command ring is full; try again",
            ),
        };
        sub.active.respond(&reply);
    }

    /// Answer what is pending, then let the worker finish with the request memory.
    fn shutdown(&mut self) {
        let stopping = Reply::rejected(RejectCode::Busy, "the daemon is stopping");
        if let Some(sub) = self.waiting.take() {
            sub.active.respond(&stopping);
        }
        if let Some(sub) = self.in_flight.as_mut() {
            if !sub.answered {
                sub.active.respond(&stopping);
                sub.answered = true;
            }
        }
        // The last job's result is not wanted (its request was answered just above); only
        // the wait matters, so that the request memory outlives the worker's reading of it.
        let _ = self.worker.shutdown();
        self.in_flight = None;
        self.ends.collect_returns();
    }
}

fn superseded_reply(by: &str) -> Reply {
    Reply::rejected(
        RejectCode::Superseded,
        format!(
            "superseded: {by} arrived while this submission was being validated; nothing of it was executed"
        ),
    )
}

fn supersede<const N: usize>(sub: &Submission<N>, by: &str) {
    tracing::info!(
        submission = sub.ticket,
        "submission {} superseded by {by} (answered)",
        sub.ticket
    );
    sub.active.respond(&superseded_reply(by));
}

#[cfg(test)]
mod tests {
    use super::*;

    fn status(state: DaemonState, faults: &[Fault]) -> Status {
        let mut s = Status::zeroed();
        s.state = state as u8;
        for f in faults {
            s.faults |= f.bit();
        }
        s.plant_lost_cycle = 1200;
        s.last_state_cycle = 1195;
        s
    }

    #[test]
    fn regression_send_while_plant_lost_is_rejected_with_plant_lost() {
        let (code, message) =
            trajectory_blocker(&status(DaemonState::FaultHold, &[Fault::PlantLost])).unwrap();
        assert_eq!(code, RejectCode::PlantLost);
        assert_eq!(
            message,
            "the plant is not answering (plant_lost since cycle 1200, last joint state at cycle 1195): there is nothing to execute a trajectory on; the daemon holds and takes trajectories again once the plant is back"
        );
    }

    #[test]
    fn regression_send_in_a_nonfinite_torque_fault_hold_says_resume_first() {
        let (code, message) =
            trajectory_blocker(&status(DaemonState::FaultHold, &[Fault::NonFiniteTorque])).unwrap();
        assert_eq!(code, RejectCode::FaultHold);
        assert_eq!(
            message,
            "resume first: the daemon is in a fault hold (nonfinite_torque); `armctl resume` clears it and holds at the measured position"
        );
        let (code, _) =
            trajectory_blocker(&status(DaemonState::Running, &[Fault::BadState])).unwrap();
        assert_eq!(code, RejectCode::FaultHold);
    }

    #[test]
    fn running_without_blocking_faults_takes_trajectories() {
        assert_eq!(trajectory_blocker(&status(DaemonState::Running, &[])), None);
        // Faults that do not stop control do not block trajectories.
        assert_eq!(
            trajectory_blocker(&status(
                DaemonState::Running,
                &[Fault::RtUnavailable, Fault::RecorderDrops]
            )),
            None
        );
        assert_eq!(
            trajectory_blocker(&status(DaemonState::WaitingForPlant, &[]))
                .unwrap()
                .0,
            RejectCode::Busy
        );
        assert_eq!(
            trajectory_blocker(&status(DaemonState::Stopping, &[]))
                .unwrap()
                .0,
            RejectCode::Busy
        );
    }
}
