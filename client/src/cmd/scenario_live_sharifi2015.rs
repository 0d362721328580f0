//! The live plan of the Sharifi 2015 scenarios (`armctl scenario run sharifi2015-rest |
//! sharifi2015-exercise | sharifi2015-noise --live`): the same setup as offline
//! (`armd_core::scenario::sharifi2015::scenario_setup`), run through `armd-plant` and `armd`.
//!
//! - Plant (`armd-plant --config`): the patient wrench as `[environment] wrench` (constant, from
//!   the plant's first step, as offline from t = 0) and, for `noise`, the force sensor's
//!   uniform bounded noise (`[faults] noise_force`, per force component, `noise_seed` = the
//!   scenario's `seed`; another generator than offline's, the same bound).
//! - Daemon: realtime, `--controller sharifi2015` from its first cycle (the rest posture is
//!   where the plant starts: the hold reference), `[controllers.sharifi2015]` from the
//!   scenario's parameters, recording to MCAP.
//! - The exercise's executor accepts a goal within 0.15 rad / 0.1 m ([`EXERCISE_EXECUTOR`]):
//!   the arm rests deflected from the path's end by the impedance, on purpose.
//! - What is sent: nothing for `rest` and `noise` (the controller rests at q0); for `exercise`
//!   the `tan2004-interior-wrist` path as joint trajectories, one per segment, as that
//!   scenario's live run sends it. The rest trajectory is then the joint path itself (a joint
//!   reference passes through `RestTrajectory`), not Tan's automaton on the task path as
//!   offline: the regions are the path's, evaluated for the diagnostics only.
//! - Metrics: the offline runner's (`report_of_run`) on a run rebuilt from the recorded
//!   cycles: `w` (7) from the measured state, the recorded reference and the configured
//!   (true) patient wrench, `q̈` from consecutive fresh samples; `max_abs_z_bar` is the
//!   recorded ‖z̄‖ (only the norm is recorded: an upper bound of max |z̄_i|); `replans` is not
//!   recorded and stays 0 (a joint reference, the only kind sent, never replans).
//!
//! The window is `duration` s from the first recorded cycle (rest, noise) or from the first
//! cycle of the first trajectory (exercise).

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::{Duration, Instant};

use anyhow::{anyhow, bail, Context, Result};
use armd_core::control::registry::per_joint;
use armd_core::control::sharifi2015::SHARIFI2015_DIAGNOSTICS;
use armd_core::model::{puma560, spectral_norm, JVec, RobotModel, SerialChain};
use armd_core::record::CycleRecord;
use armd_core::scenario::sharifi2015::{report_of_run, scenario_setup};
use armd_core::scenario::sharifi2015_run::{Sharifi2015Run, Sharifi2015Setup};
use armd_core::scenario::{scenario, ParamSet};
use armd_core::trajectory::AbortReason;
use armd_core::wire::TrajectoryState;
use nalgebra::Vector6;

use crate::client::{ArmClient, Reply};
use crate::cmd::scenario::ScenarioRunArgs;
use crate::cmd::scenario_live::{finish_live_report, follow, live_pieces, newest_mcap};
use crate::live_run::{connect, running_status, start_plant_and_daemon, Children, LiveSetup};
use crate::recording::load_recording;

/// The scenarios with this live plan.
const LIVE: [&str; 3] = [
    "sharifi2015-rest",
    "sharifi2015-exercise",
    "sharifi2015-noise",
];

/// The exercise's executor tolerances: the impedance law yields to the patient's push by
/// design (0.04-0.08 rad on joints 2 and 3 under 20 N, `predicted_deflection_rad`), which the
/// default goal tolerance (0.02 rad) would call a missed goal; 0.15 rad and 0.1 m keep the
/// check for a run that really went astray.
const EXERCISE_EXECUTOR: &str = "[executor]\ngoal_tolerance = 0.15\ngoal_tolerance_m = 0.1\n";

pub fn has_live_plan(name: &str) -> bool {
    LIVE.contains(&name)
}

fn list(v: &[f64]) -> String {
    v.iter()
        .map(|x| format!("{x:?}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The plant's configuration: the patient wrench and the force sensor's noise.
pub fn plant_config(s: &Sharifi2015Setup) -> String {
    format!(
        "[environment]\nwrench = [{}]\n\n[faults]\nnoise_force = {:?}\nnoise_seed = {}\n",
        list(s.wrench.as_slice()),
        s.noise,
        s.seed
    )
}

/// The daemon's `[controllers.sharifi2015]` (appended to the live run's config).
pub fn controller_config(s: &Sharifi2015Setup) -> Result<String> {
    let table = toml::to_string(&s.params).context("writing [controllers.sharifi2015]")?;
    Ok(format!("\n[controllers.sharifi2015]\n{table}"))
}

pub fn run(
    args: &ScenarioRunArgs,
    name: &'static str,
    params: &ParamSet,
    instance: &str,
) -> Result<ExitCode> {
    if let Some(c) = args.controller.as_deref().filter(|c| *c != "sharifi2015") {
        bail!("scenario {name} runs controller sharifi2015 only, not {c}");
    }
    let model: SerialChain<6> = puma560();
    let setup = scenario_setup(name, params)?;
    let duration = setup.duration;
    let pieces = match &setup.path {
        None => Vec::new(),
        Some(_) => {
            let sc = scenario("tan2004-interior-wrist", &model)?;
            // Joint lines only: the line end is not used.
            live_pieces(&sc, &model, crate::cmd::demo::PAPER_X_END)?.0
        }
    };
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from(format!("out/scenario-live/{name}-sharifi2015")));
    std::fs::create_dir_all(&out).with_context(|| format!("creating {}", out.display()))?;
    let out = out.canonicalize().unwrap_or(out);
    if running_status(instance, Duration::from_millis(600)).is_some() {
        bail!(
            "armd instance {instance:?} is already running: scenario run --live starts its own \
             plant and daemon; pick another --instance or stop that one"
        );
    }
    let plant_toml = plant_config(&setup);
    let controllers_toml = controller_config(&setup)?;
    let mut children = Children::default();
    let recordings = start_plant_and_daemon(
        &mut children,
        &LiveSetup {
            instance,
            robot: "puma560",
            mode: "realtime",
            q0: setup.q0.as_slice(),
            out: &out,
            controller: Some("sharifi2015"),
            config_name: "armd-scenario.toml",
            extra_config: &controllers_toml,
            executor_config: if pieces.is_empty() {
                ""
            } else {
                EXERCISE_EXECUTOR
            },
            plant_config: &plant_toml,
        },
    )?;
    let client = connect(instance)?;
    let sent = send_pieces(&client, name, &pieces, duration)?;
    let (first_id, abort_reason) = (sent.first_id, sent.abort_reason);
    // Keep the daemon running until the window has passed in loop time (rest: from the first
    // cycle; exercise: from the first trajectory's start).
    let window_end = sent.first_start_s + duration + 0.3;
    let start = Instant::now();
    while abort_reason.is_none() && loop_time(&client)? < window_end {
        if start.elapsed().as_secs_f64() > duration + 30.0 {
            bail!("the daemon's loop time did not reach {window_end:.1} s within the run's length + 30 s");
        }
        std::thread::sleep(Duration::from_millis(50));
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
    let records = &loaded.cycles;
    let from = match first_id {
        None => 0,
        Some(id) => records
            .iter()
            .position(|r| r.trajectory_id == id)
            .ok_or_else(|| {
                anyhow!(
                    "recording {} has no cycle of trajectory {id}",
                    file.display()
                )
            })?,
    };
    let period = 1e-3;
    let cycles = (duration / period).round() as usize;
    let window = &records[from..records.len().min(from + cycles)];
    if window.is_empty() {
        bail!("recording {} has no cycle", file.display());
    }
    let mut run = run_from_records(&model, &setup, window, period)?;
    run.abort_reason = abort_reason.or_else(|| window_fault(window, cycles, period));
    let report = report_of_run(name, duration, &run);
    finish_live_report(&out, &report, args.json, &file)
}

/// The daemon's loop time, s (since its first cycle with the plant).
pub(crate) fn loop_time(client: &ArmClient) -> Result<f64> {
    Ok(client.status(Duration::from_secs(2))?.t_ns as f64 * 1e-9)
}

/// What sending the pieces did.
struct Sent {
    /// The first trajectory's id (None: nothing sent).
    first_id: Option<u64>,
    /// The daemon's loop time when it was accepted, s (0 when nothing was sent).
    first_start_s: f64,
    /// Why the run was cut short, if it was.
    abort_reason: Option<String>,
}

/// Send the exercise's pieces in turn, each at its start time after the previous one
/// succeeded.
fn send_pieces(
    client: &ArmClient,
    name: &str,
    pieces: &[crate::cmd::scenario_live::LivePiece],
    duration: f64,
) -> Result<Sent> {
    let mut started: Option<Instant> = None;
    let mut sent = Sent {
        first_id: None,
        first_start_s: 0.0,
        abort_reason: None,
    };
    for (k, piece) in pieces.iter().enumerate() {
        if let Some(t0) = started {
            let wait = piece.start_s - t0.elapsed().as_secs_f64();
            if wait > 0.0 {
                std::thread::sleep(Duration::from_secs_f64(wait));
            }
        }
        eprintln!(
            "sending trajectory {}/{} of {name}: {} joint-space waypoints, controller sharifi2015",
            k + 1,
            pieces.len(),
            piece.waypoints.len()
        );
        let reply = client.submit(&piece.waypoints)?;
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
            sent.first_id = Some(id);
            sent.first_start_s = loop_time(client)?;
        }
        let (state, last) = follow(client, id, duration + 30.0)?;
        let reason = match state {
            TrajectoryState::Succeeded => None,
            TrajectoryState::Aborted => Some(format!(
                "trajectory {id} aborted by the daemon: {}",
                last.map(|s| AbortReason::from_u8(s.trajectory.abort_reason).name())
                    .unwrap_or("?")
            )),
            TrajectoryState::None => Some(format!("trajectory {id} did not finish in time")),
            other => Some(format!("trajectory {id} ended {}", other.name())),
        };
        if reason.is_some() {
            sent.abort_reason = reason;
            return Ok(sent);
        }
    }
    Ok(sent)
}

/// Why the recorded window does not count as a completed run: it is shorter than asked
/// for, or the daemon held in a fault hold in it.
pub(crate) fn window_fault(window: &[CycleRecord], cycles: usize, period: f64) -> Option<String> {
    if let Some(r) = window
        .iter()
        .find(|r| r.flags & CycleRecord::FLAG_FAULT_HOLD != 0)
    {
        return Some(format!("fault hold at cycle {} of the recording", r.cycle));
    }
    (window.len() < cycles).then(|| {
        format!(
            "the recording ends after {:.3} s of the {:.3} s window",
            window.len() as f64 * period,
            cycles as f64 * period
        )
    })
}

/// The offline runner's series rebuilt from recorded cycles (see the module docs).
pub fn run_from_records(
    model: &SerialChain<6>,
    setup: &Sharifi2015Setup,
    records: &[CycleRecord],
    period: f64,
) -> Result<Sharifi2015Run> {
    let p = &setup.params;
    let joint = |key: &str, v: &[f64]| -> Result<JVec<6>> {
        Ok(JVec::<6>::from_column_slice(&per_joint(key, v, 6)?))
    };
    let (md, cd, gd) = (
        joint("md", &p.md)?,
        joint("cd", &p.cd)?,
        joint("gd", &p.gd)?,
    );
    let w_patient: Vector6<f64> = setup.wrench;
    let slot = |name: &str| {
        SHARIFI2015_DIAGNOSTICS
            .iter()
            .position(|n| *n == name)
            .ok_or_else(|| anyhow!("sharifi2015 has no diagnostic slot {name}"))
    };
    let z_bar_slot = slot("z_bar_norm_rad_s")?;
    let c0 = records[0].cycle;
    let n = records.len();
    let mut run = Sharifi2015Run::default();
    let mut qdd_d = Vec::with_capacity(n);
    let mut diagnostics = records[0].diagnostics;
    for r in records {
        let (q, qd) = r.measured::<6>();
        let reference = r
            .reference::<6>()
            .map_err(|e| anyhow!("cycle {}: {e}", r.cycle))?;
        let armd_core::control::Reference::Joint(rest) = reference else {
            bail!(
                "cycle {}: a task-space reference; the live plan sends joint references only",
                r.cycle
            );
        };
        // A stale cycle carries no diagnostics: keep the previous ones.
        if r.flags & CycleRecord::FLAG_STALE_STATE == 0 {
            diagnostics = r.diagnostics;
        }
        let j = model.jacobian(&q);
        run.t.push((r.cycle - c0) as f64 * period);
        run.q.push(q);
        run.qd.push(qd);
        run.q_d.push(rest.q);
        run.qd_d.push(rest.qd);
        qdd_d.push(rest.qdd);
        let mut z = JVec::<6>::zeros();
        z[0] = diagnostics.extra[z_bar_slot];
        run.z_bar.push(z);
        run.tau
            .push(JVec::<6>::from_column_slice(&r.tau_controller[..6]));
        run.tau_applied
            .push(JVec::<6>::from_column_slice(&r.tau_command[..6]));
        run.region.push(diagnostics.region);
        run.tau_d_norm.push((j.transpose() * w_patient).norm());
        if setup.noise > 0.0 {
            let jv = j.fixed_rows::<3>(0).into_owned();
            run.k_d = run.k_d.max(spectral_norm(&jv) * 3f64.sqrt() * setup.noise);
        }
    }
    // ë from consecutive fresh samples (a stale cycle repeats the previous sample).
    run.w = (0..n)
        .map(|k| {
            let next = (k + 1..n).find(|&m| records[m].state_seq != records[k].state_seq);
            let qdd = match next {
                Some(m) => {
                    (run.qd[m] - run.qd[k])
                        / ((records[m].cycle - records[k].cycle) as f64 * period)
                }
                None => JVec::zeros(),
            };
            let tau_d = -(model.jacobian(&run.q[k]).transpose() * w_patient);
            md.component_mul(&(qdd - qdd_d[k]))
                + cd.component_mul(&(run.qd[k] - run.qd_d[k]))
                + gd.component_mul(&(run.q[k] - run.q_d[k]))
                + tau_d
        })
        .collect();
    run.w_norm = run.w.iter().map(|w| w.norm()).collect();
    let q_end = run.q[n - 1];
    run.predicted_deflection = (model.jacobian(&q_end).transpose() * w_patient).component_div(&gd);
    run.md_norm = md.amax();
    Ok(run)
}

#[cfg(test)]
mod tests {
    use super::*;
    use armd_core::control::Sharifi2015Params;
    use armd_core::scenario::{find_scenario, scenario_params};

    #[test]
    fn the_scenario_parameters_reach_the_plant_and_the_daemon() {
        let s = find_scenario("sharifi2015-noise").unwrap();
        let params = scenario_params(
            s,
            &[
                "patient_wrench=1,2,-30,0,0.5,0",
                "noise=0.7",
                "seed=4",
                "gd=300",
                "phi=0.05",
            ],
        )
        .unwrap();
        let setup = scenario_setup("sharifi2015-noise", &params).unwrap();
        let plant: toml::Table = toml::from_str(&plant_config(&setup)).unwrap();
        let wrench: Vec<f64> = plant["environment"]["wrench"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_float().unwrap())
            .collect();
        assert_eq!(wrench, [1.0, 2.0, -30.0, 0.0, 0.5, 0.0]);
        assert_eq!(plant["faults"]["noise_force"].as_float(), Some(0.7));
        assert_eq!(plant["faults"]["noise_seed"].as_integer(), Some(4));
        let daemon: toml::Table = toml::from_str(&controller_config(&setup).unwrap()).unwrap();
        let back: Sharifi2015Params = daemon["controllers"]["sharifi2015"]
            .clone()
            .try_into()
            .unwrap();
        assert_eq!(back, setup.params);
        assert_eq!(back.gd, vec![300.0; 6]);
        assert!(has_live_plan("sharifi2015-rest") && !has_live_plan("tan2004-boundary"));
    }
}
