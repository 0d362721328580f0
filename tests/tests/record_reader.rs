//! Reading recordings back: every cycle present with contiguous sequences; a file cut off
//! inside a chunk, or never finished (recorder killed), still reads up to its last complete
//! chunk, with a warning.

use armctl::recording::{load_recording, read_recording, RecordingItem};
use armd_core::control::{ControlMode, Region};
use armd_core::record::{ns_from_stamp, CycleRecord, RecordEvent, RecordingMetadata, Topic};
use armd_daemon::recorder::{ChunkOptions, RecordingWriter};
use std::io::{self, Cursor, Seek, SeekFrom, Write};
use std::ops::ControlFlow;
use std::path::PathBuf;
use std::sync::{Arc, Mutex};

fn temp_file(name: &str) -> PathBuf {
    std::env::temp_dir().join(format!(
        "armctl-reader-test-{}-{name}.mcap",
        std::process::id()
    ))
}

/// The files of this test are stamped in Unix time (2025-12-17T...): reading must give the
/// loop time back.
const EPOCH_UNIX_NS: u64 = 1_766_000_000_123_456_789;

fn metadata() -> RecordingMetadata {
    RecordingMetadata {
        armd_version: "0.1.0".into(),
        git_revision: "test".into(),
        robot: "puma560".into(),
        joint_names: (1..=6).map(|i| format!("joint{i}")).collect(),
        controllers: vec!["hold".into(), "joint".into()],
        config_toml: String::new(),
        timing_mode: "fast".into(),
        period_ns: 1_000_000,
        instance: "readertest".into(),
        start_unix_ns: 5,
        file_index: 0,
        previous_recorder_error: None,
        loop_epoch_unix_ns: Some(EPOCH_UNIX_NS),
        controller_diagnostics: Vec::new(),
    }
}

fn record(cycle: u64) -> CycleRecord {
    let mut r = CycleRecord {
        cycle,
        t_ns: 7_000_000 + cycle * 1_000_000,
        state_seq: cycle + 1,
        dof: 6,
        ..Default::default()
    };
    for i in 0..6 {
        let x = cycle as f64 * 1e-3 + i as f64;
        r.q[i] = x.sin();
        r.qd[i] = x.cos();
        r.tau_measured[i] = x;
        r.q_des[i] = x.sin() + 1e-3;
        r.qd_des[i] = 0.5 * x;
        r.qdd_des[i] = -x;
        r.tau_controller[i] = 2.0 * x;
        r.tau_command[i] = 1.5 * x;
    }
    r.ee_position = [0.4, 0.1, 0.2];
    r.ee_orientation = [1.0, 0.0, 0.0, 0.0];
    r.ee_position_des = [0.41, 0.1, 0.2];
    r.ee_orientation_des = [0.0, 1.0, 0.0, 0.0];
    r.diagnostics.mode = ControlMode::Joint;
    r.diagnostics.region = Region::Omega0;
    r.diagnostics.joint_error = 1e-3;
    r.controller = 1;
    r.wake_latency_ns = 40_000 + cycle as u32;
    r.compute_ns = 9_000;
    r
}

/// In-memory file shared with the writer, so its bytes can be taken while it is still open.
#[derive(Clone, Default)]
struct SharedFile(Arc<Mutex<Cursor<Vec<u8>>>>);

impl SharedFile {
    fn bytes(&self) -> Vec<u8> {
        self.0.lock().unwrap().get_ref().clone()
    }
}

impl Write for SharedFile {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        self.0.lock().unwrap().write(buf)
    }
    fn flush(&mut self) -> io::Result<()> {
        Ok(())
    }
}

impl Seek for SharedFile {
    fn seek(&mut self, pos: SeekFrom) -> io::Result<u64> {
        self.0.lock().unwrap().seek(pos)
    }
}

const OPTS: ChunkOptions = ChunkOptions {
    chunk_bytes: 16 * 1024 * 1024,
    zstd_level: 0,
    message_indexes: true,
};

/// Writes `n` cycles, closing a chunk after every 300; returns the finished bytes.
fn recording(n: u64) -> Vec<u8> {
    let file = SharedFile::default();
    let mut w = RecordingWriter::new(file.clone(), &metadata(), OPTS).unwrap();
    w.write_event(&RecordEvent::new(7_000_000, 0, "recording_started", "test"))
        .unwrap();
    for c in 0..n {
        w.write_cycle(&record(c)).unwrap();
        if (c + 1) % 300 == 0 {
            w.flush().unwrap();
        }
    }
    w.finish().unwrap();
    file.bytes()
}

#[test]
fn round_trip_delivers_every_cycle_bit_exactly_with_contiguous_sequences() {
    let path = temp_file("roundtrip");
    std::fs::write(&path, recording(2500)).unwrap();
    let rec = load_recording(&path).unwrap();
    assert!(rec.report.finished);
    assert_eq!(rec.report.truncated, None);
    assert_eq!(rec.report.incomplete_cycles, 0);
    assert_eq!(rec.report.decode_errors, 0);
    assert_eq!(rec.metadata.as_ref().unwrap(), &metadata());
    assert_eq!(rec.cycles.len(), 2500);
    for (i, c) in rec.cycles.iter().enumerate() {
        assert_eq!(c, &record(i as u64), "cycle {i}");
    }
    assert_eq!(rec.events.len(), 1);
    std::fs::remove_file(&path).unwrap();
}

#[test]
fn stamps_are_unix_time_and_read_back_as_the_loop_time() {
    let bytes = recording(700);
    // Every log_time, publish_time and header stamp is the epoch plus the cycle's loop time.
    let mut per_cycle = 0u64;
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        assert_eq!(m.log_time, m.publish_time, "{}", m.channel.topic);
        let (sec, nanosec) = (
            i32::from_le_bytes(m.data[4..8].try_into().unwrap()),
            u32::from_le_bytes(m.data[8..12].try_into().unwrap()),
        );
        assert_eq!(
            ns_from_stamp(sec, nanosec),
            m.log_time,
            "{}",
            m.channel.topic
        );
        if m.channel.topic == "/events" {
            assert_eq!(m.log_time, EPOCH_UNIX_NS + 7_000_000);
        } else {
            let cycle = u64::from(m.sequence);
            assert_eq!(m.log_time, EPOCH_UNIX_NS + record(cycle).t_ns);
            per_cycle += 1;
        }
    }
    assert_eq!(per_cycle, 700 * Topic::PER_CYCLE.len() as u64);
    // The ros2 profile's channel metadata on every channel (volatile, reliable streams).
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    assert_eq!(summary.channels.len(), Topic::ALL.len());
    for ch in summary.channels.values() {
        assert_eq!(
            ch.metadata.get("offered_qos_profiles"),
            Some(&armd_core::record::qos::offered_qos_profiles(false)),
            "{}",
            ch.topic
        );
    }
    // Readers get the loop time back: the cycles (from /timing loop_time_ns) and the events
    // (through the metadata's epoch) are as written.
    let path = temp_file("unix-stamps");
    std::fs::write(&path, &bytes).unwrap();
    let rec = load_recording(&path).unwrap();
    assert_eq!(rec.cycles.len(), 700);
    assert!(rec
        .cycles
        .iter()
        .enumerate()
        .all(|(i, c)| *c == record(i as u64)));
    assert_eq!(rec.events[0].t_ns, 7_000_000);
    assert_eq!(
        rec.metadata.unwrap().loop_epoch_unix_ns,
        Some(EPOCH_UNIX_NS)
    );
    std::fs::remove_file(&path).unwrap();
}

#[test]
fn file_cut_inside_a_chunk_reads_up_to_the_last_complete_chunk() {
    let full = recording(2500);
    let summary = mcap::Summary::read(&full).unwrap().unwrap();
    // Cycle chunks: [0, 300), [300, 600), ...; cut the one starting at cycle 1200 in half.
    let fifth = summary
        .chunk_indexes
        .iter()
        .find(|c| c.message_start_time == EPOCH_UNIX_NS + record(1200).t_ns)
        .expect("a chunk starts at cycle 1200");
    let cut = (fifth.chunk_start_offset + fifth.chunk_length / 2) as usize;
    let path = temp_file("cut");
    std::fs::write(&path, &full[..cut]).unwrap();
    let rec = load_recording(&path).unwrap();
    assert!(!rec.report.finished);
    let warning = rec.report.truncated.clone().expect("a warning");
    assert!(
        warning.contains("read up to the last complete chunk"),
        "{warning}"
    );
    assert_eq!(rec.cycles.len(), 1200, "{:?}", rec.report);
    assert!(rec
        .cycles
        .iter()
        .enumerate()
        .all(|(i, c)| c.cycle == i as u64));
    assert_eq!(rec.cycles[1199], record(1199));
    std::fs::remove_file(&path).unwrap();
}

#[test]
fn never_finished_file_reads_every_flushed_chunk() {
    // What a SIGKILL leaves: chunks closed so far, no summary, footer or end magic.
    let file = SharedFile::default();
    let mut w = RecordingWriter::new(file.clone(), &metadata(), OPTS).unwrap();
    for c in 0..1000 {
        w.write_cycle(&record(c)).unwrap();
        if (c + 1) % 300 == 0 {
            w.flush().unwrap();
        }
    }
    let killed = file.bytes(); // 900 cycles flushed, 100 in the open chunk
    std::mem::forget(w);
    let path = temp_file("killed");
    std::fs::write(&path, &killed).unwrap();
    let rec = load_recording(&path).unwrap();
    assert!(!rec.report.finished);
    assert!(rec.report.truncated.is_some());
    assert_eq!(rec.cycles.len(), 900);
    assert_eq!(rec.cycles.last().unwrap(), &record(899));
    std::fs::remove_file(&path).unwrap();
}

#[test]
fn not_an_mcap_file_is_an_error_naming_the_file() {
    let path = temp_file("garbage");
    std::fs::write(&path, b"this is not an mcap file at all").unwrap();
    let err = read_recording(
        &path,
        |_: RecordingItem<'_>| ControlFlow::Continue(()),
        |_, _| {},
    )
    .unwrap_err();
    let msg = err.to_string();
    assert!(
        msg.starts_with(&format!("{} is not an MCAP file", path.display())),
        "{msg}"
    );
    std::fs::remove_file(&path).unwrap();
    let err = load_recording(&path).unwrap_err().to_string();
    assert!(
        err.starts_with(&format!("cannot open recording {}", path.display())),
        "{err}"
    );
}
