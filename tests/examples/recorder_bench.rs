//! Recorder cost at 1 kHz: file size per hour and the recorder thread's share of one core.
//!
//! `cargo run --release -p armd-tests --example recorder_bench -- DIR SECONDS [ZSTD_LEVEL [TF_RATE_HZ]]`
//!
//! `TF_RATE_HZ` is `[recording] tf_rate_hz` (default 100; 0 = no `/tf`), to measure what the
//! `/tf` topic costs the recorder.
//!
//! A producer thread runs the daemon's control loop (`ControlLoop`, default controller table,
//! torque guard) against the PUMA 560 simulator on absolute 1 ms `clock_nanosleep` deadlines
//! and pushes every cycle record into the ring, exactly as the runtime's loop does (drop and
//! count when full). The arm is pushed by a time-varying end-effector wrench and the
//! controller switches between `hold` and `joint` every 2 s, so the recorded values move.
//! The recorder thread records everything; at the end the program prints one JSON line:
//! cycles, drops, bytes, bytes per hour, recorder CPU time and its share of one core.

use anyhow::{bail, Context, Result};
use armd_core::control::registry::build_table;
use armd_core::control::registry::per_joint;
use armd_core::model::JVec;
use armd_core::record::CycleRecord;
use armd_daemon::commands::{command_channel, LoopCommand};
use armd_daemon::config::DaemonConfig;
use armd_daemon::control_loop::guard::TorqueGuard;
use armd_daemon::control_loop::{ControlLoop, CycleTiming, LoopSetup};
use armd_daemon::recorder::{daemon_metadata, CreateNew, Recorder, RecorderSetup, RecordingConfig};
use armd_plant::config::PlantConfig;
use armd_plant::sim_plant::SimPlant;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::time::Instant;

fn monotonic_ns() -> u64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: valid timespec pointer, constant clock id.
    unsafe { libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut ts) };
    ts.tv_sec as u64 * 1_000_000_000 + ts.tv_nsec as u64
}

fn sleep_until(ns: u64) {
    let ts = libc::timespec {
        tv_sec: (ns / 1_000_000_000) as i64,
        tv_nsec: (ns % 1_000_000_000) as i64,
    };
    // SAFETY: valid timespec pointer; absolute sleep on CLOCK_MONOTONIC; EINTR is retried by
    // the caller's next deadline.
    unsafe {
        libc::clock_nanosleep(
            libc::CLOCK_MONOTONIC,
            libc::TIMER_ABSTIME,
            &ts,
            std::ptr::null_mut(),
        )
    };
}

fn puma() -> Result<(Box<dyn armd_core::model::RobotModel<6>>, JVec<6>)> {
    Ok((
        Box::new(armd_core::model::puma560()),
        JVec::<6>::from(armd_core::model::PUMA560_DEFAULT_POSE),
    ))
}

fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().collect();
    if !(3..=5).contains(&args.len()) {
        bail!("usage: recorder_bench DIR SECONDS [ZSTD_LEVEL [TF_RATE_HZ]]");
    }
    let tf_rate_hz: u32 = args
        .get(4)
        .map_or(Ok(RecordingConfig::default().tf_rate_hz), |s| s.parse())
        .context("TF_RATE_HZ must be 0..=1000")?;
    let zstd_level: u32 = args
        .get(3)
        .map_or(Ok(0), |s| s.parse())
        .context("ZSTD_LEVEL must be 0..=19")?;
    let dir = std::path::PathBuf::from(&args[1]);
    let seconds: f64 = args[2].parse().context("SECONDS must be a number")?;
    let cycles = (seconds * 1000.0).round() as u64;

    let cfg = DaemonConfig::default();
    let (model, q0) = puma()?;
    let (plant_model, _) = puma()?;
    let mut plant_cfg = PlantConfig::default();
    plant_cfg.environment.wrench_profile = (0..=(seconds as usize + 1))
        .map(|s| {
            let t = s as f64;
            [
                t,
                40.0 * (0.7 * t).sin(),
                30.0 * (1.3 * t).cos(),
                20.0 * (0.4 * t).sin(),
                0.0,
                2.0 * t.sin(),
                0.0,
            ]
        })
        .collect();
    let mut plant = SimPlant::new(plant_model, q0, &plant_cfg);
    let table = build_table::<6>(&cfg.controllers, &cfg.robot)?;
    let names: Vec<&'static str> = table.names().collect();
    let tau_max = model.limits().tau_max;
    let rate = JVec::<6>::from_column_slice(
        &per_joint("rate", &cfg.guard.tau_rate_max, 6).map_err(anyhow::Error::msg)?,
    );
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
        mode: armd_core::wire::TimingMode::Realtime,
        rt_active: false,
    };
    let (mut server, ends) = command_channel::<6>(16);
    let mut ctl = ControlLoop::new(setup, Some(ends));

    let (mut producer, consumer) = rtrb::RingBuffer::<CycleRecord>::new(cfg.cycle.recorder_ring);
    let drops = Arc::new(AtomicU64::new(0));
    let recorder = Recorder::spawn(RecorderSetup {
        config: RecordingConfig {
            dir: Some(dir),
            zstd_level,
            tf_rate_hz,
            ..RecordingConfig::default()
        },
        metadata: daemon_metadata(&cfg, 6, &names)?,
        consumer,
        drops: drops.clone(),
        files: Box::new(CreateNew),
        cpu: 0,
        faults: Default::default(),
        loop_epoch: Default::default(),
    })?;
    let handle = recorder.handle();

    let wall = Instant::now();
    let start = monotonic_ns() + 1_000_000;
    let mut late = 0u64;
    let mut max_compute_ns = 0u64;
    for k in 0..cycles {
        let deadline = start + k * 1_000_000;
        sleep_until(deadline);
        let woke = monotonic_ns();
        if woke > deadline + 1_000_000 {
            late += 1;
        }
        if k > 0 && k % 2000 == 0 {
            let _ = server.send(LoopCommand::SwitchController(((k / 2000) % 2) as usize));
        }
        server.collect_returns();
        let sample = plant.sample(false);
        let timing = CycleTiming {
            t_ns: k * 1_000_000,
            wake_latency_ns: woke.saturating_sub(deadline),
            missed_deadlines: 0,
        };
        let cmd = *ctl.cycle(Some(&sample), timing).context("plant answered")?;
        plant.accept(&cmd)?;
        plant.advance();
        let mut rec = *ctl.record();
        let done = monotonic_ns();
        rec.compute_ns = (done - woke) as u32;
        max_compute_ns = max_compute_ns.max(done - woke);
        if producer.push(rec).is_err() {
            drops.fetch_add(1, Ordering::Relaxed);
        }
    }
    let wall_s = wall.elapsed().as_secs_f64();
    let before_stop = handle.status();
    let status = recorder.shutdown();
    let bytes = status.bytes_written;
    let recorded_s = cycles as f64 / 1000.0;
    println!(
        "{}",
        serde_json::json!({
            "cycles": cycles,
            "zstd_level": zstd_level,
            "tf_rate_hz": tf_rate_hz,
            "cycles_written": status.cycles_written,
            "drops": status.drops,
            "files": status.files_finished,
            "bytes": bytes,
            "bytes_per_hour": bytes as f64 * 3600.0 / recorded_s,
            "recorder_cpu_s": before_stop.thread_cpu_ns as f64 * 1e-9,
            "recorder_cpu_s_incl_finish": status.thread_cpu_ns as f64 * 1e-9,
            "wall_s": wall_s,
            "recorder_core_share": status.thread_cpu_ns as f64 * 1e-9 / wall_s,
            "producer_late_cycles": late,
            "producer_max_cycle_us": max_compute_ns as f64 * 1e-3,
            "fault": status.fault,
        })
    );
    Ok(())
}
