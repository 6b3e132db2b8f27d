//! The MCAP log writer (zstd-compressed chunks, protobuf messages, see [`super::schema`]).
//!
//! The writer is fed column chunks while the simulation runs. It hands them to a writer thread,
//! which encodes the blocks, compresses the chunks and writes the file, so that the compression
//! overlaps the simulation instead of adding to it. The hand-over is a bounded queue and the
//! thread keeps only the rows of one unfinished block, so memory is bounded for any run length.
//! Every `flush_period` of simulated time the thread closes the current MCAP chunk and flushes the
//! file, and the simulation waits for the previous flush before it asks for the next one, so a
//! killed process leaves a file intact up to at most two flush periods before the kill (read back
//! by [`super::read`]). A log is created exclusively: an existing file is never overwritten.

use std::borrow::Cow;
use std::collections::BTreeMap;
use std::fs::{File, OpenOptions};
use std::io::{BufWriter, ErrorKind, Write};
use std::sync::mpsc::{sync_channel, Receiver, SyncSender};
use std::sync::Mutex;
use std::thread::JoinHandle;

use mcap::records::{MessageHeader, Metadata};
use mcap::{Attachment, WriteOptions, Writer};

use super::schema::{descriptor_set, encode_block, encode_sample, LogLayout, CLOSED_LOOP, LAYOUTS};
use crate::error::{EmbError, Result};

pub const BLOCK_TOPIC: &str = "/embcore/blocks";
pub const PREVIEW_TOPIC: &str = "/embcore/preview";

/// How a log is laid out.
#[derive(Debug, Clone, PartialEq)]
pub struct LogOptions {
    /// Rows per block message.
    pub rows_per_block: usize,
    /// Every how many rows a preview sample is written.
    pub preview_every: usize,
    /// Simulated time between forced chunk ends and file flushes [s].
    pub flush_period: f64,
    /// Which of the layout's channels the blocks carry (`time` always); all when `None`.
    pub channels: Option<Vec<String>>,
}

impl Default for LogOptions {
    fn default() -> Self {
        Self { rows_per_block: 500, preview_every: 10, flush_period: 1.0, channels: None }
    }
}

impl LogOptions {
    /// Select channels by name: a name no layout has is an error now, one the log's layout lacks
    /// when the log is created.
    pub fn with_channels(mut self, names: &[String]) -> Result<Self> {
        for layout in LAYOUTS {
            self.channels = Some(names.to_vec());
            if self.mask(&layout).is_ok() {
                return Ok(self);
            }
        }
        self.mask(&CLOSED_LOOP).map(|_| self)
    }

    /// The block mask over `layout`'s channels; unknown names are an error naming the allowed ones.
    fn mask(&self, layout: &LogLayout) -> Result<Vec<bool>> {
        let Some(names) = &self.channels else {
            return Ok(vec![true; layout.channels.len()]);
        };
        let mut mask = vec![false; layout.channels.len()];
        mask[0] = true;
        for name in names {
            let k = layout.channels.iter().position(|c| *c == name.as_str()).ok_or_else(|| EmbError::InvalidInput {
                name: "log.channels",
                reason: format!("unknown channel {name:?}; allowed: {}", layout.channels.join(", ")),
            })?;
            mask[k] = true;
        }
        Ok(mask)
    }
}

fn log_error(path: &str, reason: impl std::fmt::Display) -> EmbError {
    EmbError::Log { path: path.into(), reason: reason.to_string() }
}

/// Create `path` for writing; an existing file is an error, never overwritten.
pub(super) fn create_new(path: &str) -> Result<File> {
    OpenOptions::new().write(true).create_new(true).open(path).map_err(|e| match e.kind() {
        ErrorKind::AlreadyExists => EmbError::LogExists { path: path.into() },
        _ => log_error(path, e),
    })
}

/// How every embcore log is written: zstd chunks of at most 4 MiB, all CRCs and indexes. zstd runs
/// in the calling thread: its own worker threads (the `mcap` crate's default, one per CPU) are
/// created and joined for every chunk, which cost more than the compression of a 1 s chunk.
pub(super) fn write_options() -> WriteOptions {
    WriteOptions::new()
        .compression(Some(mcap::Compression::Zstd))
        .compression_level(1)
        .compression_threads(0)
        .chunk_size(Some(4 << 20))
        .profile("")
        .library(concat!("embcore ", env!("CARGO_PKG_VERSION")))
}

/// What the simulation hands to the writer thread.
enum Job {
    /// Rows, one column per layout channel.
    Columns(Vec<Vec<f64>>),
    /// Close the current chunk and flush the file; acknowledged on the flush channel.
    Flush,
    /// Write the remaining rows and the summary, flush, and stop.
    Finish,
}

/// Jobs queued before the simulation waits for the writer thread (each one chunk of rows).
const QUEUE: usize = 4;

/// Streams named columns (closed-loop runs, drive cycles: a [`LogLayout`]) into an MCAP file
/// through a writer thread ([`BlockWriter`]).
pub struct LogWriter {
    path: String,
    channels: usize,
    /// None once finished or failed.
    jobs: Option<SyncSender<Job>>,
    /// The thread's flush acknowledgements (in a mutex only to make the writer `Sync`).
    flushed: Mutex<Receiver<()>>,
    worker: Option<JoinHandle<Result<()>>>,
    flush_period: f64,
    flush_pending: bool,
    rows: u64,
    last_flush: f64,
    finished: bool,
}

impl LogWriter {
    /// Create a closed-loop log at `path`, with the scenario text as an attachment and `metadata`
    /// as the `embcore` metadata record.
    pub fn create(path: &str, scenario: &str, metadata: &BTreeMap<String, String>, options: LogOptions) -> Result<Self> {
        Self::create_with_layout(path, scenario, metadata, options, CLOSED_LOOP)
    }

    /// As [`Self::create`] for any layout. The file, its schemas, attachment and metadata are
    /// written before this returns (so a bad path is reported here); the rows by the thread.
    pub fn create_with_layout(
        path: &str,
        scenario: &str,
        metadata: &BTreeMap<String, String>,
        options: LogOptions,
        layout: LogLayout,
    ) -> Result<Self> {
        let flush_period = options.flush_period;
        let blocks = BlockWriter::create(path, scenario, metadata, options, layout)?;
        let (jobs, queue) = sync_channel(QUEUE);
        let (acknowledge, flushed) = sync_channel(1);
        let worker = std::thread::Builder::new()
            .name("embcore-log".into())
            .spawn(move || blocks.serve(&queue, &acknowledge))
            .map_err(|e| log_error(path, format!("cannot start the writer thread: {e}")))?;
        Ok(Self {
            path: path.into(),
            channels: layout.channels.len(),
            jobs: Some(jobs),
            flushed: Mutex::new(flushed),
            worker: Some(worker),
            flush_period,
            flush_pending: false,
            rows: 0,
            last_flush: 0.0,
            finished: false,
        })
    }

    /// Append rows given as one slice per layout channel, in layout order (all of equal length);
    /// the writer thread writes full blocks and preview samples, and flushes once per flush
    /// period of the rows' time.
    pub fn append_columns(&mut self, columns: &[&[f64]]) -> Result<()> {
        if self.finished {
            return Err(log_error(&self.path, "append after finish"));
        }
        let rows = columns.first().map_or(0, |c| c.len());
        if columns.len() != self.channels || columns.iter().any(|c| c.len() != rows) {
            return Err(log_error(&self.path, format!("append needs {} columns of equal length", self.channels)));
        }
        if rows == 0 {
            return Ok(());
        }
        self.send(Job::Columns(columns.iter().map(|c| c.to_vec()).collect()))?;
        self.rows += rows as u64;
        let t = columns[0][rows - 1];
        if t - self.last_flush >= self.flush_period {
            self.last_flush = t;
            if self.flush_pending {
                self.flush_pending = false;
                let acknowledged = self.flushed.get_mut().map_or(false, |f| f.recv().is_ok());
                if !acknowledged {
                    return Err(self.failure());
                }
            }
            self.send(Job::Flush)?;
            self.flush_pending = true;
        }
        Ok(())
    }

    fn send(&mut self, job: Job) -> Result<()> {
        let sent = self.jobs.as_ref().map(|jobs| jobs.send(job).is_ok());
        match sent {
            Some(true) => Ok(()),
            Some(false) => Err(self.failure()),
            None => Err(log_error(&self.path, "the log is finished")),
        }
    }

    /// The writer thread stopped early: its error (and the log takes no more rows).
    fn failure(&mut self) -> EmbError {
        self.finished = true;
        self.jobs = None;
        match self.worker.take().map(JoinHandle::join) {
            Some(Ok(Err(e))) => e,
            Some(Err(_)) => log_error(&self.path, "the writer thread panicked"),
            _ => log_error(&self.path, "the writer thread stopped"),
        }
    }

    /// Write the remaining rows and the summary; the file is complete when this returns.
    pub fn finish(&mut self) -> Result<()> {
        if self.finished {
            return Ok(());
        }
        self.send(Job::Finish)?;
        self.finished = true;
        self.jobs = None;
        match self.worker.take().map(JoinHandle::join) {
            Some(Ok(done)) => done,
            Some(Err(_)) => Err(log_error(&self.path, "the writer thread panicked")),
            None => Ok(()),
        }
    }

    /// Rows handed to the log so far.
    pub fn rows(&self) -> u64 {
        self.rows
    }
}

impl Drop for LogWriter {
    /// A log dropped unfinished is completed (remaining rows and summary), as `finish` would.
    fn drop(&mut self) {
        if !self.finished {
            let _ = self.finish();
        }
    }
}

/// The writer thread's side: blocks, previews and chunks of one log.
struct BlockWriter {
    path: String,
    writer: Writer<BufWriter<File>>,
    block_channel: u16,
    preview_channel: u16,
    options: LogOptions,
    layout: LogLayout,
    mask: Vec<bool>,
    pending: Vec<Vec<f64>>,
    /// The encoded block and preview sample, reused.
    block: Vec<u8>,
    sample: Vec<u8>,
    rows: u64,
    sequence: u32,
}

impl BlockWriter {
    fn create(path: &str, scenario: &str, metadata: &BTreeMap<String, String>, options: LogOptions, layout: LogLayout) -> Result<Self> {
        let mask = options.mask(&layout)?;
        if options.rows_per_block == 0 || options.preview_every == 0 || !(options.flush_period > 0.0) {
            return Err(EmbError::InvalidInput {
                name: "log_options",
                reason: "rows_per_block and preview_every must be ≥ 1 and flush_period > 0".into(),
            });
        }
        let file = create_new(path)?;
        let mut writer = write_options().create(BufWriter::new(file)).map_err(|e| log_error(path, e))?;
        let descriptors = descriptor_set(&layout);
        let err = |e: mcap::McapError| log_error(path, e);
        let block_schema = writer.add_schema("embcore.ColumnBlock", "protobuf", &descriptors).map_err(err)?;
        let sample_name = format!("embcore.{}", layout.sample_message);
        let sample_schema = writer.add_schema(&sample_name, "protobuf", &descriptors).map_err(err)?;
        let no_metadata = BTreeMap::new();
        let block_channel = writer.add_channel(block_schema, BLOCK_TOPIC, "protobuf", &no_metadata).map_err(err)?;
        let preview_channel = writer.add_channel(sample_schema, PREVIEW_TOPIC, "protobuf", &no_metadata).map_err(err)?;
        writer
            .attach(&Attachment {
                log_time: 0,
                create_time: 0,
                name: "scenario.toml".into(),
                media_type: "application/toml".into(),
                data: Cow::Borrowed(scenario.as_bytes()),
            })
            .map_err(err)?;
        writer.write_metadata(&Metadata { name: "embcore".into(), metadata: metadata.clone() }).map_err(err)?;
        writer.flush().map_err(err)?;
        Ok(Self {
            path: path.into(),
            writer,
            block_channel,
            preview_channel,
            options,
            layout,
            mask,
            pending: vec![Vec::new(); layout.channels.len()],
            block: Vec::new(),
            sample: Vec::new(),
            rows: 0,
            sequence: 0,
        })
    }

    /// Take jobs until `Finish` (or until the log is dropped: then finish too); the first error
    /// ends the thread and is its result.
    fn serve(mut self, jobs: &Receiver<Job>, flushed: &SyncSender<()>) -> Result<()> {
        while let Ok(job) = jobs.recv() {
            match job {
                Job::Columns(columns) => self.append(columns)?,
                Job::Flush => {
                    self.writer.flush().map_err(|e| self.err(e))?;
                    // The simulation may have stopped waiting (finished): nothing to tell.
                    let _ = flushed.try_send(());
                }
                Job::Finish => break,
            }
        }
        self.finish()
    }

    fn err(&self, e: mcap::McapError) -> EmbError {
        log_error(&self.path, e)
    }

    fn next_sequence(&mut self) -> u32 {
        self.sequence = self.sequence.wrapping_add(1);
        self.sequence
    }

    fn append(&mut self, columns: Vec<Vec<f64>>) -> Result<()> {
        for (target, source) in self.pending.iter_mut().zip(columns) {
            if target.is_empty() {
                *target = source;
            } else {
                target.extend_from_slice(&source);
            }
        }
        while self.pending_rows() >= self.options.rows_per_block {
            self.write_block(self.options.rows_per_block)?;
        }
        Ok(())
    }

    fn pending_rows(&self) -> usize {
        self.pending[0].len()
    }

    fn write_block(&mut self, count: usize) -> Result<()> {
        let first_row = self.rows;
        let log_time = (self.pending[0][0].max(0.0) * 1e9) as u64;
        self.write_previews(first_row, count)?;
        let kept = self.layout.channels.iter().zip(&self.pending).zip(&self.mask).filter(|(_, keep)| **keep);
        encode_block(first_row, kept.map(|((name, values), _)| (*name, &values[..count])), &mut self.block);
        let header = MessageHeader {
            channel_id: self.block_channel,
            sequence: self.next_sequence(),
            log_time,
            publish_time: log_time,
        };
        self.writer.write_to_known_channel(&header, &self.block).map_err(|e| log_error(&self.path, e))?;
        for values in &mut self.pending {
            values.drain(..count);
        }
        self.rows += count as u64;
        Ok(())
    }

    /// The preview samples among the first `count` pending rows (row `first_row` onwards).
    fn write_previews(&mut self, first_row: u64, count: usize) -> Result<()> {
        let every = self.options.preview_every as u64;
        for k in 0..count {
            let row = first_row + k as u64;
            if row % every == 0 {
                encode_sample(self.pending.iter().map(|c| c[k]), &mut self.sample);
                let time_ns = (self.pending[0][k].max(0.0) * 1e9) as u64;
                let header = MessageHeader {
                    channel_id: self.preview_channel,
                    sequence: self.next_sequence(),
                    log_time: time_ns,
                    publish_time: time_ns,
                };
                self.writer.write_to_known_channel(&header, &self.sample).map_err(|e| log_error(&self.path, e))?;
            }
        }
        Ok(())
    }

    /// Write the remaining rows and the summary, and flush the file.
    fn finish(mut self) -> Result<()> {
        let remaining = self.pending_rows();
        if remaining > 0 {
            self.write_block(remaining)?;
        }
        self.writer.finish().map_err(|e| self.err(e))?;
        // The summary and footer sit in the buffer until it is flushed: flush now, not on drop.
        let path = self.path;
        self.writer.into_inner().flush().map_err(|e| log_error(&path, e))
    }
}
