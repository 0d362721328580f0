//! The live plan of `kazerooni1990-wall` (`armctl scenario run kazerooni1990-wall --live
//! [--fast] [--set KEY=VALUE]...`): the offline setup
//! (`armd_core::scenario::kazerooni1990::wall_setup`), run through `armd-plant --robot ddarm`
//! with the wall as `[environment.wall]` and `armd --robot ddarm --controller compliance`.
//!
//! - Plant: the true ddarm at the path's start (kin⁻¹ of r(0), 3 cm in front of the wall, at
//!   rest), integrated as offline (RK4, the scenario's substeps, split at contact events), the
//!   wall's position, stiffness and damping from the scenario.
//! - Daemon: realtime, or fast with `--fast`; `compliance` from its first cycle with the
//!   scenario's `[controllers.compliance]` and `bound = "warn"`, so that the runs outside the
//!   bound (H0 = 0.0005, 0.0015) run; the daemon's warning (the point, σmin there, the
//!   admissible H0) is printed. The executor's goal tolerance covers `depth` + 3 cm: the path
//!   ends `depth` beyond the wall and the arm rests at the wall (a contact goal is not a
//!   position goal, docs/kazerooni1990.md).
//! - What is sent: the commanded path r itself (it starts at rest where the arm is), as
//!   planar knots every 0.1 s with exact position, velocity and acceleration (the path is
//!   quintic between 0, 1 and 4 s: the executor's quintic Hermite reproduces it).
//! - The window: `duration` s from the trajectory's first cycle, timed by the cycle counter.
//! - Metrics: the offline `metrics` on a run rebuilt from the recorded cycles: r from the
//!   executed desired position, x = fk of the recorded joint state, the normal force, σmin
//!   and the margin from the recorded diagnostics (carried over stale cycles), the
//!   controller's torque; the bound along the commanded path as offline.

use std::process::ExitCode;

use anyhow::{anyhow, bail, Context, Result};
use armd_core::control::kazerooni1990::BoundPolicy;
use armd_core::model::{ddarm, JVec, RobotModel};
use armd_core::record::CycleRecord;
use armd_core::scenario::kazerooni1990::{report_of_run, wall_setup};
use armd_core::scenario::kazerooni1990_run::{commanded_path_bound, WallRun, WallSetup};
use armd_core::scenario::ParamSet;
use armd_core::trajectory::Waypoints;
use nalgebra::Vector2;

use crate::client::Reply;
use crate::cmd::scenario::ScenarioRunArgs;
use crate::cmd::scenario_live::finish_live_report;
use crate::cmd::scenario_live_sharifi2015::window_fault;
use crate::live_run::{
    connect, cycle_window, follow_to_end, live_out_dir, start_plant_and_daemon, stop_and_load,
    Children, LiveSetup,
};

/// The scenario with this live plan.
pub const NAME: &str = "kazerooni1990-wall";

/// Spacing of the sent knots, s.
pub const KNOT_SPACING_S: f64 = 0.1;

/// The plant's configuration: the offline integration step and the wall.
pub fn plant_config(s: &WallSetup) -> String {
    let w = s.wall();
    format!(
        "substep = {:?}\n\n[environment.wall]\npoint = [{:?}, {:?}, {:?}]\nnormal = [{:?}, {:?}, {:?}]\n\
         stiffness = {:?}\ndamping = {:?}\n",
        s.dt / s.substeps.max(1) as f64,
        w.point.x,
        w.point.y,
        w.point.z,
        w.normal.x,
        w.normal.y,
        w.normal.z,
        w.stiffness,
        w.damping
    )
}

/// The daemon's `[controllers.compliance]` (the scenario's, `bound = "warn"`) and
/// `[executor]` (the goal tolerance covering the contact goal's depth).
pub fn daemon_config(s: &WallSetup) -> Result<(String, String)> {
    let mut params = s.params.clone();
    params.bound = BoundPolicy::Warn;
    let table = toml::to_string(&params).context("writing [controllers.compliance]")?;
    let executor = format!(
        "[executor]\ngoal_tolerance_m = {:?}\n",
        (s.depth.max(0.0) + 0.03).min(0.5)
    );
    Ok((format!("\n[controllers.compliance]\n{table}"), executor))
}

pub fn run(args: &ScenarioRunArgs, params: &ParamSet, instance: &str) -> Result<ExitCode> {
    let setup = wall_setup(params)?;
    if (setup.dt - 1e-3).abs() > 1e-12 {
        bail!("scenario {NAME} runs live at the daemon's 1 kHz only");
    }
    if setup.free_space {
        bail!("scenario {NAME}: the free-space variant has no live run (the plant has a wall)");
    }
    let plant = ddarm();
    let mode = if args.fast { "fast" } else { "realtime" };
    let out = live_out_dir(
        args.out.as_deref(),
        &format!("out/scenario-live/{NAME}"),
        instance,
    )?;
    let q0 = setup.q0(&plant);
    let (controllers_toml, executor_toml) = daemon_config(&setup)?;
    let plant_toml = plant_config(&setup);
    let mut children = Children::default();
    let recordings = start_plant_and_daemon(
        &mut children,
        &LiveSetup {
            instance,
            robot: "ddarm",
            mode,
            q0: q0.as_slice(),
            out: &out,
            controller: Some("compliance"),
            config_name: "armd-scenario.toml",
            extra_config: &controllers_toml,
            executor_config: &executor_toml,
            plant_config: &plant_toml,
        },
    )?;
    let client = connect(instance)?;
    let waypoints = Waypoints::Planar(setup.planar_waypoints(KNOT_SPACING_S));
    eprintln!(
        "sending {NAME}: {} planar waypoints ({} s), compliance h0 {} m/N, {mode}",
        waypoints.len(),
        setup.duration,
        setup.params.h0
    );
    let reply = client.submit(&waypoints)?;
    let id = match &reply {
        Reply::Accepted { id, message, .. } => {
            if let Some((_, warning)) = message.split_once("; warning: ") {
                eprintln!("the daemon accepted it with a warning: {warning}");
            }
            *id
        }
        Reply::Rejected { .. } => {
            return Err(crate::cmd::scenario_live::rejected(
                "the scenario's trajectory",
                &reply,
            ))
        }
    };
    let abort_reason = follow_to_end(&client, id, setup.duration)?;
    drop(client);
    let rec = stop_and_load(&mut children, &recordings, id)?;
    let cycles = (setup.duration / setup.dt).round() as usize;
    let window = cycle_window(&rec.cycles, rec.first, cycles);
    let mut run = run_from_records(&setup, window)?;
    run.abort_reason = abort_reason.or_else(|| window_fault(window, cycles, setup.dt));
    let report = report_of_run(&setup, &run);
    finish_live_report(&out, &report, args.json, &rec.file)
}

/// The offline runner's series rebuilt from the recorded window (see the module docs).
pub fn run_from_records(s: &WallSetup, window: &[CycleRecord]) -> Result<WallRun> {
    let plant = ddarm();
    let path = commanded_path_bound(s, &plant).map_err(|e| anyhow!("{e}"))?;
    let mut run = WallRun {
        torque_limits: [plant.limits().tau_max[0], plant.limits().tau_max[1]],
        path_t: path.t,
        path_sigma_min: path.sigma_min,
        path_sigma_max: path.sigma_max,
        bound: Some(path.bound),
        ..WallRun::default()
    };
    let first = window
        .first()
        .ok_or_else(|| anyhow!("the recording has no cycle in the window"))?;
    let c0 = first.cycle;
    let mut diagnostics = first.diagnostics;
    for r in window {
        if r.dof != 2 {
            bail!("cycle {}: {} joints recorded, ddarm has 2", r.cycle, r.dof);
        }
        // A stale cycle carries no diagnostics: keep the previous ones.
        if r.flags & CycleRecord::FLAG_STALE_STATE == 0 {
            diagnostics = r.diagnostics;
        }
        let (q, qd) = r.measured::<2>();
        let tip = plant.fk(&q).translation.vector;
        let d = &diagnostics.extra;
        run.t.push((r.cycle - c0) as f64 * s.dt);
        run.r
            .push(Vector2::new(r.ee_position_des[0], r.ee_position_des[1]));
        run.x.push(Vector2::new(tip.x, tip.y));
        run.force_normal.push(d[0]);
        run.sigma_min_measured.push(d[2]);
        run.margin.push(d[4]);
        run.tau.push([r.tau_controller[0], r.tau_controller[1]]);
        run.qd.push([qd[0], qd[1]]);
        run.q_end = JVec::<2>::new(q[0], q[1]);
    }
    Ok(run)
}

#[cfg(test)]
mod tests {
    use super::*;
    use armd_core::scenario::{find_scenario, scenario_params};

    fn setup(sets: &[&str]) -> WallSetup {
        let s = find_scenario(NAME).unwrap();
        wall_setup(&scenario_params(s, sets).unwrap()).unwrap()
    }

    #[test]
    fn the_configs_carry_the_wall_the_gains_and_warn() {
        let s = setup(&["h0=0.0015", "wall_x=0.66"]);
        let plant: toml::Table = toml::from_str(&plant_config(&s)).unwrap();
        let wall = plant["environment"]["wall"].as_table().unwrap();
        assert_eq!(wall["point"].as_array().unwrap()[0].as_float(), Some(0.66));
        assert_eq!(wall["stiffness"].as_float(), Some(1e6));
        assert_eq!(plant["substep"].as_float(), Some(0.25e-3));
        let (controllers, executor) = daemon_config(&s).unwrap();
        let c: toml::Table = toml::from_str(&controllers).unwrap();
        let c = c["controllers"]["compliance"].as_table().unwrap();
        assert_eq!(c["h0"].as_float(), Some(0.0015));
        assert_eq!(c["bound"].as_str(), Some("warn"));
        let e: toml::Table = toml::from_str(&executor).unwrap();
        assert_eq!(e["executor"]["goal_tolerance_m"].as_float(), Some(0.04));
    }
}
