//! The MCAP log writer (zstd-compressed chunks, protobuf messages, see [`super::schema`]).
//!
//! The writer is fed column chunks while the simulation runs and keeps only the rows of one
//! unfinished block in memory, so memory is bounded for any run length. Every `flush_period`
//! of simulated time it closes the current MCAP chunk and flushes the file, so a killed process
//! leaves a file whose chunks up to that point are intact (read back by [`super::read`]). A log
//! is created exclusively: an existing file is never overwritten.

use std::borrow::Cow;
use std::collections::BTreeMap;
use std::fs::{File, OpenOptions};
use std::io::{BufWriter, ErrorKind, Write};

use mcap::records::{MessageHeader, Metadata};
use mcap::{Attachment, WriteOptions, Writer};
use prost::Message;

use super::schema::{descriptor_set, encode_sample, Column, ColumnBlock, LogLayout, CLOSED_LOOP, LAYOUTS};
use crate::error::{EmbError, Result};
use crate::sim::closed_loop::ClosedLoopColumns;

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

/// How every embcore log is written: zstd chunks of at most 4 MiB, all CRCs and indexes.
pub(super) fn write_options() -> WriteOptions {
    WriteOptions::new()
        .compression(Some(mcap::Compression::Zstd))
        .compression_level(1)
        .chunk_size(Some(4 << 20))
        .profile("")
        .library(concat!("embcore ", env!("CARGO_PKG_VERSION")))
}

/// Streams named columns (closed-loop runs, drive cycles: a [`LogLayout`]) into an MCAP file.
pub struct LogWriter {
    path: String,
    /// None once finished (its file flushed and closed).
    writer: Option<Writer<BufWriter<File>>>,
    block_channel: u16,
    preview_channel: u16,
    options: LogOptions,
    layout: LogLayout,
    mask: Vec<bool>,
    pending: Vec<Vec<f64>>,
    sample: Vec<u8>,
    rows: u64,
    sequence: u32,
    last_flush: f64,
    finished: bool,
}

impl LogWriter {
    /// Create a closed-loop log at `path`, with the scenario text as an attachment and `metadata`
    /// as the `embcore` metadata record.
    pub fn create(path: &str, scenario: &str, metadata: &BTreeMap<String, String>, options: LogOptions) -> Result<Self> {
        Self::create_with_layout(path, scenario, metadata, options, CLOSED_LOOP)
    }

    /// As [`Self::create`] for any layout.
    pub fn create_with_layout(
        path: &str,
        scenario: &str,
        metadata: &BTreeMap<String, String>,
        options: LogOptions,
        layout: LogLayout,
    ) -> Result<Self> {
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
            writer: Some(writer),
            block_channel,
            preview_channel,
            options,
            layout,
            mask,
            pending: vec![Vec::new(); layout.channels.len()],
            sample: Vec::new(),
            rows: 0,
            sequence: 0,
            last_flush: 0.0,
            finished: false,
        })
    }

    fn err(&self, e: mcap::McapError) -> EmbError {
        log_error(&self.path, e)
    }

    fn next_sequence(&mut self) -> u32 {
        self.sequence = self.sequence.wrapping_add(1);
        self.sequence
    }

    /// Append closed-loop rows (a log created by [`Self::create`]).
    pub fn append(&mut self, rows: &ClosedLoopColumns) -> Result<()> {
        let columns = rows.channels().map(|(_, c)| c.as_slice());
        self.append_columns(&columns)
    }

    /// Append rows given as one slice per layout channel, in layout order (all of equal length);
    /// writes full blocks and preview samples, and flushes once per flush period.
    pub fn append_columns(&mut self, columns: &[&[f64]]) -> Result<()> {
        if self.finished {
            return Err(log_error(&self.path, "append after finish"));
        }
        let rows = columns.first().map_or(0, |c| c.len());
        if columns.len() != self.layout.channels.len() || columns.iter().any(|c| c.len() != rows) {
            return Err(log_error(&self.path, format!("append needs {} columns of equal length", self.layout.channels.len())));
        }
        for (target, source) in self.pending.iter_mut().zip(columns) {
            target.extend_from_slice(source);
        }
        while self.pending_rows() >= self.options.rows_per_block {
            self.write_block(self.options.rows_per_block)?;
        }
        if let Some(&t) = columns[0].last() {
            if t - self.last_flush >= self.options.flush_period {
                self.last_flush = t;
                self.writer()?.flush().map_err(|e| self.err(e))?;
            }
        }
        Ok(())
    }

    fn pending_rows(&self) -> usize {
        self.pending[0].len()
    }

    fn write_block(&mut self, count: usize) -> Result<()> {
        let first_row = self.rows;
        let columns: Vec<Column> = self
            .pending
            .iter_mut()
            .zip(self.layout.channels)
            .map(|(values, name)| Column { name: (*name).into(), values: values.drain(..count).collect() })
            .collect();
        let times = &columns[0].values;
        let log_time = (times[0].max(0.0) * 1e9) as u64;
        self.write_previews(first_row, &columns)?;
        let columns = columns.into_iter().zip(&self.mask).filter(|(_, keep)| **keep).map(|(c, _)| c).collect();
        let block = ColumnBlock { first_row, columns };
        let header = MessageHeader {
            channel_id: self.block_channel,
            sequence: self.next_sequence(),
            log_time,
            publish_time: log_time,
        };
        self.writer()?.write_to_known_channel(&header, &block.encode_to_vec()).map_err(|e| self.err(e))?;
        self.rows += count as u64;
        Ok(())
    }

    fn write_previews(&mut self, first_row: u64, columns: &[Column]) -> Result<()> {
        let times = &columns[0].values;
        let every = self.options.preview_every as u64;
        for (k, &t) in times.iter().enumerate() {
            let row = first_row + k as u64;
            if row % every == 0 {
                encode_sample(columns.iter().map(|c| c.values[k]), &mut self.sample);
                let time_ns = (t.max(0.0) * 1e9) as u64;
                let header = MessageHeader {
                    channel_id: self.preview_channel,
                    sequence: self.next_sequence(),
                    log_time: time_ns,
                    publish_time: time_ns,
                };
                let sample = std::mem::take(&mut self.sample);
                let written = self.writer()?.write_to_known_channel(&header, &sample);
                self.sample = sample;
                written.map_err(|e| self.err(e))?;
            }
        }
        Ok(())
    }

    /// Write the remaining rows and the summary; the file is complete afterwards.
    pub fn finish(&mut self) -> Result<()> {
        if self.finished {
            return Ok(());
        }
        let remaining = self.pending_rows();
        if remaining > 0 {
            self.write_block(remaining)?;
        }
        self.finished = true;
        self.writer()?.finish().map_err(|e| self.err(e))?;
        // The summary and footer sit in the buffer until it is flushed: flush now, not on drop.
        let mut file = self.writer.take().map(Writer::into_inner);
        file.as_mut().map_or(Ok(()), |f| f.flush()).map_err(|e| log_error(&self.path, e))
    }

    fn writer(&mut self) -> Result<&mut Writer<BufWriter<File>>> {
        let path = &self.path;
        self.writer.as_mut().ok_or_else(|| log_error(path, "the log is finished"))
    }

    pub fn rows(&self) -> u64 {
        self.rows + self.pending_rows() as u64
    }
}

#[cfg(test)]
mod tests {
    use super::super::read::read_log;
    use super::*;

    fn columns(rows: usize, offset: usize) -> ClosedLoopColumns {
        let mut c = ClosedLoopColumns::default();
        for (k, (_, values)) in c.channels_mut().into_iter().enumerate() {
            values.extend((0..rows).map(|r| (offset + r) as f64 * 1e-3 + k as f64 * 1e3 + 1.0 / 3.0));
        }
        c.time = (0..rows).map(|r| (offset + r) as f64 * 1e-3).collect();
        c
    }

    fn temp(name: &str) -> String {
        let path = std::env::temp_dir().join(format!("embcore-{}-{name}.mcap", std::process::id()));
        std::fs::remove_file(&path).ok();
        path.to_string_lossy().into()
    }

    #[test]
    fn round_trip_is_bitwise() {
        let path = temp("roundtrip");
        let mut writer = LogWriter::create(&path, "duration = 1.0", &BTreeMap::new(), LogOptions::default()).unwrap();
        let mut all = ClosedLoopColumns::default();
        for chunk in 0..7 {
            let c = columns(333, chunk * 333);
            for (t, s) in all.channels_mut().into_iter().zip(c.channels()) {
                t.1.extend_from_slice(s.1);
            }
            writer.append(&c).unwrap();
        }
        writer.finish().unwrap();
        let read = read_log(&path, None, None, None).unwrap();
        assert!(read.warning.is_none());
        assert_eq!(read.scenario.as_deref(), Some("duration = 1.0"));
        for ((name, values), (expected_name, expected)) in read.columns.iter().zip(all.channels()) {
            assert_eq!(name, expected_name);
            assert!(values.iter().zip(expected.iter()).all(|(a, b)| a.to_bits() == b.to_bits()));
            assert_eq!(values.len(), expected.len());
        }
        let window = read_log(&path, Some(&["clamp_force".into()]), Some(0.5), Some(1.0)).unwrap();
        assert_eq!(window.columns.len(), 2);
        assert_eq!(window.columns[0].1.len(), 501);
        std::fs::remove_file(&path).ok();
    }

    #[test]
    fn a_channel_subset_is_logged_and_read_back() {
        let path = temp("subset");
        let options = LogOptions::default().with_channels(&["clamp_force".into(), "voltage".into()]).unwrap();
        let mut writer = LogWriter::create(&path, "", &BTreeMap::new(), options).unwrap();
        writer.append(&columns(1200, 0)).unwrap();
        writer.finish().unwrap();
        let read = read_log(&path, None, None, None).unwrap();
        let names: Vec<&str> = read.columns.iter().map(|(n, _)| n.as_str()).collect();
        assert_eq!(names, ["time", "clamp_force", "voltage"]);
        let missing = read_log(&path, Some(&["current".into()]), None, None).unwrap_err();
        assert!(missing.to_string().contains("not in this log"));
        assert!(LogOptions::default().with_channels(&["torque".into()]).is_err());
        std::fs::remove_file(&path).ok();
    }

    #[test]
    fn foreign_and_truncated_files() {
        let path = temp("foreign");
        std::fs::write(&path, b"hello, not mcap").unwrap();
        assert!(read_log(&path, None, None, None).unwrap_err().to_string().contains("not an MCAP file"));
        let path = temp("truncated");
        let mut writer = LogWriter::create(&path, "", &BTreeMap::new(), LogOptions { flush_period: 0.2, ..Default::default() }).unwrap();
        writer.append(&columns(3000, 0)).unwrap();
        writer.finish().unwrap();
        let bytes = std::fs::read(&path).unwrap();
        for cut in [bytes.len() / 3, bytes.len() / 2, bytes.len() - 7] {
            std::fs::write(&path, &bytes[..cut]).unwrap();
            match read_log(&path, None, None, None) {
                Ok(read) => {
                    assert!(read.columns[0].1.len() <= 3000);
                    assert!(read.warning.is_some() || read.columns[0].1.len() == 3000);
                }
                Err(e) => assert!(e.to_string().contains("log file")),
            }
        }
        std::fs::remove_file(&path).ok();
    }
}
