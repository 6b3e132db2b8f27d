//! Conversions the bindings share: input arrays to checked slices, sensor and log arguments to
//! their core configurations, and result columns to a dict of float64 arrays.

use std::collections::BTreeMap;

use numpy::{PyArray1, PyReadonlyArray1};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::error::{check_finite, EmbError, Result};
use crate::io::mcap::{LogOptions, LogWriter};
use crate::io::schema::LogLayout;
use crate::sim::sensors::{SensorConfig, SpeedSensor};

/// A contiguous 1-D float64 array as a slice of finite values, or an error naming `name`.
pub fn slice<'a>(name: &'static str, a: &'a PyReadonlyArray1<'_, f64>) -> Result<&'a [f64]> {
    let s = a.as_slice().map_err(|_| EmbError::InvalidInput {
        name,
        reason: "must be a contiguous 1-D float64 array".into(),
    })?;
    check_finite(name, s)?;
    Ok(s)
}

/// An error naming `names[1]` unless `a` and `b` have the same length.
pub fn same_length(names: [&'static str; 2], a: &[f64], b: &[f64]) -> Result<()> {
    if a.len() != b.len() {
        return Err(EmbError::InvalidInput {
            name: names[1],
            reason: format!("has {} elements but {} has {}", b.len(), names[0], a.len()),
        });
    }
    Ok(())
}

/// The load cell and speed measurement from the bindings' sensor arguments (no encoder
/// resolution: the true speed).
pub fn sensor_config(
    force_noise_std: f64,
    force_quantum: f64,
    counts_per_revolution: Option<f64>,
    speed_noise_std: f64,
    seed: u64,
) -> SensorConfig {
    let speed = match counts_per_revolution {
        None => SpeedSensor::Ideal,
        Some(counts_per_revolution) => SpeedSensor::Differentiated { counts_per_revolution },
    };
    SensorConfig { force_noise_std, force_quantum, speed, speed_noise_std, seed }
}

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

/// Named columns as a dict of float64 arrays.
pub fn columns_dict<'py, N: AsRef<str>>(py: Python<'py>, columns: impl IntoIterator<Item = (N, Vec<f64>)>) -> PyResult<Bound<'py, PyDict>> {
    let out = PyDict::new(py);
    for (name, column) in columns {
        out.set_item(name.as_ref(), PyArray1::from_vec(py, column))?;
    }
    Ok(out)
}
