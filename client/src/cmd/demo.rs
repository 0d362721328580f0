//! `armctl demo`: the Tan, Xi & Wang (2004) boundary-singularity experiment, live.
//!
//! Starts `armd-plant` and `armd` (realtime mode, PUMA 560, the hybrid controller when the
//! daemon has it, else the joint controller) as child processes unless the instance already
//! runs, sends the boundary-singularity line of the `tan2004-boundary` scenario as a
//! task-space trajectory through the control protocol, shows progress, records to MCAP when
//! the daemon can, prints a summary (tracking error, singular-region switches, timing) and
//! writes a plot, then stops what it started (SIGTERM: the daemon holds, flushes, exits).
//!
//! Deviation from the paper's line (documented in docs/protocol.md): the paper drives the
//! reference to x = 0.9 m, beyond reach; the protocol rejects unreachable points by design, so
//! the demo's line stops just inside the workspace boundary (`--x-end`, default 0.808 m, the
//! stretched arm reaches 0.8115 m), arriving at rest with |γ_b| well inside Ω2.
//! `armctl scenario run tan2004-boundary` runs the paper's full line offline.
//!
//! Exit codes: 0 the trajectory succeeded; 1 error; 4 rejected; 5 it ended otherwise.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::{Duration, Instant};

use anyhow::{anyhow, bail, Context, Result};
use armd_core::model::{puma560, JVec, RobotModel, SerialChain};
use armd_core::scenario::{scenario, Scenario};
use armd_core::trajectory::{TaskWaypoint, Trajectory, Waypoints};
use armd_core::wire::{from_wire_name, Status, TrajectoryState};
use nalgebra::{Isometry3, Translation3};

use crate::client::Reply;
use crate::cmd::send::{progress_bar, EXIT_NOT_SUCCEEDED, EXIT_REJECTED};
use crate::live_run::{connect, running_status, start_plant_and_daemon, Children, LiveSetup};
use crate::plot::{plot_panels, Panel, Series};

#[derive(clap::Args, Debug)]
pub struct DemoArgs {
    /// Directory for the plot, the summary, the recordings and the child processes' logs.
    #[arg(long, default_value = "out/demo")]
    pub out: PathBuf,
    /// Controller to run (default: hybrid when the daemon has it, else joint).
    #[arg(long)]
    pub controller: Option<String>,
    /// End of the line along base x, m (the paper's 0.9 m is beyond reach; see the docs).
    #[arg(long, default_value_t = 0.808)]
    pub x_end: f64,
    /// Print the summary as JSON.
    #[arg(long)]
    pub json: bool,
}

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
    t: f64,
    q: JVec<6>,
    tracking_error: f64,
}

/// Region of the boundary condition under the hybrid controller's thresholds (with dwell).
fn region(gamma: f64, eps: f64, mu: f64, delta: f64, previous: u8) -> u8 {
    let g = gamma.abs();
    if g < mu || (previous == 2 && g < mu + delta) {
        2
    } else if g <= eps {
        1
    } else {
        0
    }
}

pub fn run(args: &DemoArgs, instance: &str) -> Result<ExitCode> {
    let model: SerialChain<6> = puma560();
    let sc = scenario("tan2004-boundary", &model).map_err(|e| anyhow!("{e}"))?;
    let points = boundary_waypoints(&sc, args.x_end)?;
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    let out = args.out.canonicalize().unwrap_or_else(|_| args.out.clone());

    let mut children = Children::default();
    let already = running_status(instance, Duration::from_millis(600)).is_some();
    let recordings = if already {
        println!("armd instance {instance:?} is running: using it");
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
                println!("recording: {message}");
                None
            }
        },
    };

    println!(
        "sending {} task-space points: the Tan 2004 Fig. 4 line x 0.700 -> {:.3} m toward the boundary singularity, controller {controller}",
        points.len(),
        args.x_end
    );
    let waypoints = Waypoints::Task(points.clone());
    let reply = client.submit(&waypoints)?;
    let id = match &reply {
        Reply::Accepted { id, .. } => *id,
        Reply::Rejected { message, .. } => {
            eprintln!("rejected ({}): {message}", reply.code_name().unwrap_or("?"));
            return Ok(ExitCode::from(EXIT_REJECTED));
        }
    };

    // Follow it in the status, keeping samples for the summary and the plot.
    let reference = reference_trajectory(&model, &points, &sc.q0)?;
    let duration = reference.duration();
    let mut samples = Vec::new();
    let mut last = None;
    let start = Instant::now();
    let state = loop {
        let s = client.status(Duration::from_secs(2))?;
        let p = s.trajectory;
        if p.id == id {
            samples.push(Sample {
                t: p.fraction * duration,
                q: JVec::<6>::from_fn(|j, _| s.q[j]),
                tracking_error: p.tracking_error,
            });
            progress_bar(p.fraction, p.tracking_error);
            let st = TrajectoryState::from_u8(p.state).unwrap_or(TrajectoryState::None);
            last = Some(s);
            if st != TrajectoryState::Executing {
                break st;
            }
        } else if p.id > id {
            break TrajectoryState::Preempted;
        }
        if start.elapsed() > Duration::from_secs_f64(duration + 30.0) {
            break TrajectoryState::None;
        }
    };
    eprintln!();
    // Let the hold settle a moment so the recording holds the end, then stop recording.
    std::thread::sleep(Duration::from_millis(300));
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
    if state == TrajectoryState::Aborted {
        summary["abort_reason"] = serde_json::Value::from(abort.name());
    }
    let plot = out.join("demo.png");
    draw(&plot, &model, &sc, &reference, &samples).context("writing the plot")?;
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
        println!("{line}");
    }
    Ok(if state == TrajectoryState::Succeeded {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(EXIT_NOT_SUCCEEDED)
    })
}

/// The trajectory the daemon builds from the same points (no approach: the demo starts the
/// plant at the scenario's initial pose), for the desired curve of the plot.
fn reference_trajectory(
    model: &SerialChain<6>,
    points: &[TaskWaypoint],
    q0: &JVec<6>,
) -> Result<Trajectory<6>> {
    let validator =
        armd_core::trajectory::Validator::new(model, *model.limits(), Default::default());
    validator
        .validate(0, &Waypoints::Task(points.to_vec()), q0)
        .map_err(|e| anyhow!("the demo trajectory does not validate: {e}"))
}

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
    let mut reg = 0u8;
    let mut switches = 0usize;
    let mut min_gamma = f64::INFINITY;
    let mut max_pos_err: f64 = 0.0;
    for s in samples {
        let g = model.singular_conditions(&s.q).values[0];
        min_gamma = min_gamma.min(g.abs());
        let r = region(g, p.eps[0], p.mu[0], p.delta[0], reg);
        if r != reg {
            switches += 1;
            reg = r;
        }
        let desired = desired_position(reference, s.t).translation.vector;
        max_pos_err = max_pos_err.max((model.fk(&s.q).translation.vector - desired).norm());
    }
    let final_q = JVec::<6>::from_fn(|j, _| last.q[j]);
    let goal = desired_position(reference, reference.duration())
        .translation
        .vector;
    let final_err = (model.fk(&final_q).translation.vector - goal).norm();
    let us = |ns: u32| ns as f64 / 1000.0;
    let t = &last.timing;
    serde_json::json!({
        "scenario": sc.name,
        "controller": controller,
        "active_controller": from_wire_name(&last.controller),
        "trajectory_state": state.name(),
        "samples": samples.len(),
        "max_position_error_m": max_pos_err,
        "final_position_error_m": final_err,
        "max_tracking_error": samples.iter().map(|s| s.tracking_error).fold(0.0, f64::max),
        "min_abs_gamma_b_m": min_gamma,
        "boundary_region_switches": switches,
        "timing": {
            "wake_latency_us": {"p50": us(t.wake_latency_ns.p50), "p99": us(t.wake_latency_ns.p99), "p999": us(t.wake_latency_ns.p999), "max": us(t.wake_latency_ns.max)},
            "compute_us": {"p50": us(t.compute_ns.p50), "p99": us(t.compute_ns.p99), "max": us(t.compute_ns.max)},
            "deadline_misses": t.deadline_misses,
            "missing_samples": t.missing_samples,
        },
        "rt_active": last.rt_active != 0,
        "recording": recording,
        "notes": "status sampled at ~50 Hz: errors and region switches are from those samples; the MCAP recording (if any) has every cycle",
    })
}

fn print_summary(s: &serde_json::Value) {
    println!(
        "summary ({} via {}):",
        s["scenario"].as_str().unwrap_or("?"),
        s["controller"].as_str().unwrap_or("?")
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
    println!(
        "  end-effector position error: max {:.2} mm, final {:.2} mm; closest |gamma_b| {:.4} m; boundary-region switches {}",
        1e3 * s["max_position_error_m"].as_f64().unwrap_or(f64::NAN),
        1e3 * s["final_position_error_m"].as_f64().unwrap_or(f64::NAN),
        s["min_abs_gamma_b_m"].as_f64().unwrap_or(f64::NAN),
        s["boundary_region_switches"]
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

fn draw(
    path: &Path,
    model: &SerialChain<6>,
    sc: &Scenario,
    reference: &Trajectory<6>,
    samples: &[Sample],
) -> Result<()> {
    if samples.is_empty() {
        bail!("no samples to plot");
    }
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
        .map(|s| model.singular_conditions(&s.q).values[0])
        .collect();
    let e: Vec<f64> = samples
        .iter()
        .map(|s| {
            1e3 * (model.fk(&s.q).translation.vector
                - desired_position(reference, s.t).translation.vector)
                .norm()
        })
        .collect();
    let p = &sc.params;
    let panels = [
        Panel::new("end-effector x", "m")
            .with(Series::solid("actual", x))
            .with(Series::dashed("desired", xd)),
        Panel::new("boundary condition gamma_b = d4 c3 + a3 s3", "m")
            .with(Series::solid("gamma_b", g))
            .threshold("-eps_b", -p.eps[0])
            .threshold("-mu_b", -p.mu[0]),
        Panel::new("position error", "mm").with(Series::solid("|x_d - x|", e)),
    ];
    plot_panels(
        path,
        "armctl demo: Tan 2004 boundary singularity (live)",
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
    fn the_demo_line_validates_and_reaches_into_the_boundary_region() {
        let model = puma560();
        let sc = scenario("tan2004-boundary", &model).unwrap();
        let points = boundary_waypoints(&sc, 0.808).unwrap();
        let traj = reference_trajectory(&model, &points, &sc.q0).expect("validates");
        let end = traj.sample_joint(traj.duration()).q;
        let gamma = model.singular_conditions(&end).values[0];
        assert!(
            gamma.abs() < sc.params.mu[0],
            "ends at gamma_b = {gamma} (Omega_2 needs < {})",
            sc.params.mu[0]
        );
        // The paper's unreachable end point is rejected, by design.
        let beyond = boundary_waypoints(&sc, 0.9).unwrap();
        let e = reference_trajectory(&model, &beyond, &sc.q0).unwrap_err();
        assert!(e.to_string().contains("pose unreachable"), "{e}");
    }
}
