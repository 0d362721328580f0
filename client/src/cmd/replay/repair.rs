//! `armctl replay FILE --repair OUT`: rewrite a recording that was never finished (recorder
//! killed, disk full) as a finished MCAP file that strict readers accept.
//!
//! A killed recorder leaves the header, the chunks it closed and possibly a partial chunk; no
//! data-end record, summary, index, footer or closing magic. Tools that read strictly (the
//! Python `mcap` reader with CRC checks, indexed readers, Foxglove's seeking reader) refuse
//! such a file or see nothing. The repair streams the readable prefix (every complete,
//! CRC-valid chunk; a partial chunk is dropped whole, as `armctl replay` drops it) and writes
//! its schemas, channels (same ids), metadata and messages (same bytes, times and sequences)
//! into a new file with a fresh chunk index and summary, the profile and compression of the
//! recorder. Nothing is decoded or re-encoded, so the repaired file replays and verifies as
//! the readable part of the original does.

use std::fs::File;
use std::io::{self, BufWriter, Read};
use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use armd_ipc::bounded_read::open_regular;
use mcap::records::Record;
use mcap::sans_io::{LinearReadEvent, LinearReader, LinearReaderOptions};
use mcap::{Compression, WriteOptions, Writer};

/// What a repair kept.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct RepairReport {
    pub messages: u64,
    pub channels: u64,
    pub metadata: u64,
    /// Whether the input was already finished (it is copied all the same).
    pub input_finished: bool,
    /// Why reading the input stopped early, if it did.
    pub input_stop: Option<String>,
}

/// Rewrites `input`'s readable part as a finished file `out` (created new, never overwriting).
pub fn repair(input: &Path, out: &Path) -> Result<RepairReport> {
    let (mut file, _) = open_regular(input, "recording")
        .map_err(|e| anyhow::anyhow!("cannot open recording {}: {}", input.display(), e))?;
    let sink = File::options()
        .write(true)
        .create_new(true)
        .open(out)
        .with_context(|| format!("cannot create {}", out.display()))?;
    let mut reader = LinearReader::new_with_options(
        LinearReaderOptions::default()
            .with_emit_chunks(false)
            .with_prevalidate_chunk_crcs(true),
    );
    let mut writer: Option<Writer<BufWriter<File>>> = None;
    let mut sink = Some(sink);
    let mut report = RepairReport::default();
    let mut records = 0u64;
    let writing = |e: mcap::McapError| anyhow::anyhow!("writing {}: {e}", out.display());
    while let Some(event) = reader.next_event() {
        let (opcode, data) = match event {
            Ok(LinearReadEvent::ReadRequest(need)) => {
                let n = loop {
                    match file.read(reader.insert(need)) {
                        Ok(n) => break n,
                        Err(e) if e.kind() == io::ErrorKind::Interrupted => continue,
                        Err(e) => bail!("cannot read recording {}: {e}", input.display()),
                    }
                };
                reader.notify_read(n);
                continue;
            }
            Ok(LinearReadEvent::Record { opcode, data }) => (opcode, data),
            Err(e) => {
                if records == 0 {
                    bail!("{} is not an MCAP file: {e}", input.display());
                }
                report.input_stop = Some(e.to_string());
                break;
            }
        };
        records += 1;
        let record = match mcap::parse_record(opcode, data) {
            Ok(r) => r,
            Err(e) => {
                report.input_stop = Some(format!("unreadable record (opcode 0x{opcode:02x}): {e}"));
                break;
            }
        };
        if let Record::Header(h) = &record {
            if writer.is_none() {
                let Some(sink) = sink.take() else { break };
                let w = WriteOptions::new()
                    .compression(Some(Compression::Zstd))
                    .compression_threads(0)
                    .emit_message_indexes(false)
                    .profile(&h.profile)
                    .library(concat!("armctl-repair/", env!("CARGO_PKG_VERSION")))
                    .create(BufWriter::new(sink))
                    .map_err(writing)?;
                writer = Some(w);
            }
            continue;
        }
        let Some(w) = writer.as_mut() else {
            bail!("{} does not begin with an MCAP header", input.display());
        };
        match record {
            Record::Schema { header, data } => {
                w.add_schema_with_id(header.id, &header.name, &header.encoding, &data)
                    .map_err(writing)?;
            }
            Record::Channel(ch) => {
                w.add_channel_with_id(
                    ch.id,
                    ch.schema_id,
                    &ch.topic,
                    &ch.message_encoding,
                    &ch.metadata,
                )
                .map_err(writing)?;
                report.channels += 1;
            }
            Record::Metadata(m) => {
                w.write_metadata(&m).map_err(writing)?;
                report.metadata += 1;
            }
            Record::Message { header, data } => {
                w.write_to_known_channel(&header, &data).map_err(writing)?;
                report.messages += 1;
            }
            Record::DataEnd(_) => {
                report.input_finished = true;
                break;
            }
            _ => {}
        }
    }
    let Some(mut w) = writer else {
        bail!("{}: no MCAP header", input.display());
    };
    w.finish().map_err(writing)?;
    let mut inner = w.into_inner();
    io::Write::flush(&mut inner).with_context(|| format!("writing {}", out.display()))?;
    inner
        .get_ref()
        .sync_all()
        .with_context(|| format!("writing {}", out.display()))?;
    Ok(report)
}

/// `armctl replay FILE --repair OUT`: one input file.
pub fn run(files: &[PathBuf], out: &Path, json: bool) -> Result<()> {
    let [input] = files else {
        bail!("--repair takes one FILE (got {})", files.len());
    };
    let r = repair(input, out)?;
    if json {
        println!(
            "{}",
            serde_json::json!({
                "repaired": out.display().to_string(),
                "messages": r.messages,
                "channels": r.channels,
                "metadata": r.metadata,
                "input_finished": r.input_finished,
                "input_stop": r.input_stop,
            })
        );
    } else {
        let why = match (&r.input_stop, r.input_finished) {
            (_, true) => "the input was already finished".to_owned(),
            (Some(w), _) => format!("the input stops: {w}"),
            (None, false) => "the input ends without a data-end record".to_owned(),
        };
        println!(
            "repaired {} -> {}: {} messages on {} channels kept ({why})",
            input.display(),
            out.display(),
            r.messages,
            r.channels
        );
    }
    Ok(())
}
