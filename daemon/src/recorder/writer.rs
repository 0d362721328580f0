//! One MCAP recording file: channels with ros2msg schemas, CDR messages, the metadata record.

use armd_core::record::qos::{offered_qos_profiles, OFFERED_QOS_PROFILES};
use armd_core::record::schema::{MESSAGE_ENCODING, SCHEMA_ENCODING};
use armd_core::record::viewer::{ViewerModel, ViewerTopic};
use armd_core::record::{
    CycleEncoder, CycleRecord, LoopClock, RecordEvent, RecordStatus, RecordingMetadata, Topic,
    METADATA_NAME,
};
use mcap::records::{MessageHeader, Metadata};
use mcap::{Compression, WriteOptions, Writer};
use std::collections::BTreeMap;
use std::io::{self, Seek, SeekFrom, Write};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;

/// Counts the bytes that reach the underlying sink (the file size, for rotation). The count
/// is shared because `mcap::Writer` owns the sink and has no accessor for it.
pub struct CountingWriter<W> {
    inner: W,
    pos: u64,
    len: Arc<AtomicU64>,
}

impl<W> CountingWriter<W> {
    pub fn new(inner: W) -> Self {
        Self {
            inner,
            pos: 0,
            len: Arc::new(AtomicU64::new(0)),
        }
    }

    /// A handle on the byte count (the file's size so far).
    pub fn counter(&self) -> Arc<AtomicU64> {
        self.len.clone()
    }

    pub fn into_inner(self) -> W {
        self.inner
    }
}

impl<W: Write> Write for CountingWriter<W> {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        let n = self.inner.write(buf)?;
        self.pos += n as u64;
        self.len.fetch_max(self.pos, Ordering::Relaxed);
        Ok(n)
    }

    fn flush(&mut self) -> io::Result<()> {
        self.inner.flush()
    }
}

impl<W: Seek> Seek for CountingWriter<W> {
    fn seek(&mut self, pos: SeekFrom) -> io::Result<u64> {
        self.pos = self.inner.seek(pos)?;
        Ok(self.pos)
    }
}

/// Chunking and compression of one file.
#[derive(Clone, Copy, Debug)]
pub struct ChunkOptions {
    /// Target uncompressed chunk size, bytes.
    pub chunk_bytes: u64,
    /// zstd level, 0 = default.
    pub zstd_level: u32,
    /// Emit message-index records (see `RecordingConfig::message_indexes`).
    pub message_indexes: bool,
}

/// Writes cycle records, events and status to one MCAP file.
pub struct RecordingWriter<W: Write + Seek> {
    mcap: Writer<CountingWriter<W>>,
    channels: [u16; Topic::ALL.len()],
    encoder: CycleEncoder,
    buf: Vec<u8>,
    bytes: Arc<AtomicU64>,
    cycles: u64,
    first_t_ns: Option<u64>,
    last_t_ns: u64,
    viewer: Option<ViewerChannels>,
}

/// The viewer topics of one file (`armd_core::record::viewer`).
struct ViewerChannels {
    model: ViewerModel,
    /// `/tf` channel; None when `/tf` is off (`tf_rate_hz = 0`).
    tf: Option<u16>,
    tf_period_ns: u64,
    /// Loop time of the next `/tf` message.
    next_tf_t_ns: Option<u64>,
}

/// The `u32` MCAP sequence of a cycle (the full cycle number is in `/timing`).
pub fn mcap_sequence(cycle: u64) -> u32 {
    cycle as u32
}

impl<W: Write + Seek> RecordingWriter<W> {
    /// Starts a file: header, schemas, channels, the metadata record. Stamps are
    /// `metadata.loop_epoch_unix_ns` + loop time (the loop time itself without an epoch, the
    /// format of older builds, which tests use to write old-format files).
    pub fn new(
        sink: W,
        metadata: &RecordingMetadata,
        opts: ChunkOptions,
    ) -> mcap::McapResult<Self> {
        let options = WriteOptions::new()
            .compression(Some(Compression::Zstd))
            .compression_level(opts.zstd_level)
            // Compress on the recorder thread itself: no zstd worker threads competing with
            // the plant for the non-RT core, and the recorder's CPU share is measurable.
            .compression_threads(0)
            .chunk_size(Some(opts.chunk_bytes))
            .emit_message_indexes(opts.message_indexes)
            .profile("ros2")
            .library(concat!("armd/", env!("CARGO_PKG_VERSION")));
        let sink = CountingWriter::new(sink);
        let bytes = sink.counter();
        let mut mcap = options.create(sink)?;
        let mut channels = [0u16; Topic::ALL.len()];
        // The ros2 profile's channel metadata: every recorded topic is a volatile stream.
        let channel_metadata =
            BTreeMap::from([(OFFERED_QOS_PROFILES.to_owned(), offered_qos_profiles(false))]);
        for topic in Topic::ALL {
            let ty = topic.message_type();
            let schema = mcap.add_schema(ty.name, SCHEMA_ENCODING, ty.schema_text().as_bytes())?;
            channels[topic as usize] =
                mcap.add_channel(schema, topic.name(), MESSAGE_ENCODING, &channel_metadata)?;
        }
        mcap.write_metadata(&Metadata {
            name: METADATA_NAME.to_owned(),
            metadata: metadata.to_map(),
        })?;
        Ok(Self {
            mcap,
            channels,
            encoder: CycleEncoder::new(metadata.joint_names.clone(), metadata.controllers.clone())
                .with_diagnostics(metadata.controller_diagnostics.clone())
                .with_clock(metadata.clock()),
            buf: Vec::with_capacity(1024),
            bytes,
            cycles: 0,
            first_t_ns: None,
            last_t_ns: 0,
            viewer: None,
        })
    }

    /// Adds the viewer topics: writes `/robot_description` and `/tf_static` (latched
    /// channels) once, stamped at loop time `t_ns`, and `/tf` from every recorded cycle's q
    /// every `tf_period_ns` of loop time (0 = no `/tf`).
    pub fn add_viewer(
        &mut self,
        model: ViewerModel,
        tf_period_ns: u64,
        t_ns: u64,
        sequence: u32,
    ) -> mcap::McapResult<()> {
        let mut ids = [0u16; ViewerTopic::ALL.len()];
        for (k, topic) in ViewerTopic::ALL.into_iter().enumerate() {
            if topic == ViewerTopic::Tf && tf_period_ns == 0 {
                continue;
            }
            let ty = topic.message_type();
            let schema =
                self.mcap
                    .add_schema(ty.name, SCHEMA_ENCODING, ty.schema_text().as_bytes())?;
            let qos = BTreeMap::from([(
                OFFERED_QOS_PROFILES.to_owned(),
                offered_qos_profiles(topic.latched()),
            )]);
            ids[k] = self
                .mcap
                .add_channel(schema, topic.name(), MESSAGE_ENCODING, &qos)?;
        }
        let stamp = self.encoder.clock.stamp(t_ns);
        model.encode_description(&mut self.buf);
        self.put_on(ids[0], sequence, t_ns)?;
        model.encode_tf_static(stamp, &mut self.buf);
        self.put_on(ids[1], sequence, t_ns)?;
        self.viewer = Some(ViewerChannels {
            model,
            tf: (tf_period_ns > 0).then_some(ids[2]),
            tf_period_ns,
            next_tf_t_ns: None,
        });
        Ok(())
    }

    /// Writes `/tf` for `rec` when it is due.
    fn write_tf(&mut self, rec: &CycleRecord) -> mcap::McapResult<()> {
        let Some(v) = &mut self.viewer else {
            return Ok(());
        };
        let Some(channel) = v.tf else { return Ok(()) };
        if v.next_tf_t_ns.is_some_and(|next| rec.t_ns < next) {
            return Ok(());
        }
        // On the rate's grid from the first message; after a gap, restart from this cycle.
        let next = v.next_tf_t_ns.map_or(rec.t_ns, |n| n) + v.tf_period_ns;
        v.next_tf_t_ns = Some(if next <= rec.t_ns {
            rec.t_ns + v.tf_period_ns
        } else {
            next
        });
        let stamp = self.encoder.clock.stamp(rec.t_ns);
        let dof = (rec.dof as usize).min(rec.q.len());
        v.model.encode_tf(&rec.q[..dof], stamp, &mut self.buf);
        self.put_on(channel, mcap_sequence(rec.cycle), rec.t_ns)
    }

    /// The file's loop time -> stamp mapping.
    pub fn clock(&self) -> LoopClock {
        self.encoder.clock
    }

    /// Writes the message in `buf`; log and publish time are the stamp of loop time `t_ns`.
    fn put(&mut self, topic: Topic, sequence: u32, t_ns: u64) -> mcap::McapResult<()> {
        self.put_on(self.channels[topic as usize], sequence, t_ns)
    }

    /// Writes the message in `buf` on channel `channel_id`.
    fn put_on(&mut self, channel_id: u16, sequence: u32, t_ns: u64) -> mcap::McapResult<()> {
        let stamp = self.encoder.clock.stamp(t_ns);
        let header = MessageHeader {
            channel_id,
            sequence,
            log_time: stamp,
            publish_time: stamp,
        };
        self.mcap.write_to_known_channel(&header, &self.buf)
    }

    /// Writes every per-cycle topic of one record.
    pub fn write_cycle(&mut self, rec: &CycleRecord) -> mcap::McapResult<()> {
        let seq = mcap_sequence(rec.cycle);
        for topic in Topic::PER_CYCLE {
            self.encoder.encode(topic, rec, &mut self.buf);
            self.put(topic, seq, rec.t_ns)?;
        }
        self.write_tf(rec)?;
        self.cycles += 1;
        self.first_t_ns.get_or_insert(rec.t_ns);
        self.last_t_ns = rec.t_ns;
        Ok(())
    }

    pub fn write_event(&mut self, ev: &RecordEvent) -> mcap::McapResult<()> {
        ev.encode(self.encoder.clock, &mut self.buf);
        self.put(Topic::Events, mcap_sequence(ev.cycle), ev.t_ns)
    }

    pub fn write_status(&mut self, st: &RecordStatus) -> mcap::McapResult<()> {
        st.encode(self.encoder.clock, &mut self.buf);
        self.put(Topic::Status, mcap_sequence(st.cycles), st.t_ns)
    }

    /// Closes the current chunk and hands everything written so far to the OS.
    pub fn flush(&mut self) -> mcap::McapResult<()> {
        self.mcap.flush()
    }

    /// Writes the summary, index and footer, flushes the sink and returns the file size.
    pub fn finish(mut self) -> mcap::McapResult<u64> {
        self.mcap.finish()?;
        let mut inner = self.mcap.into_inner();
        inner.flush()?;
        Ok(self.bytes.load(Ordering::Relaxed))
    }

    /// Bytes in the file so far (excluding the open chunk).
    pub fn bytes(&self) -> u64 {
        self.bytes.load(Ordering::Relaxed)
    }

    /// Cycles written to this file.
    pub fn cycles(&self) -> u64 {
        self.cycles
    }

    /// Recorded time spanned by this file, ns.
    pub fn span_ns(&self) -> u64 {
        self.first_t_ns
            .map_or(0, |t0| self.last_t_ns.saturating_sub(t0))
    }
}
