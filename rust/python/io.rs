//! Run logs (`crate::io`): where and how a run logs, and reading and recovering MCAP logs.

use std::collections::BTreeMap;

use pyo3::prelude::*;
use pyo3::types::PyDict;

use super::convert::columns_dict;
use super::errors::guarded;
use crate::error::Result;
use crate::io::mcap::{LogOptions, LogWriter};
use crate::io::read::read_log as read_mcap;
use crate::io::recover::recover_log as recover;
use crate::io::schema::LogLayout;

/// Where and how a run logs (the bindings' log arguments).
pub struct LogArguments<'a> {
    pub path: Option<String>,
    pub scenario: &'a str,
    pub metadata: Option<BTreeMap<String, String>>,
    pub rows_per_block: usize,
    pub preview_every: usize,
    pub flush_period: f64,
    pub channels: Option<Vec<String>>,
}

impl LogArguments<'_> {
    /// The MCAP log with `layout` (None without a path).
    pub fn open(self, layout: LogLayout) -> Result<Option<LogWriter>> {
        let mut options = LogOptions {
            rows_per_block: self.rows_per_block,
            preview_every: self.preview_every,
            flush_period: self.flush_period,
            ..LogOptions::default()
        };
        if let Some(names) = &self.channels {
            options = options.with_channels(names)?;
        }
        match self.path {
            Some(path) => Ok(Some(LogWriter::create_with_layout(&path, self.scenario, &self.metadata.unwrap_or_default(), options, layout)?)),
            None => Ok(None),
        }
    }
}

/// Read an embcore MCAP log: (columns, warning or None, metadata, scenario text or None).
#[pyfunction]
#[pyo3(signature = (path, channels=None, start=None, end=None))]
#[allow(clippy::type_complexity)]
pub fn read_log<'py>(
    py: Python<'py>,
    path: &str,
    channels: Option<Vec<String>>,
    start: Option<f64>,
    end: Option<f64>,
) -> PyResult<(Bound<'py, PyDict>, Option<String>, BTreeMap<String, String>, Option<String>)> {
    let contents = py.detach(|| guarded(|| read_mcap(path, channels.as_deref(), start, end)))?;
    Ok((columns_dict(py, contents.columns)?, contents.warning, contents.metadata, contents.scenario))
}

/// Rewrite the intact prefix of the log `src` as the complete new log `dst`:
/// (rows, messages, why the source ended early or None).
#[pyfunction]
pub fn recover_log(py: Python<'_>, src: &str, dst: &str) -> PyResult<(u64, u64, Option<String>)> {
    let recovered = py.detach(|| guarded(|| recover(src, dst)))?;
    Ok((recovered.rows, recovered.messages, recovered.problem))
}
