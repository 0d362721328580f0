//! Writes a recording of synthetic cycles through the real recorder thread (ring, thread,
//! MCAP writer), for the Python interop test and for measuring file size.
//!
//! `cargo run -p armd-daemon --example record_synthetic -- DIR CYCLES [CHUNK_BYTES]`
//!
//! Cycle `c` (t = c ms) has `q[i] = sin(c/1000 + i)`, `qd[i] = cos(c/1000 + i)`,
//! `tau_command[i] = 10 i + c/1000`, controller `hold` before cycle CYCLES/2 and `joint` after.

use anyhow::{bail, Context, Result};
use armd_core::control::{ControlMode, Region};
use armd_core::record::{CycleRecord, RecordingMetadata};
use armd_daemon::recorder::{CreateNew, Recorder, RecorderSetup, RecordingConfig};
use std::sync::atomic::AtomicU64;
use std::sync::Arc;

fn record(c: u64, n: u64) -> CycleRecord {
    let mut r = CycleRecord {
        cycle: c,
        t_ns: c * 1_000_000,
        state_seq: c,
        dof: 6,
        ..Default::default()
    };
    let t = c as f64 / 1000.0;
    for i in 0..6 {
        r.q[i] = (t + i as f64).sin();
        r.qd[i] = (t + i as f64).cos();
        r.tau_measured[i] = 10.0 * i as f64 + t;
        r.q_des[i] = (t + i as f64).sin();
        r.tau_controller[i] = 10.0 * i as f64 + t;
        r.tau_command[i] = 10.0 * i as f64 + t;
    }
    r.ee_position = [0.5, 0.1 * t.sin(), 0.3];
    r.ee_orientation = [1.0, 0.0, 0.0, 0.0];
    r.ee_position_des = r.ee_position;
    r.ee_orientation_des = r.ee_orientation;
    let joint = c >= n / 2;
    r.controller = u8::from(joint);
    r.diagnostics.mode = if joint {
        ControlMode::Joint
    } else {
        ControlMode::Hold
    };
    r.diagnostics.region = Region::None;
    r.diagnostics.gamma = [0.4, 0.2, (t + 4.0).sin()];
    r.diagnostics.joint_error = 1e-4 * t;
    r.diagnostics.task_error = f64::NAN;
    r.wake_latency_ns = 40_000 + (c % 100) as u32;
    r.compute_ns = 8_000;
    r
}

fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().collect();
    if !(3..=4).contains(&args.len()) {
        bail!("usage: record_synthetic DIR CYCLES [CHUNK_BYTES]");
    }
    let dir = std::path::PathBuf::from(&args[1]);
    let n: u64 = args[2].parse().context("CYCLES must be an integer")?;
    let (mut producer, consumer) = rtrb::RingBuffer::new(4096);
    let metadata = RecordingMetadata {
        armd_version: env!("CARGO_PKG_VERSION").into(),
        git_revision: armd_daemon::recorder::git_revision().into(),
        robot: "puma560".into(),
        joint_names: (1..=6).map(|i| format!("joint{i}")).collect(),
        controllers: vec!["hold".into(), "joint".into()],
        config_toml: String::new(),
        timing_mode: "synthetic".into(),
        period_ns: 1_000_000,
        instance: "synthetic".into(),
        start_unix_ns: 0,
        file_index: 0,
        previous_recorder_error: None,
        loop_epoch_unix_ns: None,
        controller_diagnostics: Vec::new(),
    };
    let mut config = RecordingConfig {
        dir: Some(dir),
        ..Default::default()
    };
    if let Some(b) = args.get(3) {
        // Small chunks: a file with many of them, to cut one in half (the repair test).
        config.chunk_bytes = b.parse().context("CHUNK_BYTES must be an integer")?;
    }
    let recorder = Recorder::spawn(RecorderSetup {
        config,
        metadata,
        consumer,
        drops: Arc::new(AtomicU64::new(0)),
        files: Box::new(CreateNew),
        cpu: -1,
        faults: Default::default(),
        loop_epoch: Default::default(),
    })?;
    let file = recorder
        .handle()
        .status()
        .file
        .context("recording did not start")?;
    for c in 0..n {
        let mut r = record(c, n);
        while let Err(rtrb::PushError::Full(back)) = producer.push(r) {
            r = back;
            std::thread::sleep(std::time::Duration::from_millis(1));
        }
    }
    let status = recorder.shutdown();
    if let Some(f) = status.fault {
        bail!("recording failed: {f}");
    }
    println!("{}", file.display());
    Ok(())
}
