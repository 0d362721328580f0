//! `armctl replay --verify`: a fast-mode recording re-runs bit-exactly, and altering one
//! recorded input makes verify fail at exactly that cycle.
//!
//! The recording is made in-process by the daemon's own control loop (`ControlLoop`, the
//! controller table from the default config, the torque guard) against the plant simulator
//! (`SimPlant`, stepped, as in fast mode, with an unmodelled constant end-effector wrench),
//! and written by the recorder's MCAP writer with the
//! metadata the daemon writes. A controller switch (hold -> joint) happens mid-run.

use armd_core::control::registry::build_table;
use armd_core::control::registry::per_joint;
use armd_core::model::JVec;
use armd_core::record::CycleRecord;
use armd_daemon::commands::{command_channel, LoopCommand};
use armd_daemon::config::{DaemonConfig, LoopMode};
use armd_daemon::control_loop::guard::TorqueGuard;
use armd_daemon::control_loop::{ControlLoop, CycleTiming, LoopSetup};
use armd_daemon::recorder::{daemon_metadata, ChunkOptions, RecordingWriter};
use armd_plant::config::PlantConfig;
use armd_plant::sim_plant::SimPlant;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::Arc;

const CYCLES: u64 = 3000;
const SWITCH_AT: u64 = 1000;

fn puma() -> (Box<dyn armd_core::model::RobotModel<6>>, JVec<6>) {
    (
        Box::new(armd_core::model::puma560()),
        JVec::<6>::from(armd_core::model::PUMA560_DEFAULT_POSE),
    )
}

/// Runs the loop against the simulator in fast mode; returns every cycle record.
fn fast_run(cfg: &DaemonConfig) -> Vec<CycleRecord> {
    fast_run_script(cfg, CYCLES, &mut |k| {
        let cmds = if k == SWITCH_AT {
            vec![LoopCommand::SwitchController(1)]
        } else {
            vec![]
        };
        (cmds, true)
    })
}

/// Runs the loop for `cycles` cycles; `script(k)` gives the commands sent before cycle `k`
/// and whether the plant's sample reaches the loop in that cycle (false: a lost sample; the
/// plant still applies the loop's command).
fn fast_run_script(
    cfg: &DaemonConfig,
    cycles: u64,
    script: &mut dyn FnMut(u64) -> (Vec<LoopCommand<6>>, bool),
) -> Vec<CycleRecord> {
    let (model, q0) = puma();
    let (plant_model, _) = puma();
    // A constant push on the end effector that the controllers' model does not know about:
    // the arm deflects and the controllers work (and the wrench is a recorded input).
    let mut plant_cfg = PlantConfig::default();
    plant_cfg.environment.wrench = Some([30.0, -20.0, 10.0, 0.0, 1.0, 0.0]);
    let mut plant = SimPlant::new(plant_model, q0, &plant_cfg);
    let table = build_table::<6>(&cfg.controllers, &cfg.robot).unwrap();
    let tau_max = model.limits().tau_max;
    let rate =
        JVec::<6>::from_column_slice(&per_joint("rate", &cfg.guard.tau_rate_max, 6).unwrap());
    let period = cfg.cycle.period;
    let setup = LoopSetup {
        model: Arc::from(model),
        controllers: table,
        initial_controller: 0,
        hold_controller: 0,
        guard: TorqueGuard::new(tau_max, rate, period),
        period,
        plant_lost_after: cfg.cycle.plant_lost_after,
        record_poses: true,
        mode: armd_core::wire::TimingMode::Fast,
        rt_active: false,
    };
    let (mut server, ends) = command_channel::<6>(16);
    let mut ctl = ControlLoop::new(setup, Some(ends));
    let mut out = Vec::new();
    for k in 0..cycles {
        let (cmds, deliver) = script(k);
        for c in cmds {
            assert!(server.send(c).is_ok());
        }
        let sample = plant.sample(false);
        let sample = deliver.then_some(&sample);
        let timing = CycleTiming {
            t_ns: k * 1_000_000,
            wake_latency_ns: 0,
            missed_deadlines: 0,
        };
        let cmd = *ctl.cycle(sample, timing).expect("the plant answered");
        plant.accept(&cmd).unwrap();
        plant.advance();
        out.push(*ctl.record());
    }
    out
}

fn write(path: &Path, cfg: &DaemonConfig, records: &[CycleRecord]) {
    let table = build_table::<6>(&cfg.controllers, &cfg.robot).unwrap();
    let names: Vec<&str> = table.names().collect();
    let md = daemon_metadata(cfg, 6, &names).unwrap();
    let file = BufWriter::new(std::fs::File::create(path).unwrap());
    let mut w = RecordingWriter::new(
        file,
        &md,
        ChunkOptions {
            chunk_bytes: 1 << 20,
            zstd_level: 0,
            message_indexes: false,
        },
    )
    .unwrap();
    for r in records {
        w.write_cycle(r).unwrap();
    }
    w.finish().unwrap();
}

fn replay(args: &[&str]) -> (i32, serde_json::Value, String) {
    let out = Command::new(armd_tests::bin("armctl"))
        .arg("replay")
        .args(args)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout).to_string();
    let json = serde_json::from_str(stdout.lines().next().unwrap_or("null"))
        .unwrap_or(serde_json::Value::Null);
    (
        out.status.code().unwrap_or(-1),
        json,
        stdout + &String::from_utf8_lossy(&out.stderr),
    )
}

fn temp(name: &str) -> PathBuf {
    std::env::temp_dir().join(format!(
        "armctl-verify-test-{}-{name}.mcap",
        std::process::id()
    ))
}

fn config() -> DaemonConfig {
    let mut cfg = DaemonConfig {
        mode: LoopMode::Fast,
        ..DaemonConfig::default()
    };
    // The 10 lost cycles of `LOST` must raise plant_lost (and re-anchor on return): below the
    // default threshold of 20 since issue 11, so the test sets the former 5.
    cfg.cycle.plant_lost_after = 5;
    cfg
}

#[test]
fn verify_passes_on_an_untouched_fast_mode_recording() {
    let cfg = config();
    let records = fast_run(&cfg);
    // The run must exercise something: the switch, and torques that change.
    assert_eq!(records[SWITCH_AT as usize - 1].controller, 0);
    assert_eq!(records[SWITCH_AT as usize].controller, 1);
    assert_ne!(records[10].tau_controller, records[2000].tau_controller);
    let path = temp("untouched");
    write(&path, &cfg, &records);
    let (code, json, all) = replay(&["--verify", "--json", path.to_str().unwrap()]);
    assert_eq!(code, 0, "{all}");
    assert_eq!(json["ok"], true, "{all}");
    assert_eq!(json["checked_cycles"], CYCLES, "{all}");
    std::fs::remove_file(&path).unwrap();
}

#[test]
fn verify_fails_at_the_cycle_whose_recorded_input_was_altered() {
    let cfg = config();
    for altered in [1234usize, SWITCH_AT as usize] {
        let mut records = fast_run(&cfg);
        // One measured joint position, off by one part in 1e12.
        records[altered].q[2] *= 1.0 + 1e-12;
        let path = temp(&format!("altered-{altered}"));
        write(&path, &cfg, &records);
        let (code, json, all) = replay(&["--verify", "--json", path.to_str().unwrap()]);
        assert_eq!(code, 8, "{all}");
        assert_eq!(json["ok"], false, "{all}");
        assert_eq!(json["mismatch"]["cycle"], altered as u64, "{all}");
        assert_eq!(json["checked_cycles"], altered as u64, "{all}");
        let (_, _, human) = replay(&["--verify", path.to_str().unwrap()]);
        assert!(
            human.contains(&format!("verify: FAILED at cycle {altered}: joint ")),
            "{human}"
        );
        std::fs::remove_file(&path).unwrap();
    }
}

#[test]
fn summary_reports_the_switch_and_every_cycle() {
    let cfg = config();
    let records = fast_run(&cfg);
    let path = temp("summary");
    write(&path, &cfg, &records);
    let (code, json, all) = replay(&["--summary", "--json", path.to_str().unwrap()]);
    assert_eq!(code, 0, "{all}");
    assert_eq!(json["cycles"], CYCLES);
    assert_eq!(json["drops"]["missing_cycles"], 0);
    assert_eq!(json["switches"][0]["cycle"], SWITCH_AT);
    assert_eq!(json["switches"][0]["from"], "hold");
    assert_eq!(json["switches"][0]["to"], "joint");
    assert_eq!(json["timing_mode"], "fast");
    assert!((json["duration_s"].as_f64().unwrap() - 3.0).abs() < 1e-12);
    std::fs::remove_file(&path).unwrap();
}

#[test]
fn a_rotated_recording_replays_and_verifies_across_its_files() {
    use armd_daemon::recorder::{CreateNew, Recorder, RecorderSetup, RecordingConfig};
    let cfg = config();
    let records = fast_run(&cfg);
    let dir =
        std::env::temp_dir().join(format!("armctl-verify-test-{}-rotated", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let table = build_table::<6>(&cfg.controllers, &cfg.robot).unwrap();
    let names: Vec<&str> = table.names().collect();
    let (mut producer, consumer) = rtrb::RingBuffer::new(4096);
    let recorder = Recorder::spawn(RecorderSetup {
        config: RecordingConfig {
            dir: Some(dir.clone()),
            rotate_seconds: 1,
            ..Default::default()
        },
        metadata: daemon_metadata(&cfg, 6, &names).unwrap(),
        consumer,
        drops: Default::default(),
        files: Box::new(CreateNew),
        cpu: -1,
        faults: Default::default(),
        loop_epoch: Default::default(),
    })
    .unwrap();
    for r in &records {
        let mut r = *r;
        while let Err(rtrb::PushError::Full(back)) = producer.push(r) {
            r = back;
            std::thread::yield_now();
        }
    }
    assert_eq!(recorder.shutdown().files_finished, 3);
    let mut files: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path().to_string_lossy().into_owned())
        .collect();
    files.sort();
    assert_eq!(files.len(), 3, "{files:?}");
    let mut args = vec!["--summary", "--json"];
    args.extend(files.iter().map(String::as_str));
    let (code, json, all) = replay(&args);
    assert_eq!(code, 0, "{all}");
    assert_eq!(json["cycles"], CYCLES, "{all}");
    assert_eq!(json["drops"]["missing_cycles"], 0, "{all}");
    let mut args = vec!["--verify", "--json"];
    args.extend(files.iter().map(String::as_str));
    let (code, json, all) = replay(&args);
    assert_eq!(code, 0, "{all}");
    assert_eq!(json["checked_cycles"], CYCLES, "{all}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Index of `hybrid` in the default controller table (hold, joint, hybrid, task, dls).
const HYBRID: usize = 2;
const HYBRID_CYCLES: u64 = 3500;
const HYBRID_SWITCH_AT: u64 = 100;
const TASK_TRAJECTORY_AT: u64 = 300;
/// The plant's samples are lost for these cycles (plant_lost, then re-anchor on return).
const LOST: std::ops::Range<u64> = 3000..3010;

/// A task-space trajectory from the default pose through the PUMA's wrist singularity
/// (q5 = 0) and out the other side, so the hybrid controller enters Omega2 and replans
/// towards the goal.
fn through_the_wrist_singularity() -> armd_core::trajectory::Trajectory<6> {
    use nalgebra::Vector3;
    let (model, q0) = puma();
    let mut qm = q0;
    qm[4] = 0.0;
    let mut qb = q0;
    qb[4] = -q0[4];
    let joints = vec![q0, qm, qb];
    let poses: Vec<_> = joints.iter().map(|q| model.fk(q)).collect();
    let position: Vec<Vector3<f64>> = poses.iter().map(|p| p.translation.vector).collect();
    let orientation: Vec<_> = poses.iter().map(|p| p.rotation).collect();
    armd_core::trajectory::Trajectory::from_task_knots(
        7,
        vec![0.0, 1.0, 2.0],
        position,
        None,
        None,
        &orientation,
        joints,
    )
    .unwrap()
}

fn hybrid_run(cfg: &DaemonConfig) -> Vec<CycleRecord> {
    let mut traj = Some(Box::new(through_the_wrist_singularity()));
    fast_run_script(cfg, HYBRID_CYCLES, &mut |k| {
        let cmds = match k {
            HYBRID_SWITCH_AT => vec![LoopCommand::SwitchController(HYBRID)],
            TASK_TRAJECTORY_AT => vec![LoopCommand::Execute(traj.take().unwrap())],
            _ => vec![],
        };
        (cmds, !LOST.contains(&k))
    })
}

#[test]
fn verify_re_runs_the_hybrid_controller_on_a_task_space_trajectory_bit_exactly() {
    let cfg = config();
    let records = hybrid_run(&cfg);
    // What the run must exercise for this test to mean anything: task references with a
    // moving twist, a task goal, the hybrid controller at joint level (ms2 = 1, where it
    // replans from the goal), and resets at the first cycle, the switch and the re-anchor
    // after the plant came back.
    let during = &records[TASK_TRAJECTORY_AT as usize + 500];
    assert_eq!(during.controller as usize, HYBRID);
    assert!(during.q_des[0].is_nan(), "{during:?}");
    assert!(
        during.task_twist_des.iter().any(|v| v.abs() > 1e-3),
        "{during:?}"
    );
    assert_eq!(during.goal_kind, armd_core::record::GoalKind::Task);
    assert!(
        records.iter().any(|r| r.diagnostics.ms2 > 0.5),
        "the hybrid controller never reached joint level"
    );
    let resets: Vec<u64> = records
        .iter()
        .filter(|r| r.flags & CycleRecord::FLAG_CONTROLLER_RESET != 0)
        .map(|r| r.cycle)
        .collect();
    assert_eq!(resets, vec![0, HYBRID_SWITCH_AT, LOST.end], "{resets:?}");
    assert!(records
        .iter()
        .all(|r| r.tau_controller[..6].iter().all(|v| v.is_finite())));
    let path = temp("hybrid-untouched");
    write(&path, &cfg, &records);
    let (code, json, all) = replay(&["--verify", "--json", path.to_str().unwrap()]);
    assert_eq!(code, 0, "{all}");
    assert_eq!(json["ok"], true, "{all}");
    let stale = records
        .iter()
        .filter(|r| r.flags & CycleRecord::FLAG_STALE_STATE != 0)
        .count() as u64;
    assert_eq!(stale, LOST.end - LOST.start);
    assert_eq!(json["checked_cycles"], HYBRID_CYCLES - stale, "{all}");
    assert_eq!(json["stale_cycles_skipped"], stale, "{all}");
    std::fs::remove_file(&path).unwrap();
}

#[test]
fn verify_of_a_task_space_recording_fails_at_the_cycle_whose_input_was_altered() {
    let cfg = config();
    let clean = hybrid_run(&cfg);
    let first_joint_level = clean
        .iter()
        .position(|r| r.diagnostics.ms2 > 0.5)
        .expect("the hybrid controller reaches joint level");
    type Alter = fn(&mut CycleRecord);
    // (what, cycle altered, cycle where the command first differs)
    let cases: [(&str, usize, usize, Alter); 4] = [
        ("twist", TASK_TRAJECTORY_AT as usize + 400, 0, |r| {
            r.task_twist_des[1] *= 1.0 + 1e-12
        }),
        ("accel", TASK_TRAJECTORY_AT as usize + 450, 0, |r| {
            r.task_accel_des[2] += 1e-9
        }),
        ("pose", TASK_TRAJECTORY_AT as usize + 500, 0, |r| {
            r.ee_position_des[0] += 1e-12
        }),
        // The goal is read when the controller replans, on entering joint level; the joint
        // path planned towards it starts at the measured state, so its first sample (and
        // torque) does not depend on the goal: the difference shows one cycle later.
        ("goal", first_joint_level, 1, |r| r.goal_position[2] += 1e-6),
    ];
    for (what, altered, delay, alter) in cases {
        let mut records = clean.clone();
        alter(&mut records[altered]);
        let path = temp(&format!("hybrid-altered-{what}"));
        write(&path, &cfg, &records);
        let (code, json, all) = replay(&["--verify", "--json", path.to_str().unwrap()]);
        assert_eq!(code, 8, "{what}: {all}");
        assert_eq!(
            json["mismatch"]["cycle"],
            (altered + delay) as u64,
            "{what}: {all}"
        );
        std::fs::remove_file(&path).unwrap();
    }
    // The reset at the re-anchor after the plant came back is what verify re-runs: without
    // the flag, verify does not reset there and the controller state differs.
    let mut records = clean.clone();
    records[LOST.end as usize].flags &= !CycleRecord::FLAG_CONTROLLER_RESET;
    let path = temp("hybrid-no-reset-flag");
    write(&path, &cfg, &records);
    let (code, json, all) = replay(&["--verify", "--json", path.to_str().unwrap()]);
    assert_eq!(code, 8, "{all}");
    assert_eq!(json["mismatch"]["cycle"], LOST.end, "{all}");
    std::fs::remove_file(&path).unwrap();
}
