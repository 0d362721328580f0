//! Reading armd recordings: MCAP files back into cycle records, events, status and metadata.
//!
//! The reader streams (memory is bounded by one chunk, not the file), so hour-long
//! recordings can be summarised and verified. A file whose writer was killed has no summary,
//! footer or end magic and may end inside a chunk: everything up to the last complete chunk is
//! delivered and the reason reading stopped is reported as a warning in [`ReadReport`], not as
//! an error.

use armd_core::record::{
    decode_into_record, CycleRecord, LoopClock, RecordEvent, RecordStatus, RecordingMetadata,
    Topic, METADATA_NAME,
};
use armd_ipc::bounded_read::{open_regular, ReadRefusal};
use mcap::records::Record;
use mcap::sans_io::{LinearReadEvent, LinearReader, LinearReaderOptions};
use std::collections::HashMap;
use std::io::{self, Read};
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use thiserror::Error;

/// Why a recording could not be read at all. (OS errors are part of the message, not also a
/// `source()`, so that `{:#}` prints them once.)
#[derive(Debug, Error)]
pub enum RecordingError {
    /// Missing, unreadable, or not a regular file (a FIFO would block the open forever).
    #[error("cannot open recording {path}: {why}")]
    Open { path: PathBuf, why: String },
    #[error("cannot read recording {path}: {error}")]
    Read { path: PathBuf, error: io::Error },
    #[error("{path} is not an MCAP file: {why}")]
    NotMcap { path: PathBuf, why: String },
    #[error("{path}: metadata record `armd` is invalid: {why}")]
    Metadata { path: PathBuf, why: String },
}

/// One decoded item, in file order.
pub enum RecordingItem<'a> {
    Metadata(&'a RecordingMetadata),
    Cycle(&'a CycleRecord),
    Event(&'a RecordEvent),
    Status(&'a RecordStatus),
}

/// How reading went.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ReadReport {
    pub path: PathBuf,
    /// File size, bytes.
    pub file_bytes: u64,
    /// Whether the file was finished (data-end record reached): false for a killed recorder.
    pub finished: bool,
    /// Why reading stopped before the end (truncated file, damaged chunk): a warning.
    pub truncated: Option<String>,
    /// Cycles delivered.
    pub cycles: u64,
    /// Cycles with some per-cycle topic missing (cut off by truncation), not delivered.
    pub incomplete_cycles: u64,
    /// Messages that did not decode, and the first such error.
    pub decode_errors: u64,
    pub first_decode_error: Option<String>,
    /// Messages on topics armd does not write (ignored).
    pub foreign_messages: u64,
    /// Whether the callback stopped reading early.
    pub stopped_early: bool,
}

struct Assembler {
    seq: Option<u32>,
    rec: CycleRecord,
    mask: u16,
}

impl Assembler {
    /// Takes the cycle being assembled, if complete.
    fn take(&mut self, report: &mut ReadReport) -> Option<CycleRecord> {
        self.seq?;
        self.seq = None;
        if self.mask == Topic::PER_CYCLE_MASK {
            Some(self.rec)
        } else {
            report.incomplete_cycles += 1;
            None
        }
    }
}

/// Counts bytes read, for the progress callback.
struct Counting<R> {
    inner: R,
    read: u64,
}

impl<R: Read> Read for Counting<R> {
    fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        let n = self.inner.read(buf)?;
        self.read += n as u64;
        Ok(n)
    }
}

/// Streams one recording file through `on_item`. `progress(read, total)` is called about
/// every megabyte.
pub fn read_recording(
    path: &Path,
    mut on_item: impl FnMut(RecordingItem<'_>) -> ControlFlow<()>,
    mut progress: impl FnMut(u64, u64),
) -> Result<ReadReport, RecordingError> {
    let (file, meta) = open_regular(path, "recording").map_err(|e| RecordingError::Open {
        path: path.to_owned(),
        why: match e.reason {
            ReadRefusal::Open { error, .. } => error.to_string(),
            other => other.to_string(),
        },
    })?;
    let file_bytes = meta.len();
    let mut source = Counting {
        inner: file,
        read: 0,
    };
    let mut report = ReadReport {
        path: path.to_owned(),
        file_bytes,
        ..Default::default()
    };
    let mut reader =
        // Chunks are CRC-checked whole before any of their messages is delivered, so a chunk
        // the recorder was writing when it died is dropped entirely, never delivered in part.
        LinearReader::new_with_options(
            LinearReaderOptions::default()
                .with_emit_chunks(false)
                .with_prevalidate_chunk_crcs(true),
        );
    let mut topics: HashMap<u16, Topic> = HashMap::new();
    let mut asm = Assembler {
        seq: None,
        rec: CycleRecord::default(),
        mask: 0,
    };
    let mut records_seen = 0u64;
    let mut last_progress = 0u64;
    // Stamps -> loop time, from the metadata record (written before any message).
    let mut clock = LoopClock::default();

    let deliver_cycle = |rec: CycleRecord,
                         report: &mut ReadReport,
                         on_item: &mut dyn FnMut(RecordingItem<'_>) -> ControlFlow<()>|
     -> ControlFlow<()> {
        report.cycles += 1;
        on_item(RecordingItem::Cycle(&rec))
    };

    'read: while let Some(event) = reader.next_event() {
        let (opcode, data) = match event {
            Ok(LinearReadEvent::ReadRequest(need)) => {
                let n = loop {
                    match source.read(reader.insert(need)) {
                        Ok(n) => break n,
                        Err(e) if e.kind() == io::ErrorKind::Interrupted => continue,
                        Err(error) => {
                            return Err(RecordingError::Read {
                                path: path.to_owned(),
                                error,
                            })
                        }
                    }
                };
                reader.notify_read(n);
                if source.read >= last_progress + (1 << 20) {
                    last_progress = source.read;
                    progress(source.read, file_bytes);
                }
                continue;
            }
            Ok(LinearReadEvent::Record { opcode, data }) => (opcode, data),
            Err(e) => {
                if records_seen == 0 {
                    return Err(RecordingError::NotMcap {
                        path: path.to_owned(),
                        why: e.to_string(),
                    });
                }
                report.truncated = Some(describe_stop(&e));
                break;
            }
        };
        records_seen += 1;
        let record = match mcap::parse_record(opcode, data) {
            Ok(r) => r,
            Err(e) => {
                report.truncated = Some(format!("unreadable record (opcode 0x{opcode:02x}): {e}"));
                break;
            }
        };
        match record {
            Record::Channel(ch) => {
                if let Some(t) = Topic::from_name(&ch.topic) {
                    topics.insert(ch.id, t);
                }
            }
            Record::Metadata(m) if m.name == METADATA_NAME => {
                let md = RecordingMetadata::from_map(&m.metadata).map_err(|e| {
                    RecordingError::Metadata {
                        path: path.to_owned(),
                        why: e.to_string(),
                    }
                })?;
                clock = md.clock();
                if on_item(RecordingItem::Metadata(&md)).is_break() {
                    report.stopped_early = true;
                    break 'read;
                }
            }
            Record::Message { header, data } => {
                let Some(&topic) = topics.get(&header.channel_id) else {
                    report.foreign_messages += 1;
                    continue;
                };
                let flow = match topic {
                    Topic::Events => match RecordEvent::decode(&data, clock) {
                        Ok(ev) => on_item(RecordingItem::Event(&ev)),
                        Err(e) => {
                            note_decode_error(&mut report, e.to_string());
                            ControlFlow::Continue(())
                        }
                    },
                    Topic::Status => match RecordStatus::decode(&data, clock) {
                        Ok(st) => on_item(RecordingItem::Status(&st)),
                        Err(e) => {
                            note_decode_error(&mut report, e.to_string());
                            ControlFlow::Continue(())
                        }
                    },
                    _ => {
                        let mut flow = ControlFlow::Continue(());
                        if asm.seq != Some(header.sequence) {
                            if let Some(rec) = asm.take(&mut report) {
                                flow = deliver_cycle(rec, &mut report, &mut on_item);
                            }
                            asm.seq = Some(header.sequence);
                            asm.rec = CycleRecord::default();
                            asm.mask = 0;
                        }
                        match decode_into_record(topic, &data, &mut asm.rec) {
                            Ok(()) => asm.mask |= topic.bit(),
                            Err(e) => note_decode_error(&mut report, e.to_string()),
                        }
                        flow
                    }
                };
                if flow.is_break() {
                    report.stopped_early = true;
                    break 'read;
                }
            }
            Record::DataEnd(_) => {
                report.finished = true;
                break 'read;
            }
            _ => {}
        }
    }
    if !report.stopped_early {
        if let Some(rec) = asm.take(&mut report) {
            if deliver_cycle(rec, &mut report, &mut on_item).is_break() {
                report.stopped_early = true;
            }
        }
    }
    if !report.finished && report.truncated.is_none() && !report.stopped_early {
        report.truncated =
            Some("file ends without a data-end record (recorder was stopped)".into());
    }
    progress(source.read, file_bytes);
    Ok(report)
}

fn note_decode_error(report: &mut ReadReport, e: String) {
    report.decode_errors += 1;
    report.first_decode_error.get_or_insert(e);
}

fn describe_stop(e: &mcap::McapError) -> String {
    match e {
        // The file ends inside a record, or inside a chunk whose header promised more bytes:
        // what a killed recorder leaves.
        mcap::McapError::UnexpectedEof
        | mcap::McapError::UnexpectedEoc
        | mcap::McapError::BadChunkLength { .. } => {
            "file ends before its summary (the recorder did not finish it, e.g. it was \
             killed); read up to the last complete chunk"
                .into()
        }
        other => format!("stopped at a damaged record: {other}"),
    }
}

/// A recording read whole into memory (tests, plots of short runs).
#[derive(Clone, Debug, Default)]
pub struct LoadedRecording {
    pub metadata: Option<RecordingMetadata>,
    pub cycles: Vec<CycleRecord>,
    pub events: Vec<RecordEvent>,
    pub statuses: Vec<RecordStatus>,
    pub report: ReadReport,
}

/// Reads a whole recording into memory.
pub fn load_recording(path: &Path) -> Result<LoadedRecording, RecordingError> {
    let mut out = LoadedRecording::default();
    let report = read_recording(
        path,
        |item| {
            match item {
                RecordingItem::Metadata(m) => {
                    out.metadata.get_or_insert_with(|| m.clone());
                }
                RecordingItem::Cycle(c) => out.cycles.push(*c),
                RecordingItem::Event(e) => out.events.push(e.clone()),
                RecordingItem::Status(s) => out.statuses.push(s.clone()),
            }
            ControlFlow::Continue(())
        },
        |_, _| {},
    )?;
    out.report = report;
    Ok(out)
}
