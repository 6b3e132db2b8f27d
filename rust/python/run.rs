//! A closed-loop run advanced in chunks from Python, optionally streamed to an MCAP log, and
//! the log reader.

use std::collections::BTreeMap;

use pyo3::prelude::*;
use pyo3::types::PyDict;

use super::control::{reference_from, PyController};
use super::convert::{columns_dict, sensor_config, LogArguments};
use super::errors::{guarded, guarded_polled, Interrupted};
use super::params::params_from;
use super::simulate::model_kind;
use crate::io::mcap::LogWriter;
use crate::io::read::read_log as read_mcap;
use crate::io::recover::recover_log as recover;
use crate::io::schema::CLOSED_LOOP;
use crate::plant::open_loop::Plant;
use crate::sim::closed_loop::{ClosedLoop, ClosedLoopColumns, LoopTiming};

/// A closed loop advanced chunk by chunk; each chunk's rows are returned and, with a log path,
/// appended to the MCAP log as the run goes.
#[pyclass(module = "embcore._core", name = "ClosedLoopRun")]
pub struct PyClosedLoopRun {
    closed_loop: ClosedLoop,
    log: Option<LogWriter>,
    interrupted: Interrupted,
}

#[pymethods]
impl PyClosedLoopRun {
    #[new]
    #[pyo3(signature = (params, controller, reference, model="full", friction="karnopp", substeps=1, integrator="auto",
        x0=None, control_period=1e-3, reference_period=1e-3, record_period=1e-3, force_noise_std=0.0,
        force_quantum=0.0, counts_per_revolution=None, speed_noise_std=0.0, seed=0, log_path=None,
        scenario="", metadata=None, rows_per_block=500, preview_every=10, flush_period=1.0, channels=None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        params: &Bound<'_, PyAny>,
        controller: &PyController,
        reference: &Bound<'_, PyDict>,
        model: &str,
        friction: &str,
        substeps: usize,
        integrator: &str,
        x0: Option<Vec<f64>>,
        control_period: f64,
        reference_period: f64,
        record_period: f64,
        force_noise_std: f64,
        force_quantum: f64,
        counts_per_revolution: Option<f64>,
        speed_noise_std: f64,
        seed: u64,
        log_path: Option<String>,
        scenario: &str,
        metadata: Option<BTreeMap<String, String>>,
        rows_per_block: usize,
        preview_every: usize,
        flush_period: f64,
        channels: Option<Vec<String>>,
    ) -> PyResult<Self> {
        let p = params_from(params)?;
        let kind = model_kind(model, friction, "euler", substeps, integrator)?;
        let profile = reference_from(reference)?;
        let x0 = x0.unwrap_or_else(|| vec![0.0, 0.0]);
        let sensors = sensor_config(force_noise_std, force_quantum, counts_per_revolution, speed_noise_std, seed);
        let controller = controller.inner.clone();
        guarded(|| {
            let plant = Plant::new(p, kind, &x0)?;
            let timing = LoopTiming::from_periods(p.current_loop_period, control_period, reference_period, record_period)?;
            let closed_loop = ClosedLoop::new(plant, controller, profile, sensors, timing)?;
            let log = LogArguments { path: log_path, scenario, metadata, rows_per_block, preview_every, flush_period, channels }
                .open(CLOSED_LOOP)?;
            Ok(Self { closed_loop, log, interrupted: Interrupted::default() })
        })
    }

    /// Advance `duration` [s] (a whole number of current-loop periods); returns this chunk's
    /// rows as float64 columns. With `final_row`, also the state at the end of the chunk.
    #[pyo3(signature = (duration, final_row=false))]
    fn advance<'py>(&mut self, py: Python<'py>, duration: f64, final_row: bool) -> PyResult<Bound<'py, PyDict>> {
        self.interrupted.check()?;
        let interrupted = &mut self.interrupted;
        let closed_loop = &mut self.closed_loop;
        let log = &mut self.log;
        let columns = interrupted.note(py, guarded_polled(py, |poll| {
            let periods = closed_loop.periods_in(duration)?;
            let mut out = ClosedLoopColumns::with_capacity(closed_loop.rows_for(periods)?);
            closed_loop.run_polled(periods, &mut out, poll)?;
            if let Some(log) = log.as_mut() {
                log.append(&out)?;
            }
            if final_row {
                closed_loop.record(closed_loop.time(), &mut out);
            }
            Ok(out)
        }))?;
        columns_dict(py, columns.into_named())
    }

    /// Complete the log (remaining rows, summary); idempotent. The run can no longer log.
    fn finish(&mut self, py: Python<'_>) -> PyResult<()> {
        let log = &mut self.log;
        py.detach(|| guarded(|| log.as_mut().map_or(Ok(()), |l| l.finish())))
    }

    /// Simulated time so far [s].
    #[getter]
    fn time(&self) -> f64 {
        self.closed_loop.time()
    }

    /// Rows handed to the log so far.
    #[getter]
    fn logged_rows(&self) -> u64 {
        self.log.as_ref().map_or(0, |l| l.rows())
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
