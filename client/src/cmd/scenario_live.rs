//! `armctl scenario run NAME --live`: a Tan 2004 scenario through `armd` and `armd-plant`
//! (the Sharifi 2015 scenarios' live plan: [`super::scenario_live_sharifi2015`]).
//!
//! Starts the plant at the scenario's start pose and the daemon (realtime, the requested
//! controller, recording to MCAP) as child processes, sends the scenario's reference as one
//! trajectory, follows it in the status, keeps the daemon holding until the scenario's
//! duration has passed since the trajectory started (the offline run's length), stops the
//! children with SIGTERM (the daemon flushes its recording), and computes the offline
//! runner's [`ScenarioMetrics`] from the recorded cycles.
//!
//! Differences from the offline run, by design:
//! - `tan2004-boundary`: the paper's whole line (to x = 0.9 m, beyond reach from 0.8115 m)
//!   is sent with `reach = "boundary"`, as in `armctl demo`: the daemon checks the limits on
//!   the reachable projection (the stretched arm) and applies its goal tolerance there; the
//!   controller tracks the commanded line, as offline.
//! - Errors are measured against the reference the daemon executed (the recorded desired
//!   pose); the goal is the sent trajectory's end (for the boundary line the unreachable
//!   x = 0.9 m, as offline).
//! - A trajectory that does not succeed (aborted, preempted, lost) is reported in
//!   `abort_reason`, which makes `completed` false and `diverged` true.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::{Duration, Instant};

use anyhow::{anyhow, bail, Context, Result};
use armd_core::model::{puma560, JVec, RobotModel, SerialChain};
use armd_core::record::CycleRecord;
use armd_core::scenario::tan2004::{build, report, GAIN_KEYS};
use armd_core::scenario::{
    error_norms, summarize, ParamSet, Scenario, ScenarioController, ScenarioReport, ScenarioRun,
    Segment, TraceSample,
};
use armd_core::trajectory::{AbortReason, JointWaypoint, ReachPolicy, Waypoints};
use armd_core::wire::{Status, TrajectoryState};
use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion, Vector3};

use crate::client::Reply;
use crate::cmd::demo::boundary_waypoints;
use crate::cmd::scenario::{print_summary, write_report, ScenarioRunArgs};
use crate::live_run::{connect, running_status, start_plant_and_daemon, Children, LiveSetup};
use crate::progress::Progress;
use crate::recording::load_recording;

/// Spacing of the joint waypoints sent for joint-line scenarios, s.
const JOINT_WAYPOINT_SPACING: f64 = 0.02;

/// One trajectory of a live run: sent `start_s` after the first one started.
pub(crate) struct LivePiece {
    pub(crate) start_s: f64,
    pub(crate) waypoints: Waypoints,
    /// `boundary` for the boundary line (it leaves the workspace on purpose).
    pub(crate) reach: ReachPolicy,
}

/// The trajectories sent for a scenario (one per path segment, as the offline runner's goal
/// switches per segment), and the position of the last one's end (base frame, m).
pub(crate) fn live_pieces(
    sc: &Scenario,
    model: &SerialChain<6>,
    line_end_x: f64,
) -> Result<(Vec<LivePiece>, Vector3<f64>)> {
    let segments = sc.path.segments();
    if let [Segment::Line { .. }] = segments {
        let points = boundary_waypoints(sc, line_end_x)?;
        let end = points.last().ok_or_else(|| anyhow!("no waypoints"))?;
        let goal = Vector3::from(end.position);
        let piece = LivePiece {
            start_s: 0.0,
            waypoints: Waypoints::Task(points),
            reach: ReachPolicy::Boundary,
        };
        return Ok((vec![piece], goal));
    }
    let mut pieces = Vec::new();
    let mut goal = Vector3::zeros();
    for (k, seg) in segments.iter().enumerate() {
        let Segment::JointLine { qb, t0, t1, .. } = *seg else {
            bail!(
                "scenario {}: live runs send one task-space line or joint-space lines only",
                sc.name
            );
        };
        // The exact joint reference (positions, rates, accelerations) every 20 ms. The first
        // trajectory starts at t = 0 (the plant rests at q0 until the segment's t0).
        let from = if k == 0 { 0.0 } else { t0 };
        let n = ((t1 - from) / JOINT_WAYPOINT_SPACING).round().max(1.0) as usize;
        let mut warm = sc.q0;
        let points: Vec<JointWaypoint> = (0..=n)
            .map(|i| {
                let t = from + (t1 - from) * i as f64 / n as f64;
                let r = sc.path.joint_reference(model, t, &mut warm);
                let mut w = JointWaypoint::new(t - from, r.q.as_slice());
                let mut qd = [0.0; armd_core::MAX_DOF];
                let mut qdd = [0.0; armd_core::MAX_DOF];
                qd[..6].copy_from_slice(r.qd.as_slice());
                qdd[..6].copy_from_slice(r.qdd.as_slice());
                w.qd = Some(qd);
                w.qdd = Some(qdd);
                w
            })
            .collect();
        goal = model.fk(&qb).translation.vector;
        pieces.push(LivePiece {
            start_s: from,
            waypoints: Waypoints::Joint(points),
            reach: ReachPolicy::Strict,
        });
    }
    Ok((pieces, goal))
}

/// The daemon configuration that carries the scenario's controller parameters when any was
/// set with `--set` (otherwise the daemon's defaults, which are the same values): the
/// `[controllers.hybrid]` table (hybrid, task, dls) and `[controllers.joint]` gains (joint).
fn controller_config(sc: &Scenario, params: &ParamSet) -> Result<String> {
    if !GAIN_KEYS.iter().any(|k| params.is_set(k)) {
        return Ok(String::new());
    }
    let hybrid = toml::to_string(&sc.params).context("writing [controllers.hybrid]")?;
    let list = |v: &[f64; 6]| {
        v.iter()
            .map(|x| format!("{x:?}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    Ok(format!(
        "\n[controllers.hybrid]\n{hybrid}\n[controllers.joint]\nkp = [{}]\nkv = [{}]\n",
        list(&sc.params.kp_q),
        list(&sc.params.kv_q)
    ))
}

pub fn run(
    args: &ScenarioRunArgs,
    kind: ScenarioController,
    params: &ParamSet,
    instance: &str,
) -> Result<ExitCode> {
    let model: SerialChain<6> = puma560();
    let sc = build(&args.name, &model, params)?;
    let duration = sc.duration;
    // The scenario's own line end (the paper's unreachable 0.9 m unless x_end is set), sent
    // with reach = boundary.
    let line_end_x = match sc.path.segments().first() {
        Some(Segment::Line { end, .. }) => end.translation.vector.x,
        _ => f64::NAN,
    };
    let (pieces, goal_position) = live_pieces(&sc, &model, line_end_x)?;
    let extra_config = controller_config(&sc, params)?;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from(format!("out/scenario-live/{}-{}", sc.name, kind.name())));
    std::fs::create_dir_all(&out).with_context(|| format!("creating {}", out.display()))?;
    let out = out.canonicalize().unwrap_or(out);
    if running_status(instance, Duration::from_millis(600)).is_some() {
        bail!(
            "armd instance {instance:?} is already running: scenario run --live starts its own \
             plant and daemon; pick another --instance or stop that one"
        );
    }

    let mut children = Children::default();
    let recordings = start_plant_and_daemon(
        &mut children,
        &LiveSetup {
            instance,
            robot: "puma560",
            mode: "realtime",
            q0: sc.q0.as_slice(),
            out: &out,
            controller: Some(kind.name()),
            config_name: "armd-scenario.toml",
            extra_config: &extra_config,
            plant_config: "",
            executor_config: "",
        },
    )?;
    let client = connect(instance)?;
    if let Reply::Rejected { message, .. } = client.switch_controller(kind.name())? {
        bail!("switching to {}: {message}", kind.name());
    }
    // Send the pieces in turn (each at its start time, after the previous one succeeded),
    // follow them, then keep holding until the scenario's duration has passed.
    let mut started = None;
    let mut first_id = None;
    let mut abort_reason = None;
    for (k, piece) in pieces.iter().enumerate() {
        if let Some(t0) = started {
            let wait = piece.start_s - Instant::now().duration_since(t0).as_secs_f64();
            if wait > 0.0 {
                std::thread::sleep(Duration::from_secs_f64(wait));
            }
        }
        eprintln!(
            "sending trajectory {}/{} of {}: {} {} waypoints, controller {}",
            k + 1,
            pieces.len(),
            sc.name,
            piece.waypoints.len(),
            if matches!(piece.waypoints, Waypoints::Task(_)) {
                "task-space"
            } else {
                "joint-space"
            },
            kind.name()
        );
        let reply = client.submit_with_reach(&piece.waypoints, piece.reach)?;
        let id = match &reply {
            Reply::Accepted { id, .. } => *id,
            Reply::Rejected { .. } => {
                return Err(crate::cmd::scenario_live::rejected(
                    &format!("the scenario's trajectory {}", k + 1),
                    &reply,
                ))
            }
        };
        if started.is_none() {
            started = Some(Instant::now());
            first_id = Some(id);
        }
        let (state, last) = follow(&client, id, duration + 30.0)?;
        abort_reason = match state {
            TrajectoryState::Succeeded => None,
            TrajectoryState::Aborted => {
                let reason = last
                    .map(|s| AbortReason::from_u8(s.trajectory.abort_reason).name())
                    .unwrap_or("?");
                Some(format!("trajectory {id} aborted by the daemon: {reason}"))
            }
            TrajectoryState::None => Some(format!("trajectory {id} did not finish in time")),
            other => Some(format!("trajectory {id} ended {}", other.name())),
        };
        if abort_reason.is_some() {
            break;
        }
    }
    let (Some(started), Some(id)) = (started, first_id) else {
        bail!("scenario {} has no trajectory to send", sc.name);
    };
    let remaining = duration + 0.3 - started.elapsed().as_secs_f64();
    if abort_reason.is_none() && remaining > 0.0 {
        std::thread::sleep(Duration::from_secs_f64(remaining));
    }
    drop(client);
    for line in children.stop() {
        eprintln!("{line}");
    }

    let file = newest_mcap(&recordings)?;
    let loaded = load_recording(&file).map_err(|e| anyhow!("{e}"))?;
    if let Some(w) = &loaded.report.truncated {
        eprintln!("warning: recording {}: {w}", file.display());
    }
    let cycles = (duration / sc.params.period).round() as usize;
    let trace = trace_from_cycles(&model, &loaded.cycles, id, cycles);
    if trace.is_empty() {
        bail!(
            "recording {} has no cycle of trajectory {id}",
            file.display()
        );
    }
    let metrics = summarize(
        &sc,
        kind,
        duration,
        &trace,
        &model.limits().tau_max,
        goal_position,
        abort_reason,
    );
    let p = &sc.params;
    let run = ScenarioRun {
        metrics,
        trace,
        eps: p.eps,
        mu: p.mu,
        mu_delta: std::array::from_fn(|i| p.mu[i] + p.delta[i]),
    };
    let report = report(sc.name, run);
    finish_live_report(&out, &report, args.json, &file)
}

/// The error for a trajectory of a live run that the daemon rejected (exit 4, `rejected`):
/// `the daemon rejected WHAT (REJECT_CODE): MESSAGE`.
pub(crate) fn rejected(what: &str, reply: &Reply) -> anyhow::Error {
    let (Reply::Rejected { message, .. } | Reply::Accepted { message, .. }) = reply;
    crate::cli_error::CliError::new(
        crate::exit_code::REJECTED,
        "rejected",
        format!(
            "the daemon rejected {what} ({}): {message}",
            reply.code_name().unwrap_or("?")
        ),
    )
    .into()
}

/// The end of every live run: the report (metrics.json, plots) in `out`, the metrics on stdout
/// (`--json`) or the summary naming the recording, and the exit code (5, `not_succeeded`, when
/// the run did not complete).
pub(crate) fn finish_live_report(
    out: &Path,
    report: &ScenarioReport,
    json: bool,
    recording: &Path,
) -> Result<ExitCode> {
    write_report(out, report)?;
    if json {
        println!("{}", report.metrics.to_json_text(false)?);
    } else {
        print_summary(&report.summary, Some(out));
        println!("  recording: {}", recording.display());
    }
    crate::cmd::scenario::completed(report)
}

/// Follow trajectory `id` in the status until it stops executing (or `timeout_s` passes):
/// its final state and last status.
pub(crate) fn follow(
    client: &crate::client::ArmClient,
    id: u64,
    timeout_s: f64,
) -> Result<(TrajectoryState, Option<Status>)> {
    let start = Instant::now();
    let mut last = None;
    // Ends its line when dropped, on every return.
    let mut progress = Progress::on_stderr();
    loop {
        let s = client.status(Duration::from_secs(2))?;
        let p = s.trajectory;
        if p.id == id {
            progress.trajectory(p.fraction, p.tracking_error);
            let st = TrajectoryState::from_u8(p.state).unwrap_or(TrajectoryState::None);
            last = Some(s);
            if st != TrajectoryState::Executing {
                return Ok((st, last));
            }
        } else if p.id > id {
            return Ok((TrajectoryState::Preempted, last));
        }
        if start.elapsed() > Duration::from_secs_f64(timeout_s) {
            return Ok((TrajectoryState::None, last));
        }
    }
}

/// The most recently modified `.mcap` file in `dir`.
pub(crate) fn newest_mcap(dir: &Path) -> Result<PathBuf> {
    let mut best: Option<(std::time::SystemTime, PathBuf)> = None;
    for entry in std::fs::read_dir(dir).with_context(|| format!("reading {}", dir.display()))? {
        let path = entry?.path();
        if path.extension().is_some_and(|e| e == "mcap") {
            let modified = std::fs::metadata(&path)?.modified()?;
            if best.as_ref().is_none_or(|(m, _)| modified > *m) {
                best = Some((modified, path));
            }
        }
    }
    best.map(|(_, p)| p)
        .ok_or_else(|| anyhow!("the daemon wrote no recording into {}", dir.display()))
}

/// Trace samples (the offline runner's format) of up to `cycles` recorded cycles from the
/// first cycle of trajectory `id` (the first one sent) on, whatever runs then, timed by the cycle counter from that cycle.
fn trace_from_cycles(
    model: &SerialChain<6>,
    records: &[CycleRecord],
    id: u64,
    cycles: usize,
) -> Vec<TraceSample> {
    let Some(first) = records.iter().position(|r| r.trajectory_id == id) else {
        return Vec::new();
    };
    let c0 = records[first].cycle;
    let period = model_period(records, first);
    // On a stale-state cycle (no fresh plant sample) the loop re-sends the last torque without
    // stepping the controller, so the record carries no controller diagnostics; carry the
    // previous cycle's forward so that mode and region counts see the controller's real
    // switches, not one spurious switch to `hold` and back per stale cycle.
    let mut last_diagnostics = records[first].diagnostics;
    records[first..]
        .iter()
        .take(cycles)
        .map(|r| {
            let diagnostics = if r.flags & CycleRecord::FLAG_STALE_STATE != 0 {
                last_diagnostics
            } else {
                r.diagnostics
            };
            last_diagnostics = diagnostics;
            let q = JVec::<6>::from_column_slice(&r.q[..6]);
            let actual = model.fk(&q);
            let desired = recorded_desired(model, r);
            let (position_error, orientation_error) = error_norms(&desired, &actual);
            let s6 = |a: &[f64]| -> [f64; 6] { std::array::from_fn(|i| a[i]) };
            TraceSample {
                t: (r.cycle - c0) as f64 * period,
                q: s6(&r.q),
                qd: s6(&r.qd),
                x_des: desired.translation.vector.into(),
                x: actual.translation.vector.into(),
                position_error,
                orientation_error,
                gamma: model.singular_conditions(&q).values,
                tau_cmd: s6(&r.tau_controller),
                tau_applied: s6(&r.tau_command),
                diagnostics,
            }
        })
        .collect()
}

/// Cycle period from the recorded timestamps (1 ms unless the daemon says otherwise).
fn model_period(records: &[CycleRecord], first: usize) -> f64 {
    let tail = &records[first..];
    match (tail.first(), tail.last()) {
        (Some(a), Some(b)) if b.cycle > a.cycle && b.t_ns > a.t_ns => {
            (b.t_ns - a.t_ns) as f64 * 1e-9 / (b.cycle - a.cycle) as f64
        }
        _ => 1e-3,
    }
}

/// The desired pose of a recorded cycle: FK of the joint reference, else the task reference.
fn recorded_desired(model: &SerialChain<6>, r: &CycleRecord) -> Isometry3<f64> {
    if r.q_des[..6].iter().all(|v| v.is_finite()) {
        return model.fk(&JVec::<6>::from_column_slice(&r.q_des[..6]));
    }
    let [w, i, j, k] = r.ee_orientation_des;
    let p = r.ee_position_des;
    Isometry3::from_parts(
        Translation3::new(p[0], p[1], p[2]),
        UnitQuaternion::from_quaternion(Quaternion::new(w, i, j, k)),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use armd_core::control::Tan2004Params;
    use armd_core::scenario::{find_scenario, scenario_params};

    #[test]
    fn controller_parameters_reach_the_daemon_config_only_when_set() {
        let s = find_scenario("tan2004-boundary").unwrap();
        let model = puma560();
        let defaults = scenario_params(s, &[] as &[&str]).unwrap();
        let sc = build("tan2004-boundary", &model, &defaults).unwrap();
        assert_eq!(controller_config(&sc, &defaults).unwrap(), "");
        let set = scenario_params(s, &["mu=0.06,0.08,0.03", "kv_q=40"]).unwrap();
        let sc = build("tan2004-boundary", &model, &set).unwrap();
        let text = controller_config(&sc, &set).unwrap();
        let table: toml::Table = toml::from_str(&text).unwrap();
        let controllers = &table["controllers"];
        let hybrid: Tan2004Params = controllers["hybrid"].clone().try_into().unwrap();
        assert_eq!(hybrid, sc.params);
        assert_eq!(hybrid.mu, [0.06, 0.08, 0.03]);
        let kv: Vec<f64> = controllers["joint"]["kv"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_float().unwrap())
            .collect();
        assert_eq!(kv, vec![40.0; 6]);
    }
}
