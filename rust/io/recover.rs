//! Rewriting the intact prefix of a killed or damaged log as a complete MCAP file (summary,
//! indexes), which any MCAP reader and viewer accepts.

use std::borrow::Cow;
use std::io::{BufWriter, Write};

use mcap::records::{MessageHeader, Metadata};
use mcap::Attachment;

use super::mcap::{create_new, write_options};
use super::read::{Item, LogRecords};
use super::reader::Record;
use crate::error::{EmbError, Result};

/// What [`recover_log`] wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct Recovered {
    /// Rows of the block messages written.
    pub rows: u64,
    /// Messages written (blocks and previews).
    pub messages: u64,
    /// Why the source's prefix ended early; `None` if it was complete and intact.
    pub problem: Option<String>,
}

/// Write the intact prefix of the log `src` (schemas, channels, attachments, metadata and every
/// message up to the first damage, exactly as [`super::read::read_log`] reads it) to the new
/// file `dst`, completed with its summary. `dst` must not exist; it is removed again on error,
/// and a source without an intact row is an error.
pub fn recover_log(src: &str, dst: &str) -> Result<Recovered> {
    let mut records = LogRecords::open(src)?;
    let file = create_new(dst)?;
    let written = copy_prefix(&mut records, file, src, dst);
    if written.is_err() {
        std::fs::remove_file(dst).ok();
    }
    let messages = written?;
    Ok(Recovered { rows: records.rows(), messages, problem: records.problem().map(String::from) })
}

fn copy_prefix(records: &mut LogRecords, file: std::fs::File, src: &str, dst: &str) -> Result<u64> {
    let err = |e: mcap::McapError| EmbError::Log { path: dst.into(), reason: e.to_string() };
    let mut writer = write_options().create(BufWriter::new(file)).map_err(err)?;
    let mut messages = 0u64;
    let mut blocks = 0u64;
    while let Some(item) = records.next_item() {
        let record = match item {
            Item::Block(record, _) => {
                blocks += 1;
                record
            }
            Item::Other(record) => record,
        };
        match record {
            Record::Schema { id, name, encoding, data } => writer.add_schema_with_id(id, &name, &encoding, &data).map(drop),
            Record::Channel { id, schema_id, topic, message_encoding, metadata } => {
                writer.add_channel_with_id(id, schema_id, &topic, &message_encoding, &metadata).map(drop)
            }
            Record::Message { channel_id, sequence, log_time, publish_time, data } => {
                messages += 1;
                let header = MessageHeader { channel_id, sequence, log_time, publish_time };
                writer.write_to_known_channel(&header, &data)
            }
            Record::Attachment { log_time, create_time, name, media_type, data } => {
                writer.attach(&Attachment { log_time, create_time, name, media_type, data: Cow::Owned(data) })
            }
            Record::Metadata { name, metadata } => writer.write_metadata(&Metadata { name, metadata }),
        }
        .map_err(err)?;
    }
    if blocks == 0 {
        let reason = match records.problem() {
            Some(problem) => format!("{problem}: no intact rows to recover"),
            None => "no embcore block messages: not an embcore log".into(),
        };
        return Err(EmbError::Log { path: src.into(), reason });
    }
    writer.finish().map_err(err)?;
    writer.into_inner().flush().map_err(|e| EmbError::Log { path: dst.into(), reason: e.to_string() })?;
    Ok(messages)
}
