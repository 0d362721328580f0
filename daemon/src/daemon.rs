//! Daemon start-up and shutdown: build everything the loop needs, start the threads, wait for
//! SIGTERM/SIGINT, stop in order.
//!
//! Threads: `armd-loop` (real-time, pinned), `armd-status` (status + sd_notify), the control
//! server and the recorder (see docs/runtime.md for their hooks). The main thread only waits
//! and relays signals.

use std::sync::atomic::Ordering;
use std::sync::Arc;
use std::time::Duration;

use anyhow::{anyhow, Context, Result};
use armd_core::control::registry::RegistryError;
use armd_core::model::{robot_by_name, OwnedRobotVisitor, RobotModel};
use armd_core::record::CycleRecord;
use armd_core::wire::Fault;
use armd_ipc::link::LinkError;
use armd_ipc::node::{live_node_pid, NodeRole};

use crate::commands::command_channel;
use crate::config::cli::DaemonArgs;
use crate::config::{ConfigCheck, ConfigError, DaemonConfig};
use crate::control_loop::guard::TorqueGuard;
use crate::control_loop::runner::{run_loop, CycleObserver, LoopSummary, RunnerSetup};
use crate::control_loop::LoopSetup;
use crate::recorder::RecorderContext;
use crate::server::control::ControlContext;
use crate::server::status::{self, StatusContext};
use crate::shared::Shared;
use armd_core::control::registry::build_table;

/// Options for running the daemon in-process (tests, benchmarks).
#[derive(Default)]
pub struct RunOptions {
    pub duration: Option<f64>,
    pub observer: Option<Box<dyn CycleObserver>>,
}

/// The configuration of `args`, completely checked: a [`ConfigError`] (exit code 2 in
/// `main`) before anything has started.
pub fn checked_config(args: &DaemonArgs) -> Result<(DaemonConfig, ConfigCheck), ConfigError> {
    let cfg = args.config()?;
    let check = cfg.check()?;
    Ok((cfg, check))
}

/// The daemon as started by `main`. Configuration errors come back as a [`ConfigError`]
/// inside the `anyhow::Error` (`main` picks exit code 2 for them).
pub fn run(args: &DaemonArgs) -> Result<Option<LoopSummary>> {
    let (cfg, check) = checked_config(args)?;
    for key in cfg.unknown_keys() {
        tracing::warn!("config: unknown top-level key {key:?} ignored");
    }
    for line in &check.overrides {
        tracing::warn!(
            "safety override: {line}, allowed by [guard] allow_beyond_robot_limits = true"
        );
    }
    if cfg.guard.allow_beyond_robot_limits && check.overrides.is_empty() {
        tracing::info!(
            "[guard] allow_beyond_robot_limits is set, but no setting exceeds the robot's limits"
        );
    }
    let opts = RunOptions {
        duration: args.duration,
        ..Default::default()
    };
    let robot = robot_by_name(&cfg.robot).map_err(|e| ConfigError::UnknownRobot {
        message: e.to_string(),
    })?;
    robot
        .into_visit(RunRobot {
            cfg: &cfg,
            safety_override: !check.overrides.is_empty(),
            args,
            opts,
        })
        .map(Some)
}

/// [`run_robot`] for the configured robot's joint count.
struct RunRobot<'a> {
    cfg: &'a DaemonConfig,
    safety_override: bool,
    args: &'a DaemonArgs,
    opts: RunOptions,
}

impl OwnedRobotVisitor for RunRobot<'_> {
    type Output = Result<LoopSummary>;

    fn visit_owned<const N: usize>(self, model: Box<dyn RobotModel<N>>) -> Self::Output {
        run_robot::<N>(
            Arc::from(model),
            self.cfg,
            self.safety_override,
            self.args,
            self.opts,
        )
    }
}

/// Build the loop for robot `model` and run it to the end. `cfg` has passed
/// [`DaemonConfig::check`]; `safety_override` raises that status flag for the whole run.
pub fn run_robot<const N: usize>(
    model: Arc<dyn RobotModel<N>>,
    cfg: &DaemonConfig,
    safety_override: bool,
    args: &DaemonArgs,
    opts: RunOptions,
) -> Result<LoopSummary> {
    // The private iceoryx2 root, created and checked before the first node (issue 17).
    armd_ipc::iceoryx::use_root(cfg.ipc.root.as_deref())?;
    // Before any service is touched: a second daemon on the same instance would fight the
    // first one for the robot (and publish a confusing status).
    if let Some(pid) = live_node_pid(&NodeRole::Loop.node_name(&cfg.instance)) {
        return Err(LinkError::AnotherDaemon {
            instance: cfg.instance.clone(),
            pid,
        }
        .into());
    }
    // [trajectory] / [executor] ranges, before any thread starts (issue 9 §1).
    crate::config::trajectory::trajectory_configs(&cfg.extra, cfg.cycle.period)?;
    let controllers = build_table::<N>(&cfg.controllers, &cfg.robot)?;
    let names: Vec<&'static str> = controllers.names().collect();
    let obstacle_controllers: Vec<bool> = (0..controllers.len())
        .map(|i| controllers.get(i).is_some_and(|c| c.obstacles().is_some()))
        .collect();
    let initial =
        controllers
            .index_of(&cfg.controller)
            .ok_or_else(|| RegistryError::UnknownController {
                name: cfg.controller.clone(),
                available: names.join(", "),
            })?;
    let hold = controllers
        .index_of("hold")
        .ok_or_else(|| anyhow!("the hold controller is missing from the table"))?;
    let guard = cfg.guard.limits_for::<N>(model.as_ref())?;
    let period = cfg.cycle.period;
    if let Some(w) = &guard.wrench {
        tracing::info!(
            "wrench guard: compliant stop above |f| = {} N or |n| = {} N m (stop damping {:?} N m s/rad)",
            w.force_max,
            w.moment_max,
            w.damping.as_slice()
        );
    }

    let shared = Arc::new(Shared::new());
    if safety_override {
        shared
            .external_faults
            .fetch_or(Fault::SafetyOverride.bit(), Ordering::Relaxed);
    }
    let (server_ends, loop_ends) = command_channel::<N>(cfg.cycle.command_ring);
    let (producer, consumer) = rtrb::RingBuffer::<CycleRecord>::new(cfg.cycle.recorder_ring);

    // Seam (b): the recorder thread consumes `consumer`; it runs for the daemon's lifetime so
    // that StartRecording works at any time, and records from start with --record DIR.
    let recorder = RecorderContext {
        consumer,
        drops: shared.recorder_drops.clone(),
        record_dir: args.record.clone(),
        config: cfg.clone(),
        faults: shared.external_faults.clone(),
        loop_epoch: shared.loop_epoch_unix_ns.clone(),
    };
    let diagnostics: Vec<&[&str]> = (0..controllers.len())
        .map(|i| controllers.get(i).map_or(&[][..], |c| c.diagnostic_names()))
        .collect();
    let recorder = crate::recorder::spawn_daemon_recorder(recorder, N, &names, &diagnostics)?;

    let status = status::spawn(StatusContext {
        instance: cfg.instance.clone(),
        rate: cfg.status.rate,
        watchdog_fraction: cfg.status.watchdog_fraction,
        shared: shared.clone(),
        housekeeping_cpu: cfg.rt.housekeeping_cpu,
        limits: cfg.control.status_limits(),
    })?;

    let setup = RunnerSetup {
        loop_setup: LoopSetup {
            model: model.clone(),
            controllers,
            initial_controller: initial,
            hold_controller: hold,
            guard: TorqueGuard::new(guard.tau_max, guard.tau_rate_max, period)
                .with_wrench_guard(guard.wrench),
            period,
            plant_lost_after: cfg.cycle.plant_lost_after,
            record_poses: true,
            mode: cfg.mode.timing(),
            rt_active: false,
        },
        commands: Some(loop_ends),
        recorder: Some(producer),
        shared: shared.clone(),
        instance: cfg.instance.clone(),
        mode: cfg.mode,
        cpu: cfg.rt.cpu,
        priority: cfg.rt.priority,
        mlockall: cfg.rt.mlockall,
        cpu_dma_latency_us: cfg.rt.settings().cpu_dma_latency_us,
        strict_rt: cfg.rt.strict,
        fast_sample_timeout: Duration::from_secs_f64(cfg.cycle.fast_sample_timeout),
        fast_recorder_wait: crate::control_loop::runner::FAST_RECORDER_WAIT,
        duration: opts.duration,
        observer: opts.observer,
    };
    let loop_thread = std::thread::Builder::new()
        .name("armd-loop".into())
        .spawn(move || run_loop(setup))
        .context("spawning the loop thread")?;

    // Seam (a): the control server takes `server_ends` (and frees what the loop hands back); it
    // exits once the loop is done.
    let ctx = ControlContext {
        instance: cfg.instance.clone(),
        model,
        controller_names: names,
        obstacle_controllers,
        ends: server_ends,
        shared: shared.clone(),
        config: cfg.clone(),
    };
    crate::server::control::spawn(ctx, Some(recorder.handle()))?;

    tracing::info!(instance = %cfg.instance, mode = ?cfg.mode, controller = %cfg.controller, "armd started");
    // Once running (a refused start says only why it was refused).
    armd_ipc::iceoryx::warn_unless_on_ram_filesystem();
    let mut bad_state_log = crate::control_loop::state_screen::BadStateLog::new(&cfg.robot, N);
    while !loop_thread.is_finished() {
        bad_state_log.poll(&shared.bad_state.read());
        if armd_ipc::signals::terminate_requested() && !shared.stop.load(Ordering::Relaxed) {
            tracing::info!("termination requested: holding and stopping");
            shared.stop.store(true, Ordering::Relaxed);
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    let summary = loop_thread
        .join()
        .map_err(|_| anyhow!("the loop thread panicked"))?;
    // The loop has dropped its end of the ring: drain it and finish the file (summary, index).
    // A recorder fault was logged when it happened (once); it is not repeated here.
    recorder.shutdown();
    // The status thread exits after publishing the final state.
    shared.loop_done.store(true, Ordering::Release);
    match status.join() {
        Ok(Err(e)) => tracing::warn!("status thread: {e}"),
        Err(_) => tracing::warn!("status thread panicked"),
        Ok(Ok(())) => {}
    }
    let summary = summary?;
    tracing::info!(cycles = summary.cycles, "armd stopped");
    Ok(summary)
}

/// The `--summary` line.
pub fn summary_json(s: &LoopSummary) -> String {
    let n = s.final_state.dof as usize;
    serde_json::json!({
        "cycles": s.cycles,
        "loop_time_s": s.loop_time,
        "wall_time_s": s.wall_time,
        "real_time_factor": if s.wall_time > 0.0 { s.loop_time / s.wall_time } else { 0.0 },
        "state_digest": format!("{:016x}", s.state_digest),
        "final_seq": s.final_state.seq,
        "q": &s.final_state.q[..n],
        "qd": &s.final_state.qd[..n],
        "q_bits": s.final_state.q[..n].iter().map(|v| format!("{:016x}", v.to_bits())).collect::<Vec<_>>(),
        "rt_active": s.rt_active,
        "deadline_misses": s.deadline_misses,
        "missing_samples": s.missing_samples,
        "skipped_samples": s.skipped_samples,
        "faults": s.faults.names().collect::<Vec<_>>(),
        "compute_us": { "p50": s.compute.p50 as f64 * 1e-3, "p99": s.compute.p99 as f64 * 1e-3 },
        "cycle_us": { "p50": s.cycle.p50 as f64 * 1e-3, "p99": s.cycle.p99 as f64 * 1e-3 },
    })
    .to_string()
}
