//! `armctl demo`: the Tan, Xi & Wang (2004) boundary-singularity experiment, live.
//!
//! Starts `armd-plant` and `armd` (realtime mode, PUMA 560, the hybrid controller when the
//! daemon has it, else the joint controller) as child processes unless the instance already
//! runs, sends the boundary-singularity line of the `tan2004-boundary` scenario as a
//! task-space trajectory through the control protocol, shows progress, records to MCAP when
//! the daemon can, prints a summary (tracking error, singular-region switches, timing) and
//! writes a plot, then stops what it started (SIGTERM: the daemon holds, flushes, exits).
//!
//! The paper's full line (x 0.7 -> 0.9 m in its frame, mapped as docs/tan2004.md says) is
//! sent with `reach = "boundary"`: from x = 0.8115 m on it is beyond the stretched arm, the
//! daemon accepts it, checks the limits on the reachable projection (the stretched arm
//! pointing at the line) and applies its default goal tolerance to that projection. The
//! hybrid controller reaches |γ_b| < μ_b, switches to joint level once and stays stretched;
//! the summary reports the closest and final |γ_b|, when μ_b was crossed, the residual to the
//! unreachable goal and its geometric minimum, and the largest torques against the limits.
//! After the trajectory ends the demo keeps watching for `--hold-after` seconds (it stays).
//!
//! Exit codes (crate::exit_code): 0 the trajectory succeeded; 1 error; 4 rejected; 5 it ended
//! otherwise; 7 no daemon answering. Progress on stderr (a bar only on a terminal); with
//! `--json` stdout holds only the summary object.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::{Duration, Instant};

use anyhow::{anyhow, bail, Context, Result};
use armd_core::control::tan2004::{Switching, Tan2004Params};
use armd_core::control::{ControlMode, Region};
use armd_core::model::{puma560, JVec, RobotModel, SerialChain};
use armd_core::scenario::tan2004::boundary_geometric_minimum;
use armd_core::scenario::{scenario, Scenario};
use armd_core::trajectory::{ReachPolicy, TaskWaypoint, Trajectory, Waypoints};
use armd_core::wire::{from_wire_name, Status, TrajectoryState};
use nalgebra::{Isometry3, Translation3};

use crate::cli_error::CliError;
use crate::client::Reply;
use crate::cmd::send::ReachArg;
use crate::live_run::{connect, running_status, start_plant_and_daemon, Children, LiveSetup};
use crate::plot::{plot_panels, Panel, Series};
use crate::progress::Progress;

#[derive(clap::Args, Debug)]
pub struct DemoArgs {
    /// Directory for the plot, the summary, the recordings and the child processes' logs.
    #[arg(long, default_value = "out/demo")]
    pub out: PathBuf,
    /// Controller to run (default: hybrid when the daemon has it, else joint).
    #[arg(long)]
    pub controller: Option<String>,
    /// End of the line along base x, m (the paper's 0.9 m; beyond 0.8115 m it is out of reach).
    #[arg(long, default_value_t = PAPER_X_END)]
    pub x_end: f64,
    /// Reach policy of the line: `boundary` (the paper's experiment) or `strict` (then an
    /// x_end beyond reach is rejected).
    #[arg(long, value_enum, default_value = "boundary")]
    pub reach: ReachArg,
    /// Seconds to keep watching after the trajectory ended (the arm stays stretched).
    #[arg(long, default_value_t = 2.0)]
    pub hold_after: f64,
    /// Print the summary as JSON.
    #[arg(long)]
    pub json: bool,
}

/// The paper's end of the line along x, m (Tan, Xi & Wang 2004, Fig. 4).
pub const PAPER_X_END: f64 = 0.9;

/// The scenario's line (`Segment::Line`, quintic timing from `t0` to `t1`), ending at `x_end`,
/// as task waypoints every 10 ms from t = 0.
pub fn boundary_waypoints(sc: &Scenario, x_end: f64) -> Result<Vec<TaskWaypoint>> {
    let Some(armd_core::scenario::Segment::Line { start, end, t0, t1 }) =
        sc.path.segments().first().copied()
    else {
        bail!("scenario {} does not start with a line", sc.name);
    };
    let mut end = end;
    end.translation.vector.x = x_end;
    let d = end.translation.vector - start.translation.vector;
    let r = start.rotation;
    let n = (t1 / 0.01).round() as usize;
    Ok((0..=n)
        .map(|i| {
            let t = t1 * i as f64 / n as f64;
            let (s, _, _) = armd_core::scenario::quintic(t, t0, t1);
            let p = start.translation.vector + d * s;
            TaskWaypoint::new(t, [p.x, p.y, p.z], [r.w, r.i, r.j, r.k])
        })
        .collect())
}

/// One status sample kept for the summary and the plot.
struct Sample {
    /// Daemon time since the first status of the trajectory, s.
    t: f64,
    q: JVec<6>,
    /// Commanded torques, N m.
    tau: [f64; 6],
    tracking_error: f64,
}

/// The hybrid automaton's location and law for each sample, from the measured q with the
/// controller's own switching functions (`Switching`, the paper's thresholds and dwell): the
/// status carries no controller diagnostics (the MCAP recording does, every cycle).
fn automaton(model: &SerialChain<6>, samples: &[Sample]) -> Vec<(Region, ControlMode)> {
    let mut switching = Switching::new(&Tan2004Params::default());
    samples
        .iter()
        .map(|s| {
            let d = switching.update(&model.singular_conditions(&s.q).values);
            (d.region, d.mode())
        })
        .collect()
}

pub fn run(args: &DemoArgs, instance: &str) -> Result<ExitCode> {
    let model: SerialChain<6> = puma560();
    let sc = scenario("tan2004-boundary", &model).map_err(|e| anyhow!("{e}"))?;
    let reach = ReachPolicy::from(args.reach);
    if !(args.hold_after.is_finite() && (0.0..=600.0).contains(&args.hold_after)) {
        bail!(
            "--hold-after must be in [0, 600] s, got {}",
            args.hold_after
        );
    }
    let points = boundary_waypoints(&sc, args.x_end)?;
    // The same validation the daemon runs (it rejects what this rejects), for the plot's
    // desired curve and the reachable projection of the goal.
    let reference = reference_trajectory(&model, &points, &sc.q0, reach)?;
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    let out = args.out.canonicalize().unwrap_or_else(|_| args.out.clone());

    // Under --json stdout holds only the summary object; the running commentary goes to stderr.
    let say = |line: &str| {
        if args.json {
            eprintln!("{line}");
        } else {
            println!("{line}");
        }
    };
    let mut children = Children::default();
    let already = running_status(instance, Duration::from_millis(600)).is_some();
    let recordings = if already {
        say(&format!("armd instance {instance:?} is running: using it"));
        out.join("recordings")
    } else {
        start_plant_and_daemon(
            &mut children,
            &LiveSetup {
                instance,
                robot: "puma560",
                mode: "realtime",
                q0: sc.q0.as_slice(),
                out: &out,
                controller: None,
                config_name: "armd-demo.toml",
                extra_config: "",
                plant_config: "",
                executor_config: "",
            },
        )?
    };

    let client = connect(instance)?;
    let config = client.config()?;
    let available: Vec<String> = config["controllers"]
        .as_array()
        .map(|a| {
            a.iter()
                .filter_map(|v| v.as_str().map(String::from))
                .collect()
        })
        .unwrap_or_default();
    let controller = match &args.controller {
        Some(c) => c.clone(),
        None if available.iter().any(|c| c == "hybrid") => "hybrid".into(),
        None => "joint".into(),
    };
    if let Reply::Rejected { message, .. } = client.switch_controller(&controller)? {
        bail!("switching to {controller}: {message}");
    }
    let recording = match client.start_recording(Some(&recordings.display().to_string()))? {
        Reply::Accepted { message, .. } => Some((message, true)),
        Reply::Rejected { message, .. } => match message.split_once("already recording to ") {
            // The daemon records already (started with --record): that file has the run.
            Some((_, file)) => Some((file.to_string(), false)),
            None => {
                say(&format!("recording: {message}"));
                None
            }
        },
    };

    say(&format!(
        "sending {} task-space points (reach = {}): the Tan 2004 Fig. 4 line x 0.700 -> {:.3} m into the boundary singularity, controller {controller}",
        points.len(),
        reach.name(),
        args.x_end
    ));
    let waypoints = Waypoints::Task(points.clone());
    let reply = client.submit_with_reach(&waypoints, reach)?;
    let id = match &reply {
        Reply::Accepted { id, message, .. } => {
            say(&format!("accepted: {message}"));
            *id
        }
        Reply::Rejected { message, .. } => {
            return Err(CliError::rejected(
                reply.code_name().unwrap_or("unknown"),
                message,
                reply.to_json(),
            )
            .into());
        }
    };

    // Follow it in the status, keeping samples for the summary and the plot; after it ended,
    // keep watching for --hold-after seconds (the arm must stay where it is).
    let duration = reference.duration();
    let mut samples = Vec::new();
    let mut last = None;
    let mut t0_ns = None;
    let mut ended: Option<(TrajectoryState, Instant)> = None;
    let start = Instant::now();
    let mut progress = Progress::on_stderr();
    let state = loop {
        let s = client.status(Duration::from_secs(2))?;
        let p = s.trajectory;
        if p.id == id {
            let t0 = *t0_ns.get_or_insert(s.t_ns);
            samples.push(Sample {
                t: s.t_ns.saturating_sub(t0) as f64 * 1e-9,
                q: JVec::<6>::from_fn(|j, _| s.q[j]),
                tau: std::array::from_fn(|j| s.tau[j]),
                tracking_error: p.tracking_error,
            });
            let st = TrajectoryState::from_u8(p.state).unwrap_or(TrajectoryState::None);
            if ended.is_none() {
                progress.trajectory(p.fraction, p.tracking_error);
                last = Some(s);
                if st != TrajectoryState::Executing {
                    ended = Some((st, Instant::now()));
                }
            }
        } else if p.id > id {
            break ended.map_or(TrajectoryState::Preempted, |(st, _)| st);
        }
        if let Some((st, at)) = ended {
            if st != TrajectoryState::Succeeded || at.elapsed().as_secs_f64() >= args.hold_after {
                break st;
            }
        }
        if start.elapsed() > Duration::from_secs_f64(duration + args.hold_after + 30.0) {
            break ended.map_or(TrajectoryState::None, |(st, _)| st);
        }
    };
    progress.finish();
    // Stop only a recording the demo started itself; one from --record ends with the daemon.
    let recorded = match recording {
        Some((file, true)) => match client.stop_recording()? {
            Reply::Accepted { message, .. } => Some(message),
            Reply::Rejected { .. } => Some(file),
        },
        Some((file, false)) => Some(file),
        None => None,
    };
    let last = last.ok_or_else(|| anyhow!("no status of trajectory {id} was seen"))?;

    let abort = armd_core::trajectory::AbortReason::from_u8(last.trajectory.abort_reason);
    let mut summary = summarize(
        &model,
        &sc,
        &reference,
        &samples,
        &last,
        &controller,
        state,
        recorded.as_deref(),
    );
    summary["reach"] = serde_json::Value::from(reach.name());
    summary["x_end_m"] = serde_json::Value::from(args.x_end);
    if state == TrajectoryState::Aborted {
        summary["abort_reason"] = serde_json::Value::from(abort.name());
    }
    let plot = out.join("demo.png");
    draw(&plot, &model, &reference, &samples).context("writing the plot")?;
    std::fs::write(
        out.join("summary.json"),
        serde_json::to_string_pretty(&summary)?,
    )?;
    if args.json {
        println!("{summary}");
    } else {
        print_summary(&summary);
        println!("plot: {}", plot.display());
    }
    for line in children.stop() {
        say(&line);
    }
    if state != TrajectoryState::Succeeded {
        return Err(CliError::not_succeeded(format!(
            "the demo's trajectory {id} ended {}",
            state.name()
        ))
        .into());
    }
    Ok(ExitCode::SUCCESS)
}

/// The trajectory the daemon builds from the same points (no approach: the demo starts the
/// plant at the scenario's initial pose): the commanded line and its reachable projection.
fn reference_trajectory(
    model: &SerialChain<6>,
    points: &[TaskWaypoint],
    q0: &JVec<6>,
    reach: ReachPolicy,
) -> Result<Trajectory<6>> {
    let validator =
        armd_core::trajectory::Validator::new(model, *model.limits(), Default::default());
    validator
        .validate_with_reach(0, &Waypoints::Task(points.to_vec()), q0, reach)
        .map_err(|e| anyhow!("the demo trajectory does not validate: {e}"))
}

/// The commanded pose `t` s after the start (the last one after the end).
fn desired_position(reference: &Trajectory<6>, t: f64) -> Isometry3<f64> {
    match reference.sample(t) {
        armd_core::control::Reference::Task(r) => r.pose,
        armd_core::control::Reference::Joint(_) => {
            Isometry3::from_parts(Translation3::identity(), Default::default())
        }
    }
}

#[allow(clippy::too_many_arguments)]
fn summarize(
    model: &SerialChain<6>,
    sc: &Scenario,
    reference: &Trajectory<6>,
    samples: &[Sample],
    last: &Status,
    controller: &str,
    state: TrajectoryState,
    recording: Option<&str>,
) -> serde_json::Value {
    let p = &sc.params;
    let modes = automaton(model, samples);
    let mut switches_in = 0usize;
    let mut switches_out = 0usize;
    for w in modes.windows(2) {
        match (w[0].1, w[1].1) {
            (a, ControlMode::Joint) if a != ControlMode::Joint => switches_in += 1,
            (ControlMode::Joint, b) if b != ControlMode::Joint => switches_out += 1,
            _ => {}
        }
    }
    let gamma = |s: &Sample| model.singular_conditions(&s.q).values[0].abs();
    let min_gamma = samples.iter().map(gamma).fold(f64::INFINITY, f64::min);
    let final_gamma = samples.last().map_or(f64::NAN, gamma);
    let reached_at = samples.iter().find(|s| gamma(s) < p.mu[0]).map(|s| s.t);
    let mut max_tau = [0.0f64; 6];
    for s in samples {
        for j in 0..6 {
            max_tau[j] = max_tau[j].max(s.tau[j].abs());
        }
    }
    let limits = model.limits().tau_max;
    let within = (0..6).all(|j| max_tau[j] < limits[j]);
    let final_q = samples
        .last()
        .map_or_else(|| JVec::<6>::from_fn(|j, _| last.q[j]), |s| s.q);
    let at = model.fk(&final_q).translation.vector;
    let goal = desired_position(reference, reference.duration())
        .translation
        .vector;
    let projection = model.fk(&reference.goal_joint()).translation.vector;
    let us = |ns: u32| ns as f64 / 1000.0;
    let t = &last.timing;
    serde_json::json!({
        "scenario": sc.name,
        "controller": controller,
        "active_controller": from_wire_name(&last.controller),
        "trajectory_state": state.name(),
        "samples": samples.len(),
        "duration_watched_s": samples.last().map_or(0.0, |s| s.t),
        "min_abs_gamma_b_m": min_gamma,
        "final_abs_gamma_b_m": final_gamma,
        "mu_b_m": p.mu[0],
        "singularity_reached_s": reached_at,
        "joint_level_switches": switches_in,
        "switches_back_to_task_level": switches_out,
        "goal_x_m": goal.x,
        "goal_beyond_reach_m": reference.boundary_reach().map(|b| b.goal_distance_m),
        "first_unreachable_point": reference.boundary_reach().map(|b| b.first_unreachable),
        "final_residual_to_goal_m": (goal - at).norm(),
        "geometric_minimum_residual_m": boundary_geometric_minimum(model, &goal).max(0.0),
        "final_error_to_reachable_goal_m": (projection - at).norm(),
        "max_tracking_error": samples.iter().map(|s| s.tracking_error).fold(0.0, f64::max),
        "max_abs_torque_nm": max_tau,
        "torque_limits_nm": limits.as_slice(),
        "torques_within_limits": within,
        "timing": {
            "wake_latency_us": {"p50": us(t.wake_latency_ns.p50), "p99": us(t.wake_latency_ns.p99), "p999": us(t.wake_latency_ns.p999), "max": us(t.wake_latency_ns.max)},
            "compute_us": {"p50": us(t.compute_ns.p50), "p99": us(t.compute_ns.p99), "max": us(t.compute_ns.max)},
            "deadline_misses": t.deadline_misses,
            "missing_samples": t.missing_samples,
        },
        "rt_active": last.rt_active != 0,
        "recording": recording,
        "notes": "status sampled at ~50 Hz: gamma_b, region switches and torques are from those samples (region/mode from the measured q with the controller's switching functions); the MCAP recording (if any) has every cycle",
    })
}

fn print_summary(s: &serde_json::Value) {
    let f = |k: &str| s[k].as_f64().unwrap_or(f64::NAN);
    println!(
        "summary ({} via {}, reach = {}):",
        s["scenario"].as_str().unwrap_or("?"),
        s["controller"].as_str().unwrap_or("?"),
        s["reach"].as_str().unwrap_or("?")
    );
    match s["abort_reason"].as_str() {
        Some(r) => println!(
            "  trajectory: {} ({r})",
            s["trajectory_state"].as_str().unwrap_or("?")
        ),
        None => println!(
            "  trajectory: {}",
            s["trajectory_state"].as_str().unwrap_or("?")
        ),
    }
    let reached = match s["singularity_reached_s"].as_f64() {
        Some(t) => format!("below mu_b = {} m from t = {t:.2} s", f("mu_b_m")),
        None => format!("never below mu_b = {} m", f("mu_b_m")),
    };
    println!(
        "  boundary singularity: closest |gamma_b| {:.4} m, final {:.4} m, {reached}; joint level entered {} time(s), left {} time(s)",
        f("min_abs_gamma_b_m"),
        f("final_abs_gamma_b_m"),
        s["joint_level_switches"],
        s["switches_back_to_task_level"]
    );
    match s["goal_beyond_reach_m"].as_f64() {
        Some(outside) => println!(
            "  goal x = {:.3} m is {:.1} mm beyond reach (from point {}): final residual to it {:.1} mm, geometric minimum {:.1} mm; {:.2} mm from its reachable projection",
            f("goal_x_m"),
            1e3 * outside,
            s["first_unreachable_point"],
            1e3 * f("final_residual_to_goal_m"),
            1e3 * f("geometric_minimum_residual_m"),
            1e3 * f("final_error_to_reachable_goal_m")
        ),
        None => println!(
            "  goal x = {:.3} m is reachable: final error {:.2} mm",
            f("goal_x_m"),
            1e3 * f("final_residual_to_goal_m")
        ),
    }
    let list = |k: &str| {
        s[k].as_array()
            .map(|a| {
                a.iter()
                    .map(|v| format!("{:.1}", v.as_f64().unwrap_or(f64::NAN)))
                    .collect::<Vec<_>>()
                    .join("/")
            })
            .unwrap_or_default()
    };
    println!(
        "  torques: max |tau| {} N m, limits {} N m: {}",
        list("max_abs_torque_nm"),
        list("torque_limits_nm"),
        if s["torques_within_limits"].as_bool() == Some(true) {
            "inside"
        } else {
            "LIMIT REACHED"
        }
    );
    let t = &s["timing"];
    println!(
        "  timing: wake latency p50 {} us, p99 {} us, max {} us; compute p50 {} us; deadline misses {}; missing samples {}; rt {}",
        t["wake_latency_us"]["p50"], t["wake_latency_us"]["p99"], t["wake_latency_us"]["max"], t["compute_us"]["p50"],
        t["deadline_misses"], t["missing_samples"], s["rt_active"]
    );
    match s["recording"].as_str() {
        Some(r) => println!("  recording: {r}"),
        None => println!("  recording: none"),
    }
}

/// The four panels of the paper's Fig. 4: position along the line, |γ_b| with its
/// thresholds, region and law, torques.
fn draw(
    path: &Path,
    model: &SerialChain<6>,
    reference: &Trajectory<6>,
    samples: &[Sample],
) -> Result<()> {
    if samples.is_empty() {
        bail!("no samples to plot");
    }
    let p = Tan2004Params::default();
    let t: Vec<f64> = samples.iter().map(|s| s.t).collect();
    let x: Vec<f64> = samples
        .iter()
        .map(|s| model.fk(&s.q).translation.vector.x)
        .collect();
    let xd: Vec<f64> = samples
        .iter()
        .map(|s| desired_position(reference, s.t).translation.vector.x)
        .collect();
    let g: Vec<f64> = samples
        .iter()
        .map(|s| model.singular_conditions(&s.q).values[0].abs())
        .collect();
    let modes = automaton(model, samples);
    let region: Vec<f64> = modes
        .iter()
        .map(|(r, _)| match r {
            Region::Omega2 => 2.0,
            Region::Omega1 => 1.0,
            _ => 0.0,
        })
        .collect();
    let law: Vec<f64> = modes
        .iter()
        .map(|(_, m)| match m {
            ControlMode::Joint => 2.0,
            ControlMode::DampedLeastSquares => 1.0,
            _ => 0.0,
        })
        .collect();
    let stretch_x = model.fk(&reference.goal_joint()).translation.vector.x;
    let mut torques = Panel::new("commanded torques", "N m");
    for j in 0..6 {
        torques = torques.with(Series::solid(
            format!("tau{}", j + 1),
            samples.iter().map(|s| s.tau[j]).collect(),
        ));
    }
    let panels = [
        Panel::new("end-effector x along the line", "m")
            .with(Series::solid("actual", x))
            .with(Series::dashed("commanded", xd))
            .threshold("stretched arm", stretch_x),
        Panel::new("|gamma_b| = |d4 c3 + a3 s3|", "m")
            .with(Series::solid("|gamma_b|", g))
            .threshold("eps_b", p.eps[0])
            .threshold("mu_b + delta_b", p.mu[0] + p.delta[0])
            .threshold("mu_b", p.mu[0]),
        Panel::new("region (0 Omega0, 1 Omega1, 2 Omega2) and law", "")
            .with(Series::solid("region", region))
            .with(Series::dashed("law (0 task, 1 DLS, 2 joint)", law))
            .range(-0.2, 2.2),
        torques,
    ];
    plot_panels(
        path,
        "armctl demo: Tan 2004 Fig. 4, boundary singularity (live)",
        &t,
        &panels,
        1000,
        260,
    )?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_papers_full_line_validates_with_reach_boundary_and_ends_stretched() {
        let model = puma560();
        let sc = scenario("tan2004-boundary", &model).unwrap();
        let points = boundary_waypoints(&sc, PAPER_X_END).unwrap();
        let traj = reference_trajectory(&model, &points, &sc.q0, ReachPolicy::Boundary)
            .expect("validates under reach = boundary");
        let b = *traj.boundary_reach().expect("points beyond the workspace");
        // The stretched arm reaches x = 0.8115 m on this line: the points beyond are after
        // that, and the goal's distance outside is the geometric minimum (0.083 m).
        let first = points[b.first_unreachable].position[0];
        assert!(
            first > 0.80 && first < 0.82,
            "first unreachable at x = {first}"
        );
        assert_eq!(b.unreachable_points, points.len() - b.first_unreachable);
        let goal = nalgebra::Vector3::from(points.last().unwrap().position);
        let best = boundary_geometric_minimum(&model, &goal);
        assert!((best - 0.083).abs() < 0.002, "geometric minimum {best}");
        assert!(
            (b.goal_distance_m - best).abs() < 0.005,
            "goal {} m outside, geometric minimum {best}",
            b.goal_distance_m
        );
        // The projection of the goal is the stretched arm: |gamma_b| far inside Omega2.
        let end = traj.goal_joint();
        let gamma = model.singular_conditions(&end).values[0];
        assert!(gamma.abs() < 0.01, "projection ends at gamma_b = {gamma}");
        // Strict (the default) rejects the same line at the first unreachable point.
        let e = reference_trajectory(&model, &points, &sc.q0, ReachPolicy::Strict).unwrap_err();
        assert!(
            e.to_string()
                .contains(&format!("point {}: pose unreachable", b.first_unreachable)),
            "{e}"
        );
    }
}
