//! Run logs (`crate::io`): where and how a run logs, and reading and recovering MCAP logs.

use std::collections::BTreeMap;

use numpy::PyReadonlyArray1;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use super::convert::columns_dict;
use super::errors::guarded;
use crate::error::Result;
use crate::io::mcap::{LogOptions, LogWriter};
use crate::io::read::read_log as read_mcap;
use crate::io::recover::recover_log as recover;
use crate::io::schema::{LogLayout, CLOSED_LOOP, DRIVE};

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

/// Write `columns` (name → values, `time` among them, all of one length) as a complete embcore
/// log of the closed-loop layout (or the drive-cycle one with `drive`), the channels not given
/// left out of the blocks (NaN in the preview): returns the rows written. The file must not exist.
#[pyfunction]
#[pyo3(signature = (path, columns, metadata, scenario="", drive=false))]
pub fn write_log(
    py: Python<'_>,
    path: &str,
    columns: BTreeMap<String, PyReadonlyArray1<'_, f64>>,
    metadata: BTreeMap<String, String>,
    scenario: &str,
    drive: bool,
) -> PyResult<u64> {
    let layout = if drive { DRIVE } else { CLOSED_LOOP };
    let given: BTreeMap<String, Vec<f64>> = columns.iter().map(|(k, v)| Ok((k.clone(), v.as_slice()?.to_vec()))).collect::<PyResult<_>>()?;
    py.detach(|| guarded(|| write_columns(path, &given, &metadata, scenario, layout)))
}

fn write_columns(path: &str, given: &BTreeMap<String, Vec<f64>>, metadata: &BTreeMap<String, String>, scenario: &str, layout: LogLayout) -> Result<u64> {
    use crate::error::EmbError;
    let invalid = |reason: String| EmbError::InvalidInput { name: "columns", reason };
    let time = given.get("time").ok_or_else(|| invalid("no `time` column".into()))?;
    let rows = time.len();
    if let Some((name, values)) = given.iter().find(|(_, v)| v.len() != rows) {
        return Err(invalid(format!("{name} has {} rows, time {rows}", values.len())));
    }
    if let Some(name) = given.keys().find(|k| !layout.channels.contains(&k.as_str())) {
        return Err(invalid(format!("unknown channel {name:?}; allowed: {}", layout.channels.join(", "))));
    }
    let names: Vec<String> = given.keys().filter(|k| k.as_str() != "time").cloned().collect();
    let options = LogOptions::default().with_channels(&names)?;
    let missing = vec![f64::NAN; rows];
    let data: Vec<&[f64]> = layout.channels.iter().map(|c| given.get(*c).map_or(missing.as_slice(), |v| v.as_slice())).collect();
    let mut writer = LogWriter::create_with_layout(path, scenario, metadata, options, layout)?;
    const STRIDE: usize = 10_000;
    for start in (0..rows).step_by(STRIDE) {
        let end = (start + STRIDE).min(rows);
        let slices: Vec<&[f64]> = data.iter().map(|c| &c[start..end]).collect();
        writer.append_columns(&slices)?;
    }
    writer.finish()?;
    Ok(writer.rows())
}
