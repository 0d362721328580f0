//! The recorder thread: drains the loop's cycle ring into MCAP files.
//!
//! The loop only ever pushes into a bounded `rtrb` ring and counts a drop when it is full; the
//! recorder never blocks it. Everything slow (CDR encoding, zstd, file I/O, rotation) happens
//! here, at normal priority. On an I/O error the recording stops with a fault that the status
//! shows, and the thread keeps draining the ring so that the loop sees no difference.

use super::config::RecordingConfig;
use super::file_name::{recording_file_name, unix_now_ns, utc_timestamp};
use super::writer::{mcap_sequence, ChunkOptions, RecordingWriter};
use armd_core::record::viewer::ViewerModel;
use armd_core::record::{
    controller_name, derived_events, event_kind, obstacles_event, CycleRecord, RecordEvent,
    RecordStatus, RecordingMetadata,
};
use armd_core::wire::{Fault, TrajectoryState};
use std::fs::File;
use std::io::{self, BufWriter, Seek, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU32, AtomicU64, Ordering};
use std::sync::mpsc::{self, Receiver, RecvTimeoutError, Sender};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};
use thiserror::Error;

/// Where a recording file's bytes go: a file, or in tests a sink that fails.
pub trait RecordingSink: Write + Seek + Send {}
impl<T: Write + Seek + Send> RecordingSink for T {}

/// Creates recording files. The default creates them in the requested directory; tests
/// substitute sinks that fail like a full disk.
pub trait FileFactory: Send {
    fn create(&mut self, path: &Path) -> io::Result<Box<dyn RecordingSink>>;
}

/// Nice value of the recorder thread: it shares the housekeeping core with the plant and
/// compresses a chunk every 500 ms; at nice 0 that burst delayed plant answers by several
/// periods on a 2-core machine (seen as spurious `plant_lost`).
const RECORDER_NICE: i32 = 10;

/// Creates each file new (never overwrites).
pub struct CreateNew;

impl FileFactory for CreateNew {
    fn create(&mut self, path: &Path) -> io::Result<Box<dyn RecordingSink>> {
        Ok(Box::new(
            File::options().write(true).create_new(true).open(path)?,
        ))
    }
}

/// Everything the recorder thread needs.
pub struct RecorderSetup {
    pub config: RecordingConfig,
    /// Template for each file's metadata record (`start_unix_ns` and `file_index` are filled
    /// in per file).
    pub metadata: RecordingMetadata,
    /// The consumer side of the loop's ring.
    pub consumer: rtrb::Consumer<CycleRecord>,
    /// Records the loop dropped because the ring was full (the loop increments it).
    pub drops: Arc<AtomicU64>,
    pub files: Box<dyn FileFactory>,
    /// CPU the recorder thread is pinned to (the housekeeping core; -1 = no pinning).
    pub cpu: i32,
    /// Fault bits shown in the daemon's status (`Shared::external_faults`): the recorder
    /// holds `recorder_error` raised while [`RecorderStatus::fault`] is set.
    pub faults: Arc<AtomicU32>,
    /// Unix time of the loop's time 0, ns, published once by the loop when it starts
    /// (`Shared::loop_epoch_unix_ns`); 0 until then. Every stamp in a file is this epoch plus
    /// the loop time (`armd_core::record::LoopClock`).
    pub loop_epoch: Arc<AtomicU64>,
}

/// An event sent to the recorder by a non-real-time thread.
#[derive(Clone, Debug)]
pub struct PendingEvent {
    pub kind: &'static str,
    pub detail: String,
    /// `(t_ns, cycle)`; None: stamped with the newest cycle the recorder has seen.
    pub at: Option<(u64, u64)>,
}

/// What the recorder is doing, for `armctl status`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RecorderStatus {
    pub recording: bool,
    /// File being written.
    pub file: Option<PathBuf>,
    /// Files finished since the daemon started.
    pub files_finished: u32,
    /// Cycles written since the daemon started.
    pub cycles_written: u64,
    /// Bytes written since the daemon started.
    pub bytes_written: u64,
    /// Records the loop dropped (ring full).
    pub drops: u64,
    /// Why the last recording stopped on its own (I/O error, disk full); cleared by a start
    /// (`recorder_error` in the daemon's status while set).
    pub fault: Option<String>,
    /// CPU time the recorder thread has used, ns.
    pub thread_cpu_ns: u64,
}

impl RecorderStatus {
    /// The answer to a `RecordingStatus` request (`armctl record status`; keys in
    /// docs/protocol.md).
    pub fn to_json(&self) -> serde_json::Value {
        serde_json::json!({
            "recording": self.recording,
            "file": self.file.as_ref().map(|f| f.display().to_string()),
            "files_finished": self.files_finished,
            "cycles_written": self.cycles_written,
            "bytes_written": self.bytes_written,
            "drops": self.drops,
            "fault": self.fault,
        })
    }
}

/// Why a recording could not start or stopped. The OS error is part of the message and not
/// also a `source()`: `{:#}` (anyhow's chain) would print it twice otherwise.
#[derive(Debug, Error)]
pub enum RecorderError {
    #[error("already recording to {}", .0.display())]
    AlreadyRecording(PathBuf),
    #[error("cannot create recording directory {}: {error}", .dir.display())]
    CreateDir { dir: PathBuf, error: io::Error },
    #[error("cannot create recording file {}: {error}", .path.display())]
    CreateFile { path: PathBuf, error: io::Error },
    #[error("cannot start the recorder thread: {error}")]
    Thread { error: io::Error },
    #[error("cannot write recording file {}: {}", .path.display(), error_chain(.error))]
    Write {
        path: PathBuf,
        error: mcap::McapError,
    },
    #[error("the recorder thread has stopped")]
    Gone,
}

/// An error and its sources, `a: b: c` (mcap's I/O error hides the OS error in its source).
fn error_chain(e: &dyn std::error::Error) -> String {
    let mut s = e.to_string();
    let mut cur = e.source();
    while let Some(c) = cur {
        let t = c.to_string();
        if !s.contains(&t) {
            s.push_str(": ");
            s.push_str(&t);
        }
        cur = c.source();
    }
    s
}

enum Command {
    Start {
        dir: PathBuf,
        reply: Sender<Result<PathBuf, RecorderError>>,
    },
    Stop {
        reply: Sender<Result<Option<PathBuf>, RecorderError>>,
    },
    Shutdown,
}

/// Cheap, cloneable control of the recorder thread (for the control server and signals).
#[derive(Clone)]
pub struct RecorderHandle {
    commands: Sender<Command>,
    events: Sender<PendingEvent>,
    status: Arc<Mutex<RecorderStatus>>,
}

impl RecorderHandle {
    /// Starts recording into `dir` (created if missing). Returns the first file's path.
    pub fn start(&self, dir: &Path) -> Result<PathBuf, RecorderError> {
        let (reply, rx) = mpsc::channel();
        self.commands
            .send(Command::Start {
                dir: dir.to_owned(),
                reply,
            })
            .map_err(|_| RecorderError::Gone)?;
        rx.recv().map_err(|_| RecorderError::Gone)?
    }

    /// Stops recording: finishes the file (summary, index). Returns the file, if one was open.
    pub fn stop(&self) -> Result<Option<PathBuf>, RecorderError> {
        let (reply, rx) = mpsc::channel();
        self.commands
            .send(Command::Stop { reply })
            .map_err(|_| RecorderError::Gone)?;
        rx.recv().map_err(|_| RecorderError::Gone)?
    }

    /// Records an event (trajectory accepted, fault, ...), stamped with the newest cycle.
    pub fn event(&self, kind: &'static str, detail: impl Into<String>) {
        // A recorder thread that has stopped records nothing more; there is nothing to tell.
        let _ = self.events.send(PendingEvent {
            kind,
            detail: detail.into(),
            at: None,
        });
    }

    pub fn status(&self) -> RecorderStatus {
        // A recorder thread that panicked holding the lock left the last status it wrote.
        self.status
            .lock()
            .map_or_else(|poisoned| poisoned.into_inner().clone(), |s| s.clone())
    }
}

/// The running recorder thread.
pub struct Recorder {
    handle: RecorderHandle,
    join: Option<JoinHandle<()>>,
}

impl Recorder {
    /// Starts the thread; if `config.dir` is set, recording starts at once.
    pub fn spawn(setup: RecorderSetup) -> Result<Self, RecorderError> {
        let (cmd_tx, cmd_rx) = mpsc::channel();
        let (ev_tx, ev_rx) = mpsc::channel();
        let status = Arc::new(Mutex::new(RecorderStatus::default()));
        let handle = RecorderHandle {
            commands: cmd_tx,
            events: ev_tx,
            status: status.clone(),
        };
        let initial_dir = setup.config.dir.clone();
        let cpu = setup.cpu;
        let mut state = State::new(setup, status);
        let join = std::thread::Builder::new()
            .name("armd-recorder".into())
            .spawn(move || {
                if let Err(e) = armd_ipc::rt::pin_current_thread(cpu) {
                    tracing::warn!("recorder thread: not pinned: {e}");
                }
                if let Err(e) = armd_ipc::rt::set_current_thread_nice(RECORDER_NICE) {
                    tracing::warn!("recorder thread keeps normal priority: {e}");
                }
                state.run(cmd_rx, ev_rx)
            })
            .map_err(|error| RecorderError::Thread { error })?;
        let recorder = Self {
            handle,
            join: Some(join),
        };
        if let Some(dir) = initial_dir {
            recorder.handle.start(&dir)?;
        }
        Ok(recorder)
    }

    pub fn handle(&self) -> RecorderHandle {
        self.handle.clone()
    }

    /// Drains what the loop pushed, finishes the open file and joins the thread.
    pub fn shutdown(mut self) -> RecorderStatus {
        self.stop_thread();
        self.handle.status()
    }

    fn stop_thread(&mut self) {
        // A thread that has already ended (panicked or shut down) has nothing to finish: its
        // file was finished or its failure logged when it happened.
        let _ = self.handle.commands.send(Command::Shutdown);
        if let Some(j) = self.join.take() {
            let _ = j.join();
        }
    }
}

impl Drop for Recorder {
    fn drop(&mut self) {
        self.stop_thread();
    }
}

type FileWriter = RecordingWriter<BufWriter<Box<dyn RecordingSink>>>;

struct OpenFile {
    writer: FileWriter,
    path: PathBuf,
    dir: PathBuf,
    index: u32,
    last_flush: Instant,
    bytes_before: u64,
}

/// A created file whose writer waits for the loop's epoch.
struct PendingFile {
    sink: Box<dyn RecordingSink>,
    metadata: RecordingMetadata,
    path: PathBuf,
    dir: PathBuf,
    index: u32,
}

struct State {
    config: RecordingConfig,
    metadata: RecordingMetadata,
    consumer: rtrb::Consumer<CycleRecord>,
    drops: Arc<AtomicU64>,
    files: Box<dyn FileFactory>,
    status: Arc<Mutex<RecorderStatus>>,
    faults: Arc<AtomicU32>,
    loop_epoch: Arc<AtomicU64>,
    /// The URDF and frame tree of the recorded robot (`metadata.robot`, a registry name as
    /// for the daemon's model) for `/robot_description`, `/tf_static` and `/tf`; None for a
    /// robot the registry does not know (test producers), whose files carry no viewer topics.
    viewer: Option<ViewerModel>,
    /// A file created while the loop's epoch was not known yet (recording from start): its
    /// MCAP writer, and so its metadata, waits for the first cycle record.
    pending: Option<PendingFile>,
    local: RecorderStatus,
    /// The last fault with where it happened, for the next file's metadata.
    fault_note: Option<String>,
    file: Option<OpenFile>,
    /// The previous record seen (recording or not), for derived events.
    prev: Option<CycleRecord>,
    drops_seen: u64,
    deadline_misses: u64,
    next_status_t_ns: u64,
}

fn thread_cpu_ns() -> u64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `ts` is a valid, writable timespec; the clock id is a constant.
    let rc = unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) };
    if rc == 0 {
        ts.tv_sec as u64 * 1_000_000_000 + ts.tv_nsec as u64
    } else {
        0
    }
}

impl State {
    fn new(setup: RecorderSetup, status: Arc<Mutex<RecorderStatus>>) -> Self {
        let viewer = match ViewerModel::for_robot_name(&setup.metadata.robot) {
            Ok(v) => Some(v),
            Err(e) => {
                tracing::warn!("recordings carry no /robot_description and /tf: {e}");
                None
            }
        };
        Self {
            viewer,
            config: setup.config,
            metadata: setup.metadata,
            consumer: setup.consumer,
            drops: setup.drops,
            files: setup.files,
            status,
            faults: setup.faults,
            loop_epoch: setup.loop_epoch,
            pending: None,
            local: RecorderStatus::default(),
            fault_note: None,
            file: None,
            prev: None,
            drops_seen: 0,
            deadline_misses: 0,
            next_status_t_ns: 0,
        }
    }

    fn run(&mut self, commands: Receiver<Command>, events: Receiver<PendingEvent>) {
        let poll = Duration::from_millis(self.config.poll_interval_ms.max(1));
        loop {
            let mut drained = 0usize;
            while let Ok(rec) = self.consumer.pop() {
                self.drain_events(&events);
                self.on_record(&rec);
                drained += 1;
                if drained >= 1024 {
                    break;
                }
            }
            self.drain_events(&events);
            self.maybe_flush();
            self.publish_status();
            let cmd = if drained == 0 {
                if self.consumer.is_abandoned() && self.consumer.is_empty() {
                    // The loop is gone and everything it pushed is written.
                    match commands.try_recv() {
                        Ok(c) => Some(c),
                        Err(_) => {
                            // close_file logs its own failure and raises the fault.
                            let _ = self.close_file(None);
                            self.publish_status();
                            // Keep answering commands until shutdown, recording nothing.
                            match commands.recv() {
                                Ok(c) => Some(c),
                                Err(_) => return,
                            }
                        }
                    }
                } else {
                    match commands.recv_timeout(poll) {
                        Ok(c) => Some(c),
                        Err(RecvTimeoutError::Timeout) => None,
                        Err(RecvTimeoutError::Disconnected) => None,
                    }
                }
            } else {
                commands.try_recv().ok()
            };
            if let Some(cmd) = cmd {
                if !self.on_command(cmd, &events) {
                    return;
                }
            }
        }
    }

    /// Returns false on shutdown.
    fn on_command(&mut self, cmd: Command, events: &Receiver<PendingEvent>) -> bool {
        match cmd {
            Command::Start { dir, reply } => {
                let open = self.file.as_ref().map(|f| &f.path);
                let r = match open.or(self.pending.as_ref().map(|p| &p.path)) {
                    Some(path) => Err(RecorderError::AlreadyRecording(path.clone())),
                    None => self.open_file(&dir, 0),
                };
                self.publish_status();
                // The requester may have given up waiting; the outcome is in the status.
                let _ = reply.send(r);
            }
            Command::Stop { reply } => {
                // Everything the loop pushed before the request belongs in the file, and only
                // that: a fast-mode loop refills the ring as fast as it is drained (it waits for
                // room), so draining "until empty" never ended once the records grew to 1648 B
                // (regression: `record stop` timed out after a motion in fast mode).
                for _ in 0..self.consumer.slots() {
                    let Ok(rec) = self.consumer.pop() else { break };
                    self.on_record(&rec);
                }
                self.drain_events(events);
                self.begin_pending(true);
                let path = self.file.as_ref().map(|f| f.path.clone());
                let r = match self.close_file(Some("stop request")) {
                    Ok(()) => Ok(path),
                    Err(e) => Err(e),
                };
                self.publish_status();
                // As for Start: the outcome is in the status either way.
                let _ = reply.send(r);
            }
            Command::Shutdown => {
                while let Ok(rec) = self.consumer.pop() {
                    self.on_record(&rec);
                }
                self.drain_events(events);
                // close_file logs its own failure and raises the fault.
                let _ = self.close_file(Some("shutdown"));
                self.publish_status();
                return false;
            }
        }
        self.publish_status();
        true
    }

    fn open_file(&mut self, dir: &Path, index: u32) -> Result<PathBuf, RecorderError> {
        std::fs::create_dir_all(dir).map_err(|error| RecorderError::CreateDir {
            dir: dir.to_owned(),
            error,
        })?;
        let start_unix_ns = unix_now_ns();
        let path = dir.join(recording_file_name(
            &self.metadata.instance,
            start_unix_ns,
            index,
        ));
        let file = self
            .files
            .create(&path)
            .map_err(|error| RecorderError::CreateFile {
                path: path.clone(),
                error,
            })?;
        let mut metadata = self.metadata.clone();
        metadata.start_unix_ns = start_unix_ns;
        metadata.file_index = index;
        // The fault that stopped the previous recording, if any: the new file says why the
        // one before it ends early.
        metadata.previous_recorder_error = self.fault_note.clone();
        let pending = PendingFile {
            sink: file,
            metadata,
            path: path.clone(),
            dir: dir.to_owned(),
            index,
        };
        self.next_status_t_ns = 0;
        match self.epoch() {
            Some(epoch) => self.begin_file(pending, epoch)?,
            None => self.pending = Some(pending),
        }
        if index == 0 {
            self.local.fault = None;
        }
        self.fault_note = None;
        self.local.recording = true;
        self.local.file = Some(path.clone());
        tracing::info!(file = %path.display(), "recording started");
        Ok(path)
    }

    /// The Unix time of loop time 0: as the loop published it, else (a loop that does not
    /// publish it, e.g. a test's producer) estimated from the newest record as now minus its
    /// loop time; None before any record.
    fn epoch(&self) -> Option<u64> {
        match self.loop_epoch.load(Ordering::Relaxed) {
            0 => self.prev.map(|p| unix_now_ns().saturating_sub(p.t_ns)),
            e => Some(e),
        }
    }

    /// Writes a created file's header, channels, metadata (with the epoch) and
    /// `recording_started` event.
    fn begin_file(&mut self, p: PendingFile, epoch: u64) -> Result<(), RecorderError> {
        let PendingFile {
            sink,
            mut metadata,
            path,
            dir,
            index,
        } = p;
        metadata.loop_epoch_unix_ns = Some(epoch);
        let opts = ChunkOptions {
            chunk_bytes: self.config.chunk_bytes,
            zstd_level: self.config.zstd_level,
            message_indexes: self.config.message_indexes,
        };
        let mut writer =
            RecordingWriter::new(BufWriter::with_capacity(256 * 1024, sink), &metadata, opts)
                .map_err(|error| RecorderError::Write {
                    path: path.clone(),
                    error,
                })?;
        let (t_ns, cycle) = self.prev.map_or((0, 0), |p| (p.t_ns, p.cycle));
        if let Some(viewer) = &self.viewer {
            writer
                .add_viewer(
                    viewer.clone(),
                    self.config.tf_period_ns(),
                    t_ns,
                    mcap_sequence(cycle),
                )
                .map_err(|error| RecorderError::Write {
                    path: path.clone(),
                    error,
                })?;
        }
        let started = RecordEvent::new(
            t_ns,
            cycle,
            event_kind::RECORDING_STARTED,
            path.display().to_string(),
        );
        // Obstacles set at run time before this file (issue 13): the re-simulation of this
        // file alone must start from them, not from the configured ones.
        let obstacles = self
            .prev
            .filter(|p| p.obstacles_applied != 0)
            .map(|p| obstacles_event(&p));
        writer
            .write_event(&started)
            .and_then(|_| match &obstacles {
                Some(ev) => writer.write_event(ev),
                None => Ok(()),
            })
            .and_then(|_| writer.flush())
            .map_err(|error| RecorderError::Write {
                path: path.clone(),
                error,
            })?;
        self.file = Some(OpenFile {
            bytes_before: self.local.bytes_written,
            writer,
            path,
            dir,
            index,
            last_flush: Instant::now(),
        });
        Ok(())
    }

    /// Begins a pending file once the epoch is known (`or_now`: at a stop before any cycle,
    /// with loop time 0 = now). A failure stops the recording with a fault.
    fn begin_pending(&mut self, or_now: bool) {
        if self.pending.is_none() {
            return;
        }
        let Some(epoch) = self.epoch().or(or_now.then(unix_now_ns)) else {
            return;
        };
        let Some(p) = self.pending.take() else { return };
        if let Err(e) = self.begin_file(p, epoch) {
            tracing::error!("{e}; recording stopped, control continues");
            self.local.recording = false;
            self.local.file = None;
            self.raise_fault(format!("{e}; recording stopped"));
        }
    }

    /// Finishes the open file, if any. `why` is None when the loop has ended.
    fn close_file(&mut self, why: Option<&str>) -> Result<(), RecorderError> {
        self.begin_pending(true);
        let Some(mut f) = self.file.take() else {
            return Ok(());
        };
        let (t_ns, cycle) = self.prev.map_or((0, 0), |p| (p.t_ns, p.cycle));
        let detail = why.unwrap_or("control loop ended");
        let status = self.make_status();
        let r = f
            .writer
            .write_status(&status)
            .and_then(|_| {
                f.writer.write_event(&RecordEvent::new(
                    t_ns,
                    cycle,
                    event_kind::RECORDING_STOPPED,
                    detail,
                ))
            })
            .and_then(|_| f.writer.finish())
            .map(|bytes| self.local.bytes_written = f.bytes_before + bytes);
        self.local.recording = false;
        self.local.file = None;
        match r {
            Ok(()) => {
                self.local.files_finished += 1;
                tracing::info!(file = %f.path.display(), why = detail, "recording finished");
                Ok(())
            }
            Err(error) => {
                let e = RecorderError::Write {
                    path: f.path.clone(),
                    error,
                };
                tracing::error!("{e}; recording stopped, control continues");
                self.raise_fault(format!("{e}; recording stopped"));
                Err(e)
            }
        }
    }

    /// An I/O error while recording: stop with a fault; control goes on.
    fn fail(&mut self, error: mcap::McapError) {
        if let Some(f) = self.file.take() {
            let e = RecorderError::Write {
                path: f.path.clone(),
                error,
            };
            tracing::error!("{e}; recording stopped, control continues");
            self.local.recording = false;
            self.local.file = None;
            self.raise_fault(format!("{e}; recording stopped"));
            // Dropping the writer tries once more to finish the file; errors are ignored.
            drop(f);
        }
    }

    /// Records why recording stopped on its own: in [`RecorderStatus::fault`] (and so as
    /// `recorder_error` in the daemon's status) until a start succeeds, and in the metadata
    /// of the next file. The caller has logged it (once).
    fn raise_fault(&mut self, message: String) {
        let (t_ns, cycle) = self.prev.map_or((0, 0), |p| (p.t_ns, p.cycle));
        self.fault_note = Some(format!(
            "{message} (cycle {cycle}, loop time {:.3} s, {})",
            t_ns as f64 * 1e-9,
            utc_timestamp(unix_now_ns())
        ));
        self.local.fault = Some(message);
        self.publish_status();
    }

    fn drain_events(&mut self, events: &Receiver<PendingEvent>) {
        while let Ok(ev) = events.try_recv() {
            let (t_ns, cycle) = ev
                .at
                .unwrap_or_else(|| self.prev.map_or((0, 0), |p| (p.t_ns, p.cycle)));
            let ev = RecordEvent::new(t_ns, cycle, ev.kind, ev.detail);
            self.write_event(&ev);
        }
    }

    fn write_event(&mut self, ev: &RecordEvent) {
        if let Some(f) = &mut self.file {
            if let Err(e) = f.writer.write_event(ev) {
                self.fail(e);
            }
        }
    }

    /// Events derived from consecutive records (`armd_core::record::derived_events`), and
    /// new ring drops.
    fn derived_events(&mut self, rec: &CycleRecord) {
        let drops = self.drops.load(Ordering::Relaxed);
        if drops > self.drops_seen {
            let ev = RecordEvent::new(
                rec.t_ns,
                rec.cycle,
                event_kind::RECORDER_DROPS,
                format!(
                    "{} cycle records dropped (ring full), {drops} in total",
                    drops - self.drops_seen
                ),
            );
            self.drops_seen = drops;
            self.write_event(&ev);
        }
        let Some(prev) = self.prev else { return };
        for ev in derived_events(&prev, rec, &self.metadata.controllers) {
            self.write_event(&ev);
        }
    }

    fn make_status(&self) -> RecordStatus {
        let Some(rec) = self.prev else {
            return RecordStatus::default();
        };
        let mut faults = Vec::new();
        if rec.flags & CycleRecord::FLAG_FAULT_HOLD != 0 {
            faults.push("fault_hold".to_owned());
        }
        if rec.flags & CycleRecord::FLAG_STALE_STATE != 0 {
            faults.push("stale_state".to_owned());
        }
        let state = if !faults.is_empty() {
            faults[0].clone()
        } else if rec.trajectory_state == Some(TrajectoryState::Executing) {
            "tracking".to_owned()
        } else {
            "running".to_owned()
        };
        RecordStatus {
            t_ns: rec.t_ns,
            cycles: rec.cycle + 1,
            state,
            controller: controller_name(&self.metadata.controllers, rec.controller),
            faults,
            deadline_misses: self.deadline_misses,
            recorder_drops: self.drops_seen,
            trajectory_id: rec.trajectory_id,
            trajectory_progress: rec.trajectory_progress,
        }
    }

    fn on_record(&mut self, rec: &CycleRecord) {
        // The status's meaning: deadlines missed, not cycles that missed one.
        self.deadline_misses += u64::from(rec.deadline_misses);
        self.derived_events(rec);
        self.prev = Some(*rec);
        self.begin_pending(false);
        if self.file.is_none() {
            return;
        }
        if rec.t_ns >= self.next_status_t_ns {
            self.next_status_t_ns = rec.t_ns + self.config.status_interval_ms * 1_000_000;
            let st = self.make_status();
            if let Some(f) = &mut self.file {
                if let Err(e) = f.writer.write_status(&st) {
                    self.fail(e);
                    return;
                }
            }
        }
        let Some(f) = &mut self.file else { return };
        if let Err(e) = f.writer.write_cycle(rec) {
            self.fail(e);
            return;
        }
        self.local.cycles_written += 1;
        self.maybe_rotate();
    }

    fn maybe_rotate(&mut self) {
        let Some(f) = &self.file else { return };
        let by_size = self.config.rotate_bytes > 0 && f.writer.bytes() >= self.config.rotate_bytes;
        let by_time = self.config.rotate_seconds > 0
            && f.writer.span_ns() >= self.config.rotate_seconds * 1_000_000_000;
        if !(by_size || by_time) {
            return;
        }
        let (dir, next) = (f.dir.clone(), f.index + 1);
        if self.close_file(Some("rotation")).is_err() {
            return;
        }
        if let Err(e) = self.open_file(&dir, next) {
            tracing::error!("{e}; recording stopped, control continues");
            self.raise_fault(format!("{e}; recording stopped"));
        }
    }

    fn maybe_flush(&mut self) {
        let interval = Duration::from_millis(self.config.chunk_interval_ms);
        let Some(f) = &mut self.file else { return };
        if f.last_flush.elapsed() < interval {
            return;
        }
        f.last_flush = Instant::now();
        let r = f.writer.flush();
        self.local.bytes_written = f.bytes_before + f.writer.bytes();
        if let Err(e) = r {
            self.fail(e);
        }
    }

    fn publish_status(&mut self) {
        self.local.drops = self.drops.load(Ordering::Relaxed);
        self.local.thread_cpu_ns = thread_cpu_ns();
        if let Some(f) = &self.file {
            self.local.bytes_written = f.bytes_before + f.writer.bytes();
        }
        let bit = Fault::RecorderError.bit();
        if self.local.fault.is_some() {
            self.faults.fetch_or(bit, Ordering::Relaxed);
        } else {
            self.faults.fetch_and(!bit, Ordering::Relaxed);
        }
        let mut s = self
            .status
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner());
        s.clone_from(&self.local);
    }
}
