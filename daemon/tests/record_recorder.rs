//! The recorder: MCAP files with one message per cycle on every per-cycle topic, derived
//! events, rotation, and an I/O failure that stops recording while the producer goes on.

use armd_core::record::{CycleRecord, RecordEvent, RecordingMetadata, Topic, METADATA_NAME};
use armd_daemon::recorder::{
    ChunkOptions, CreateNew, FileFactory, Recorder, RecorderSetup, RecordingConfig, RecordingSink,
    RecordingWriter,
};
use std::collections::BTreeMap;
use std::io::{self, Cursor, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("armd-recorder-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn metadata() -> RecordingMetadata {
    RecordingMetadata {
        armd_version: "0.1.0".into(),
        git_revision: "test".into(),
        robot: "puma560".into(),
        joint_names: (1..=6).map(|i| format!("joint{i}")).collect(),
        controllers: vec!["hold".into(), "joint".into()],
        config_toml: "robot = \"puma560\"\n".into(),
        timing_mode: "fast".into(),
        period_ns: 1_000_000,
        instance: "rectest".into(),
        start_unix_ns: 0,
        file_index: 0,
        previous_recorder_error: None,
        loop_epoch_unix_ns: None,
        controller_diagnostics: Vec::new(),
    }
}

fn record(cycle: u64) -> CycleRecord {
    let mut r = CycleRecord {
        cycle,
        t_ns: cycle * 1_000_000,
        state_seq: cycle,
        dof: 6,
        ..Default::default()
    };
    for i in 0..6 {
        r.q[i] = (cycle as f64 * 1e-3 + i as f64).sin();
        r.tau_command[i] = i as f64;
    }
    r.ee_orientation = [1.0, 0.0, 0.0, 0.0];
    r.controller = u8::from(cycle >= 500);
    r
}

/// Messages per topic name, and their sequences.
fn messages(bytes: &[u8]) -> BTreeMap<String, Vec<u32>> {
    let mut out: BTreeMap<String, Vec<u32>> = BTreeMap::new();
    for m in mcap::MessageStream::new(bytes).unwrap() {
        let m = m.unwrap();
        assert_eq!(m.channel.message_encoding, "cdr");
        assert_eq!(m.channel.schema.as_ref().unwrap().encoding, "ros2msg");
        out.entry(m.channel.topic.clone())
            .or_default()
            .push(m.sequence);
    }
    out
}

#[test]
fn writer_produces_a_finished_mcap_with_one_message_per_cycle_per_topic() {
    let opts = ChunkOptions {
        chunk_bytes: 64 * 1024,
        zstd_level: 0,
        message_indexes: false,
    };
    let sink = SharedVec::default();
    let mut w = RecordingWriter::new(sink.clone(), &metadata(), opts).unwrap();
    for c in 0..2000 {
        w.write_cycle(&record(c)).unwrap();
        if c % 300 == 0 {
            w.flush().unwrap();
        }
    }
    let len = w.finish().unwrap();
    let bytes = sink.take();
    assert_eq!(bytes.len() as u64, len);
    let summary = mcap::Summary::read(&bytes)
        .unwrap()
        .expect("finished file has a summary");
    assert_eq!(
        summary.stats.as_ref().unwrap().message_count,
        2000 * Topic::PER_CYCLE.len() as u64
    );
    assert!(
        summary.chunk_indexes.len() > 1,
        "64 KiB chunks: expected several"
    );
    let per_topic = messages(&bytes);
    for topic in Topic::PER_CYCLE {
        let seqs = &per_topic[topic.name()];
        assert_eq!(seqs.len(), 2000, "{}", topic.name());
        assert!(
            seqs.iter().enumerate().all(|(i, &s)| s == i as u32),
            "{} sequences contiguous",
            topic.name()
        );
    }
    let md = &summary.metadata_indexes;
    assert_eq!(md.len(), 1);
    assert_eq!(md[0].name, METADATA_NAME);
    let m = mcap::read::metadata(&bytes, &md[0]).unwrap();
    assert_eq!(
        RecordingMetadata::from_map(&m.metadata).unwrap(),
        metadata()
    );
}

/// A growable in-memory sink that can be inspected after the writer consumed a clone.
#[derive(Clone, Default)]
struct SharedVec(Arc<std::sync::Mutex<Cursor<Vec<u8>>>>);

impl SharedVec {
    fn take(&self) -> Vec<u8> {
        self.0.lock().unwrap().get_ref().clone()
    }
}

impl Write for SharedVec {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        self.0.lock().unwrap().write(buf)
    }
    fn flush(&mut self) -> io::Result<()> {
        Ok(())
    }
}

impl Seek for SharedVec {
    fn seek(&mut self, pos: SeekFrom) -> io::Result<u64> {
        self.0.lock().unwrap().seek(pos)
    }
}

fn spawn(
    config: RecordingConfig,
    files: Box<dyn FileFactory>,
) -> (Recorder, rtrb::Producer<CycleRecord>, Arc<AtomicU64>) {
    let (producer, consumer) = rtrb::RingBuffer::new(8192);
    let drops = Arc::new(AtomicU64::new(0));
    let rec = Recorder::spawn(RecorderSetup {
        config,
        metadata: metadata(),
        consumer,
        drops: drops.clone(),
        files,
        cpu: -1,
        faults: Default::default(),
        loop_epoch: Default::default(),
    })
    .unwrap();
    (rec, producer, drops)
}

fn mcap_files(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "mcap"))
        .collect();
    v.sort();
    v
}

#[test]
fn recorder_thread_records_every_pushed_cycle_and_derives_switch_events() {
    let dir = temp_dir("thread");
    let config = RecordingConfig {
        dir: Some(dir.clone()),
        ..Default::default()
    };
    let (rec, mut producer, _drops) = spawn(config, Box::new(CreateNew));
    for c in 0..3000 {
        while producer.push(record(c)).is_err() {
            std::thread::yield_now();
        }
    }
    let path = rec.handle().stop().unwrap().expect("a file was open");
    let status = rec.shutdown();
    assert_eq!(status.cycles_written, 3000);
    assert!(!status.recording);
    assert_eq!(status.fault, None);
    assert_eq!(mcap_files(&dir), vec![path.clone()]);
    let name = path.file_name().unwrap().to_str().unwrap();
    assert!(
        name.starts_with("armd_rectest_") && name.ends_with("_000.mcap"),
        "{name}"
    );

    let bytes = std::fs::read(&path).unwrap();
    let per_topic = messages(&bytes);
    assert_eq!(per_topic["/joint_states"].len(), 3000);
    assert_eq!(per_topic["/controller"].len(), 3000);
    // /status every 100 ms of recorded time (3 s) plus the final one.
    assert_eq!(per_topic["/status"].len(), 31);
    let events: Vec<RecordEvent> = mcap::MessageStream::new(&bytes)
        .unwrap()
        .map(|m| m.unwrap())
        .filter(|m| m.channel.topic == "/events")
        .map(|m| RecordEvent::decode(&m.data, Default::default()).unwrap())
        .collect();
    let kinds: Vec<&str> = events.iter().map(|e| e.kind.as_str()).collect();
    assert_eq!(
        kinds,
        [
            "recording_started",
            "controller_switch",
            "recording_stopped"
        ]
    );
    assert_eq!(events[1].cycle, 500);
    assert_eq!(events[1].detail, "hold -> joint");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn recorder_rotates_by_recorded_duration_with_contiguous_cycles_across_files() {
    let dir = temp_dir("rotate");
    let config = RecordingConfig {
        dir: Some(dir.clone()),
        rotate_seconds: 1,
        ..Default::default()
    };
    let (rec, mut producer, _) = spawn(config, Box::new(CreateNew));
    for c in 0..3500 {
        while producer.push(record(c)).is_err() {
            std::thread::yield_now();
        }
    }
    let status = rec.shutdown();
    assert_eq!(status.cycles_written, 3500);
    let files = mcap_files(&dir);
    // t = 0 .. 3.499 s: rotation after each full second of recorded time.
    assert_eq!(files.len(), 4, "{files:?}");
    let mut all = Vec::new();
    for (i, f) in files.iter().enumerate() {
        assert!(f.to_str().unwrap().ends_with(&format!("_{i:03}.mcap")));
        let bytes = std::fs::read(f).unwrap();
        assert!(
            mcap::Summary::read(&bytes).unwrap().is_some(),
            "{f:?} finished"
        );
        all.extend(messages(&bytes)["/joint_states"].clone());
    }
    assert_eq!(all, (0..3500u32).collect::<Vec<_>>());
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A seekable in-memory file that cannot grow past `limit` bytes, like a full disk.
struct FullAfter {
    file: Cursor<Vec<u8>>,
    limit: u64,
}

impl Write for FullAfter {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        if self.file.position() + buf.len() as u64 > self.limit {
            return Err(io::Error::from_raw_os_error(libc::ENOSPC));
        }
        self.file.write(buf)
    }
    fn flush(&mut self) -> io::Result<()> {
        Ok(())
    }
}

impl Seek for FullAfter {
    fn seek(&mut self, pos: SeekFrom) -> io::Result<u64> {
        self.file.seek(pos)
    }
}

struct FullDisk;

impl FileFactory for FullDisk {
    fn create(&mut self, _: &Path) -> io::Result<Box<dyn RecordingSink>> {
        Ok(Box::new(FullAfter {
            file: Cursor::new(Vec::new()),
            limit: 600 * 1024,
        }))
    }
}

#[test]
fn disk_full_stops_recording_with_a_fault_and_the_ring_keeps_draining() {
    let dir = temp_dir("full");
    let config = RecordingConfig {
        dir: Some(dir.clone()),
        chunk_interval_ms: 1,
        ..Default::default()
    };
    let (rec, mut producer, drops) = spawn(config, Box::new(FullDisk));
    // Far more than fits in 600 KiB, and more than the ring holds: the producer must never
    // find the ring full for long (the recorder keeps draining after the fault).
    let mut pushed = 0u64;
    let mut full = 0u64;
    for c in 0..40_000 {
        let mut tries = 0;
        loop {
            match producer.push(record(c)) {
                Ok(()) => break,
                Err(_) => {
                    tries += 1;
                    if tries > 5_000_000 {
                        full += 1;
                        drops.fetch_add(1, Ordering::Relaxed);
                        break;
                    }
                    std::thread::yield_now();
                }
            }
        }
        pushed += 1;
    }
    let handle = rec.handle();
    // Wait until the recorder has consumed everything.
    while producer.slots() < producer.buffer().capacity() {
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    let status = handle.status();
    assert!(!status.recording);
    let fault = status.fault.expect("fault reported");
    assert!(
        fault.contains("No space left on device") && fault.ends_with("recording stopped"),
        "{fault}"
    );
    assert!(status.cycles_written > 0 && status.cycles_written < pushed);
    assert_eq!(full, 0, "ring stayed drained after the fault");
    // A later start (disk freed) clears the fault.
    drop(rec);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn trajectory_life_cycle_events_are_derived_from_the_records() {
    let dir = temp_dir("traj");
    let config = RecordingConfig {
        dir: Some(dir.clone()),
        ..Default::default()
    };
    let (rec, mut producer, _) = spawn(config, Box::new(CreateNew));
    for c in 0..400u64 {
        let mut r = record(c);
        r.controller = 0;
        // 0..100 idle; 100..200 trajectory 7 runs and succeeds at 199 (its goal reached);
        // 200..250 idle at its end; 250..300 trajectory 8 runs to 40 %, then trajectory 9
        // preempts it and succeeds at 350.
        use armd_core::wire::TrajectoryState::{Executing, Succeeded};
        let (id, progress, state) = match c {
            0..=99 => (0, 0.0, armd_core::wire::TrajectoryState::None),
            100..=198 => (7, (c - 100) as f64 / 99.0, Executing),
            199..=249 => (7, 1.0, Succeeded),
            250..=299 => (8, (c - 250) as f64 / 125.0, Executing),
            300..=349 => (9, (c - 300) as f64 / 50.0, Executing),
            _ => (9, 1.0, Succeeded),
        };
        (r.trajectory_id, r.trajectory_progress) = (id, progress);
        r.trajectory_state = Some(state);
        while producer.push(r).is_err() {
            std::thread::yield_now();
        }
    }
    let path = rec.handle().stop().unwrap().unwrap();
    drop(rec);
    let bytes = std::fs::read(&path).unwrap();
    let events: Vec<(u64, String, String)> = mcap::MessageStream::new(&bytes)
        .unwrap()
        .map(|m| m.unwrap())
        .filter(|m| m.channel.topic == "/events")
        .map(|m| RecordEvent::decode(&m.data, Default::default()).unwrap())
        .filter(|e| e.kind.starts_with("trajectory"))
        .map(|e| (e.cycle, e.kind, e.detail))
        .collect();
    let want: Vec<(u64, String, String)> = [
        (100, "trajectory_accepted", "trajectory 7 started"),
        (199, "trajectory_finished", "trajectory 7"),
        (250, "trajectory_accepted", "trajectory 8 started"),
        (
            300,
            "trajectory_aborted",
            "trajectory 8 preempted at 39.2 %",
        ),
        (300, "trajectory_accepted", "trajectory 9 started"),
        (350, "trajectory_finished", "trajectory 9"),
    ]
    .iter()
    .map(|(c, k, d)| (*c, k.to_string(), d.to_string()))
    .collect();
    assert_eq!(events, want);
    std::fs::remove_dir_all(&dir).unwrap();
}
