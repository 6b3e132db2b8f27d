//! MCAP log writer and reader (zstd-compressed chunks, protobuf messages, see [`super::schema`]).
//!
//! The writer is fed column chunks while the simulation runs and keeps only the rows of one
//! unfinished block in memory, so memory is bounded for any run length. Every `flush_period`
//! of simulated time it closes the current MCAP chunk and flushes the file, so a killed process
//! leaves a file whose chunks up to that point are intact. The reader decodes block messages
//! straight into columns and, on a truncated or damaged tail, returns the intact prefix with a
//! warning.

use std::borrow::Cow;
use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;

use mcap::read::{LinearReader, MessageStream, Options};
use mcap::records::{MessageHeader, Metadata, Record};
use mcap::{Attachment, WriteOptions, Writer};
use prost::Message;

use super::schema::{descriptor_set, encode_sample, Column, ColumnBlock, LogLayout, CLOSED_LOOP, LAYOUTS};
use crate::error::{EmbError, Result};
use crate::sim::ClosedLoopColumns;

pub const BLOCK_TOPIC: &str = "/embcore/blocks";
pub const PREVIEW_TOPIC: &str = "/embcore/preview";
const MAGIC: &[u8] = b"\x89MCAP0\r\n";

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

/// Streams named columns (closed-loop runs, drive cycles: a [`LogLayout`]) into an MCAP file.
pub struct LogWriter {
    path: String,
    writer: Writer<BufWriter<File>>,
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
        let file = File::create(path).map_err(|e| log_error(path, e))?;
        let mut writer = WriteOptions::new()
            .compression(Some(mcap::Compression::Zstd))
            .compression_level(1)
            .chunk_size(Some(4 << 20))
            .profile("")
            .library(concat!("embcore ", env!("CARGO_PKG_VERSION")))
            .create(BufWriter::new(file))
            .map_err(|e| log_error(path, e))?;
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
                self.writer.flush().map_err(|e| self.err(e))?;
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
        self.writer.write_to_known_channel(&header, &block.encode_to_vec()).map_err(|e| self.err(e))?;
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
                self.writer.write_to_known_channel(&header, &self.sample).map_err(|e| log_error(&self.path, e))?;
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
        self.writer.finish().map_err(|e| self.err(e))?;
        Ok(())
    }

    pub fn rows(&self) -> u64 {
        self.rows + self.pending_rows() as u64
    }
}

/// What [`read_log`] recovered.
#[derive(Debug, Clone, Default)]
pub struct LogContents {
    /// (name, values) in channel order.
    pub columns: Vec<(String, Vec<f64>)>,
    /// Set when the file ended early or was damaged after a readable prefix.
    pub warning: Option<String>,
    pub metadata: BTreeMap<String, String>,
    pub scenario: Option<String>,
}

/// Read the block messages of an embcore log into columns.
///
/// `channels` selects columns (all by default; `time` is always included); `start`/`end` keep
/// rows with start ≤ time ≤ end.
pub fn read_log(path: &str, channels: Option<&[String]>, start: Option<f64>, end: Option<f64>) -> Result<LogContents> {
    let bytes = std::fs::read(path).map_err(|e| log_error(path, e))?;
    if bytes.len() < MAGIC.len() || &bytes[..MAGIC.len()] != MAGIC {
        return Err(log_error(path, "not an MCAP file (bad magic bytes)"));
    }
    let logged = logged_channels(&bytes);
    let selected: Vec<&str> = match channels {
        None => logged.clone().unwrap_or_else(|| CLOSED_LOOP.channels.to_vec()),
        Some(names) => {
            let allowed = logged.clone().unwrap_or_else(|| LAYOUTS.iter().flat_map(|l| l.channels.iter().copied()).collect());
            let known_anywhere = |name: &str| LAYOUTS.iter().flat_map(|l| l.channels.iter()).find(|c| **c == name).copied();
            let mut out = vec!["time"];
            for name in names {
                let known = known_anywhere(name.as_str())
                    .ok_or_else(|| log_error(path, format!("unknown channel {name:?}; allowed: {}", allowed.join(", "))))?;
                if !out.contains(&known) {
                    out.push(known);
                }
            }
            out
        }
    };
    let (lo, hi) = (start.unwrap_or(f64::NEG_INFINITY), end.unwrap_or(f64::INFINITY));
    let mut contents = LogContents {
        columns: selected.iter().map(|n| (n.to_string(), Vec::new())).collect(),
        ..Default::default()
    };
    read_records(&bytes, &mut contents);
    let stream = MessageStream::new_with_options(&bytes, Options::IgnoreEndMagic.into())
        .map_err(|e| log_error(path, format!("unreadable MCAP: {e}")))?;
    let mut blocks = 0usize;
    for message in stream {
        let message = match message {
            Ok(m) => m,
            Err(e) => {
                contents.warning = Some(format!(
                    "`{path}` ends early or is damaged ({e}); read the intact prefix of {blocks} blocks"
                ));
                break;
            }
        };
        if message.channel.topic != BLOCK_TOPIC {
            continue;
        }
        let block = ColumnBlock::decode(message.data.as_ref())
            .map_err(|e| log_error(path, format!("block {blocks} does not decode as embcore.ColumnBlock: {e}")))?;
        blocks += 1;
        let time = block
            .columns
            .iter()
            .find(|c| c.name == "time")
            .ok_or_else(|| log_error(path, format!("block {blocks} has no time column")))?;
        let rows = time.values.len();
        let whole = time.values.first().is_some_and(|t| *t >= lo) && time.values.last().is_some_and(|t| *t <= hi);
        let keep: Vec<bool> = if whole { Vec::new() } else { time.values.iter().map(|t| *t >= lo && *t <= hi).collect() };
        let mut columns = block.columns;
        for (name, out) in contents.columns.iter_mut() {
            let column = columns
                .iter_mut()
                .find(|c| c.name == *name)
                .ok_or_else(|| log_error(path, format!("channel {name:?} is not in this log (block {blocks})")))?;
            if column.values.len() != rows {
                return Err(log_error(path, format!("block {blocks}: column {name:?} has a different length")));
            }
            if whole {
                out.append(&mut column.values);
            } else {
                out.extend(column.values.iter().zip(&keep).filter(|(_, k)| **k).map(|(v, _)| *v));
            }
        }
    }
    if blocks == 0 && contents.warning.is_none() {
        return Err(log_error(path, format!("no embcore block messages on {BLOCK_TOPIC}: not an embcore log")));
    }
    Ok(contents)
}

/// The channels of the first block (a log may carry a subset), in its layout's order.
fn logged_channels(bytes: &[u8]) -> Option<Vec<&'static str>> {
    let stream = MessageStream::new_with_options(bytes, Options::IgnoreEndMagic.into()).ok()?;
    for message in stream {
        let message = message.ok()?;
        if message.channel.topic == BLOCK_TOPIC {
            let block = ColumnBlock::decode(message.data.as_ref()).ok()?;
            let has = |c: &&str| block.columns.iter().any(|col| col.name == *c);
            let layout = LAYOUTS.iter().find(|l| block.columns.iter().all(|col| l.channels.contains(&col.name.as_str())))?;
            return Some(layout.channels.iter().copied().filter(has).collect());
        }
    }
    None
}

/// Metadata and the scenario attachment (top-level records; stops quietly at damage).
fn read_records(bytes: &[u8], contents: &mut LogContents) {
    let Ok(reader) = LinearReader::new_with_options(bytes, Options::IgnoreEndMagic.into()) else {
        return;
    };
    for record in reader {
        match record {
            Ok(Record::Metadata(m)) if m.name == "embcore" => contents.metadata = m.metadata,
            Ok(Record::Attachment { header, data, .. }) if header.name == "scenario.toml" => {
                contents.scenario = Some(String::from_utf8_lossy(&data).into_owned());
            }
            Ok(_) => {}
            Err(_) => break,
        }
    }
}

#[cfg(test)]
mod tests {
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
        std::env::temp_dir().join(format!("embcore-{}-{name}.mcap", std::process::id())).to_string_lossy().into()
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
