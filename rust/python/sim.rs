//! The loop engine (`crate::sim`) from Python: any scheduled run advanced chunk by chunk, each
//! chunk appended to its MCAP log as the run goes, and the closed loop on the rig.

use std::collections::BTreeMap;

use pyo3::prelude::*;
use pyo3::types::PyDict;

use super::control::controller::PyController;
use super::control::reference_from;
use super::convert::columns_dict;
use super::errors::{guarded, guarded_polled, Interrupted};
use super::io::LogArguments;
use super::params::params_from;
use super::plant::model_kind;
use crate::io::mcap::LogWriter;
use crate::io::schema::CLOSED_LOOP;
use crate::plant::open_loop::Plant;
use crate::sim::closed_loop::{ClosedLoop, LoopTiming};
use crate::sim::schedule::{Scheduler, System};
use crate::sim::sensors::{SensorConfig, SpeedSensor};

/// `embcore.control.Sensors`, read by attribute: the clamp-force loop's load cell and speed
/// measurement (no encoder resolution: the true speed).
#[derive(FromPyObject)]
pub struct SensorsArg {
    force_noise_std: f64,
    force_quantum: f64,
    counts_per_revolution: Option<f64>,
    speed_noise_std: f64,
    seed: u64,
}

impl SensorsArg {
    pub fn config(&self) -> SensorConfig {
        let speed = match self.counts_per_revolution {
            None => SpeedSensor::Ideal,
            Some(counts_per_revolution) => SpeedSensor::Differentiated { counts_per_revolution },
        };
        SensorConfig {
            force_noise_std: self.force_noise_std,
            force_quantum: self.force_quantum,
            speed,
            speed_noise_std: self.speed_noise_std,
            seed: self.seed,
        }
    }
}

/// A scheduled run advanced chunk by chunk from Python; with a log, each chunk's rows are
/// appended to it as the run goes. Every run class of the bindings wraps one.
pub struct Chunked<S: System> {
    pub run: Scheduler<S>,
    log: Option<LogWriter>,
    interrupted: Interrupted,
}

impl<S: System + Send> Chunked<S>
where
    S::Task: Send + Sync,
{
    pub fn new(system: S, log: Option<LogWriter>) -> Self {
        Self { run: Scheduler::new(system), log, interrupted: Interrupted::default() }
    }

    /// Advance `duration` [s]: this chunk's rows as float64 columns, logged; with `final_row`,
    /// also the row of the state at the chunk's end (not logged).
    pub fn advance<'py>(&mut self, py: Python<'py>, duration: f64, final_row: bool) -> PyResult<Bound<'py, PyDict>> {
        self.interrupted.check()?;
        let (run, log) = (&mut self.run, &mut self.log);
        let columns = self.interrupted.note(py, guarded_polled(py, |poll| {
            let mut out = run.chunk(duration, poll)?;
            if let Some(log) = log.as_mut() {
                log.append_columns(&out.slices())?;
            }
            if final_row {
                run.record_now(&mut out)?;
            }
            Ok(out)
        }))?;
        columns_dict(py, columns.into_named())
    }

    /// Complete the log (remaining rows, summary); idempotent. The run can no longer log.
    pub fn finish(&mut self, py: Python<'_>) -> PyResult<()> {
        let log = &mut self.log;
        py.detach(|| guarded(|| log.as_mut().map_or(Ok(()), |l| l.finish())))
    }

    /// Rows handed to the log so far.
    pub fn logged_rows(&self) -> u64 {
        self.log.as_ref().map_or(0, |l| l.rows())
    }
}

/// The methods every run class shares — `advance`, `finish`, `time`, `logged_rows` — for a
/// pyclass holding its run in a `chunked: Chunked<_>` field.
macro_rules! chunked_run_methods {
    ($class:ty) => {
        #[pymethods]
        impl $class {
            /// Advance `duration` [s] (a whole number of base periods); returns this chunk's rows
            /// as float64 columns. With `final_row`, also the state at the end of the chunk (not
            /// logged).
            #[pyo3(signature = (duration, final_row=false))]
            fn advance<'py>(&mut self, py: Python<'py>, duration: f64, final_row: bool) -> PyResult<Bound<'py, PyDict>> {
                self.chunked.advance(py, duration, final_row)
            }

            /// Complete the log (remaining rows, summary); idempotent. The run can no longer log.
            fn finish(&mut self, py: Python<'_>) -> PyResult<()> {
                self.chunked.finish(py)
            }

            /// Simulated time so far [s].
            #[getter]
            fn time(&self) -> f64 {
                self.chunked.run.time()
            }

            /// Rows handed to the log so far.
            #[getter]
            fn logged_rows(&self) -> u64 {
                self.chunked.logged_rows()
            }
        }
    };
}
pub(super) use chunked_run_methods;

/// A closed loop advanced chunk by chunk; each chunk's rows are returned and, with a log path,
/// appended to the MCAP log as the run goes.
#[pyclass(module = "embcore._core", name = "ClosedLoopRun")]
pub struct PyClosedLoopRun {
    chunked: Chunked<ClosedLoop>,
}
#[pymethods]
impl PyClosedLoopRun {
    #[new]
    #[pyo3(signature = (params, controller, reference, sensors, *, model="full", friction="karnopp", substeps=1,
        integrator="auto", x0=None, control_period=1e-3, reference_period=1e-3, record_period=1e-3, log_path=None,
        scenario="", metadata=None, rows_per_block=500, preview_every=10, flush_period=1.0, channels=None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        params: &Bound<'_, PyAny>,
        controller: &PyController,
        reference: &Bound<'_, PyDict>,
        sensors: SensorsArg,
        model: &str,
        friction: &str,
        substeps: usize,
        integrator: &str,
        x0: Option<Vec<f64>>,
        control_period: f64,
        reference_period: f64,
        record_period: f64,
        log_path: Option<String>,
        scenario: &str,
        metadata: Option<BTreeMap<String, String>>,
        rows_per_block: usize,
        preview_every: usize,
        flush_period: f64,
        channels: Option<Vec<String>>,
    ) -> PyResult<Self> {
        let p = params_from(params)?;
        let kind = model_kind(model, friction, "euler", substeps, integrator, None)?;
        let profile = reference_from(reference)?;
        let x0 = x0.unwrap_or_else(|| vec![0.0, 0.0]);
        let sensors = sensors.config();
        let controller = controller.inner.clone();
        guarded(|| {
            let plant = Plant::new(p, kind, &x0)?;
            let timing = LoopTiming::from_periods(p.current_loop_period, control_period, reference_period, record_period)?;
            let closed_loop = ClosedLoop::new(plant, controller, profile, sensors, timing)?;
            let log = LogArguments { path: log_path, scenario, metadata, rows_per_block, preview_every, flush_period, channels }
                .open(CLOSED_LOOP)?;
            Ok(Self { chunked: Chunked::new(closed_loop, log) })
        })
    }
}

chunked_run_methods!(PyClosedLoopRun);
