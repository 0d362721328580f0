//! A recorder I/O failure (disk full) is visible where an operator looks (issue 9, section 8):
//! the `recorder_error` bit in the daemon's status fault bits stays raised until a recording
//! start succeeds, and the next file's metadata names the failure. In process, with a file
//! sink that runs out of space like a full disk; `tests/tests/record_disk_full.rs` does the
//! same with a real full tmpfs and the daemon as a process.

use armd_core::record::{CycleRecord, RecordingMetadata, METADATA_NAME};
use armd_core::wire::{Fault, Faults};
use armd_daemon::recorder::{FileFactory, Recorder, RecorderSetup, RecordingConfig, RecordingSink};
use std::collections::BTreeMap;
use std::fs::File;
use std::io::{self, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU32, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("armd-fault-flag-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn metadata() -> RecordingMetadata {
    RecordingMetadata {
        armd_version: "0.1.0".into(),
        git_revision: "test".into(),
        robot: "puma560".into(),
        joint_names: (1..=6).map(|i| format!("joint{i}")).collect(),
        controllers: vec!["hold".into()],
        config_toml: String::new(),
        timing_mode: "fast".into(),
        period_ns: 1_000_000,
        instance: "faultflag".into(),
        start_unix_ns: 0,
        file_index: 0,
        previous_recorder_error: None,
        loop_epoch_unix_ns: None,
        controller_diagnostics: Vec::new(),
    }
}

/// A real file that refuses to grow past `limit` bytes (ENOSPC), like a full filesystem.
struct Limited {
    file: File,
    limit: u64,
}

impl Write for Limited {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        let pos = self.file.stream_position()?;
        if pos + buf.len() as u64 > self.limit {
            return Err(io::Error::from_raw_os_error(libc::ENOSPC));
        }
        self.file.write(buf)
    }
    fn flush(&mut self) -> io::Result<()> {
        self.file.flush()
    }
}

impl Seek for Limited {
    fn seek(&mut self, pos: SeekFrom) -> io::Result<u64> {
        self.file.seek(pos)
    }
}

/// The first file fills up after 200 KiB; later files (the disk was cleaned) do not.
struct FirstFileFills {
    created: u32,
}

impl FileFactory for FirstFileFills {
    fn create(&mut self, path: &Path) -> io::Result<Box<dyn RecordingSink>> {
        self.created += 1;
        let file = File::options().write(true).create_new(true).open(path)?;
        let limit = if self.created == 1 {
            200 * 1024
        } else {
            u64::MAX
        };
        Ok(Box::new(Limited { file, limit }))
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
        // Values that do not compress away, so the file grows.
        r.q[i] = ((cycle * 7 + i as u64) as f64 * 0.37).sin();
        r.tau_command[i] = ((cycle * 13 + i as u64) as f64).cos();
    }
    r.ee_orientation = [1.0, 0.0, 0.0, 0.0];
    r
}

fn push_all(producer: &mut rtrb::Producer<CycleRecord>, cycles: std::ops::Range<u64>) {
    for c in cycles {
        let mut r = record(c);
        while let Err(rtrb::PushError::Full(back)) = producer.push(r) {
            r = back;
            std::thread::yield_now();
        }
    }
}

fn wait_until(mut f: impl FnMut() -> bool) -> bool {
    let start = Instant::now();
    while start.elapsed() < Duration::from_secs(30) {
        if f() {
            return true;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    false
}

fn file_metadata(path: &Path) -> BTreeMap<String, String> {
    let bytes = std::fs::read(path).unwrap();
    for r in mcap::read::LinearReader::new(&bytes).unwrap() {
        if let mcap::records::Record::Metadata(m) = r.unwrap() {
            if m.name == METADATA_NAME {
                return m.metadata;
            }
        }
    }
    panic!("{}: no metadata record", path.display());
}

#[test]
fn regression_disk_full_never_raised_recorder_error_in_status() {
    let dir = temp_dir("full");
    let faults = Arc::new(AtomicU32::new(0));
    let (mut producer, consumer) = rtrb::RingBuffer::new(8192);
    let rec = Recorder::spawn(RecorderSetup {
        config: RecordingConfig {
            dir: Some(dir.clone()),
            chunk_interval_ms: 1,
            ..Default::default()
        },
        metadata: metadata(),
        consumer,
        drops: Default::default(),
        files: Box::new(FirstFileFills { created: 0 }),
        cpu: -1,
        faults: faults.clone(),
        loop_epoch: Default::default(),
    })
    .unwrap();
    let handle = rec.handle();
    let first = handle.status().file.expect("recording from start");
    let raised = || Faults(faults.load(Ordering::Relaxed)).contains(Fault::RecorderError);
    assert!(!raised());

    push_all(&mut producer, 0..20_000);
    assert!(wait_until(|| handle.status().fault.is_some()), "no fault");
    assert!(raised(), "recorder_error not raised in the status bits");
    // Still raised while the loop goes on without a recording.
    push_all(&mut producer, 20_000..25_000);
    assert!(wait_until(
        || producer.slots() == producer.buffer().capacity()
    ));
    assert!(raised());
    let fault = handle.status().fault.unwrap();

    // A restart clears it; the new file names what happened to the previous one.
    let second = handle.start(&dir).unwrap();
    assert!(
        !raised(),
        "recorder_error still raised after a successful start"
    );
    push_all(&mut producer, 25_000..26_000);
    drop(producer);
    let status = rec.shutdown();
    assert_eq!(status.fault, None);
    assert_ne!(first, second);
    let md = RecordingMetadata::from_map(&file_metadata(&second)).unwrap();
    let note = md.previous_recorder_error.expect("note in the next file");
    assert!(note.starts_with(&fault), "{note} / {fault}");
    assert!(
        note.contains("No space left on device (os error 28)"),
        "{note}"
    );
    assert!(note.contains(" (cycle "), "{note}");
    // Only the first file after the fault carries it.
    let md_first = file_metadata(&first);
    assert!(!md_first.contains_key("previous_recorder_error"));
    std::fs::remove_dir_all(&dir).unwrap();
}
