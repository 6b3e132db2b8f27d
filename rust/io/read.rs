//! Reading an embcore log back: its block messages, checked, into columns.
//!
//! [`LogRecords`] hands out the records of the intact prefix in file order, block messages
//! decoded and checked (rows continue where the previous block ended, time finite and never
//! decreasing); [`read_log`] turns that into columns and names what it kept and why when the
//! file is truncated or damaged. `super::recover` rewrites the same prefix as a complete file.

use std::collections::{BTreeMap, HashMap};

use prost::Message;

use super::mcap::BLOCK_TOPIC;
use super::reader::{McapReader, Record};
use super::schema::{ColumnBlock, CLOSED_LOOP, LAYOUTS};
use crate::error::{EmbError, Result};

fn log_error(path: &str, reason: impl std::fmt::Display) -> EmbError {
    EmbError::Log { path: path.into(), reason: reason.to_string() }
}

/// A record of the intact prefix.
pub enum Item {
    /// A block message and its decoded, checked block.
    Block(Record, ColumnBlock),
    /// Any other record (schemas, channels, previews, attachments, metadata).
    Other(Record),
}

/// The records of an embcore log up to its end or its first damage.
pub struct LogRecords {
    reader: McapReader,
    topics: HashMap<u16, String>,
    rows: u64,
    blocks: u64,
    last_time: f64,
    /// The channel names of the first block: every later block must carry the same.
    channels: Vec<String>,
    problem: Option<String>,
}

impl LogRecords {
    pub fn open(path: &str) -> Result<Self> {
        Ok(Self {
            reader: McapReader::open(path)?,
            topics: HashMap::new(),
            rows: 0,
            blocks: 0,
            last_time: f64::NEG_INFINITY,
            channels: Vec::new(),
            problem: None,
        })
    }

    /// The next record of the intact prefix; `None` at the end or the first damage.
    pub fn next_item(&mut self) -> Option<Item> {
        if self.problem.is_some() {
            return None;
        }
        let record = self.reader.next_record()?;
        match &record {
            Record::Channel { id, topic, .. } => {
                self.topics.insert(*id, topic.clone());
            }
            Record::Message { channel_id, data, .. } => {
                let Some(topic) = self.topics.get(channel_id) else {
                    self.problem = Some(format!("has a message on channel {channel_id}, which no channel record defines"));
                    return None;
                };
                if topic == BLOCK_TOPIC {
                    return match self.check_block(data) {
                        Ok(block) => Some(Item::Block(record, block)),
                        Err(reason) => {
                            self.problem = Some(reason);
                            None
                        }
                    };
                }
            }
            _ => {}
        }
        Some(Item::Other(record))
    }

    fn check_block(&mut self, data: &[u8]) -> std::result::Result<ColumnBlock, String> {
        let k = self.blocks;
        let block = ColumnBlock::decode(data).map_err(|e| format!("has a block {k} that does not decode as embcore.ColumnBlock: {e}"))?;
        if block.first_row != self.rows {
            return Err(format!("has block {k} starting at row {}, expected {} (a block is missing)", block.first_row, self.rows));
        }
        let time = block.columns.iter().find(|c| c.name == "time").ok_or_else(|| format!("has block {k} without a time column"))?;
        let rows = time.values.len();
        if rows == 0 || block.columns.iter().any(|c| c.values.len() != rows) {
            return Err(format!("has block {k} with empty columns or columns of different lengths"));
        }
        let names: Vec<String> = block.columns.iter().map(|c| c.name.clone()).collect();
        if k == 0 {
            self.channels = names;
        } else if names != self.channels {
            return Err(format!("has block {k} with channels {names:?}, not the first block's {:?}", self.channels));
        }
        let mut last = self.last_time;
        for (i, &t) in time.values.iter().enumerate() {
            if !t.is_finite() || t < last {
                let what = if t.is_finite() { "decreasing" } else { "non-finite" };
                return Err(format!("has time {t} at row {} ({what}; times must be finite and never decrease)", self.rows + i as u64));
            }
            last = t;
        }
        self.last_time = last;
        self.rows += rows as u64;
        self.blocks += 1;
        Ok(block)
    }

    /// Rows of the blocks handed out so far.
    pub fn rows(&self) -> u64 {
        self.rows
    }

    /// Why the prefix ended early, once [`Self::next_item`] returned `None`; `None` for a
    /// complete, intact file.
    pub fn problem(&self) -> Option<&str> {
        self.problem.as_deref().or(self.reader.problem())
    }

    /// The warning for a truncated or damaged log: what was kept and why.
    pub fn warning(&self, path: &str) -> Option<String> {
        let problem = self.problem()?;
        let kept = if self.rows == 0 { "0 rows".to_string() } else { format!("{} rows, t ≤ {} s", self.rows, self.last_time) };
        Some(format!(
            "`{path}` {problem}; read the intact prefix: {kept} (`embcore log recover` rewrites it as a complete log)"
        ))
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
/// rows with start ≤ time ≤ end. A truncated or damaged file gives its intact prefix and a
/// warning; no row of a damaged chunk is ever returned.
pub fn read_log(path: &str, channels: Option<&[String]>, start: Option<f64>, end: Option<f64>) -> Result<LogContents> {
    let mut records = LogRecords::open(path)?;
    let (lo, hi) = (start.unwrap_or(f64::NEG_INFINITY), end.unwrap_or(f64::INFINITY));
    let mut contents = LogContents::default();
    let mut selected: Option<Vec<&'static str>> = None;
    while let Some(item) = records.next_item() {
        match item {
            Item::Other(Record::Metadata { name, metadata }) if name == "embcore" => contents.metadata = metadata,
            Item::Other(Record::Attachment { name, data, .. }) if name == "scenario.toml" => {
                contents.scenario = Some(String::from_utf8_lossy(&data).into_owned());
            }
            Item::Other(_) => {}
            Item::Block(_, block) => {
                let names = match &selected {
                    Some(names) => names,
                    None => selected.insert(select(path, channels, Some(&block))?),
                };
                append_block(path, block, names, &mut contents.columns, lo, hi)?;
            }
        }
    }
    contents.warning = records.warning(path);
    if selected.is_none() {
        if contents.warning.is_none() {
            return Err(log_error(path, format!("no embcore block messages on {BLOCK_TOPIC}: not an embcore log")));
        }
        contents.columns = select(path, channels, None)?.iter().map(|n| (n.to_string(), Vec::new())).collect();
    }
    Ok(contents)
}

/// The columns to read: `channels` (time first) or all the log holds, checked against the
/// layout of the first block (any layout when there is none).
fn select(path: &str, channels: Option<&[String]>, first: Option<&ColumnBlock>) -> Result<Vec<&'static str>> {
    let logged: Vec<&'static str> = match first {
        Some(block) => {
            let layout = LAYOUTS
                .iter()
                .find(|l| block.columns.iter().all(|c| l.channels.contains(&c.name.as_str())))
                .ok_or_else(|| log_error(path, "the block columns match no embcore layout: not an embcore log"))?;
            layout.channels.iter().copied().filter(|n| block.columns.iter().any(|c| c.name == *n)).collect()
        }
        None => LAYOUTS.iter().flat_map(|l| l.channels.iter().copied()).collect(),
    };
    let Some(names) = channels else {
        return Ok(if first.is_some() { logged } else { CLOSED_LOOP.channels.to_vec() });
    };
    let mut out = vec!["time"];
    for name in names {
        let known = LAYOUTS
            .iter()
            .flat_map(|l| l.channels.iter())
            .find(|c| **c == name.as_str())
            .ok_or_else(|| log_error(path, format!("unknown channel {name:?}; allowed: {}", logged.join(", "))))?;
        if !logged.contains(known) {
            return Err(log_error(path, format!("channel {name:?} is not in this log; it holds: {}", logged.join(", "))));
        }
        if !out.contains(known) {
            out.push(known);
        }
    }
    Ok(out)
}

/// Append the rows of `block` with lo ≤ time ≤ hi to `columns` (created on the first block).
fn append_block(
    path: &str,
    block: ColumnBlock,
    names: &[&'static str],
    columns: &mut Vec<(String, Vec<f64>)>,
    lo: f64,
    hi: f64,
) -> Result<()> {
    if columns.is_empty() {
        columns.extend(names.iter().map(|n| (n.to_string(), Vec::new())));
    }
    let mut block_columns = block.columns;
    let time = &block_columns.iter().find(|c| c.name == "time").expect("checked by LogRecords").values;
    let whole = time.first().is_some_and(|t| *t >= lo) && time.last().is_some_and(|t| *t <= hi);
    let keep: Vec<bool> = if whole { Vec::new() } else { time.iter().map(|t| *t >= lo && *t <= hi).collect() };
    for (name, out) in columns.iter_mut() {
        let column = block_columns
            .iter_mut()
            .find(|c| c.name == *name)
            .ok_or_else(|| log_error(path, format!("channel {name:?} is not in every block of this log")))?;
        if whole {
            out.append(&mut column.values);
        } else {
            out.extend(column.values.iter().zip(&keep).filter(|(_, k)| **k).map(|(v, _)| *v));
        }
    }
    Ok(())
}
