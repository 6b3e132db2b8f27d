//! Bindings of the explicit-MPC table (`crate::control::mpc::table`, `lookup`, `export_c`): axes,
//! layouts, tables (built through the one build engine from the analytic law, the NMPC or a
//! Python callable; from values; file I/O, lookup, C export) and the lookup controller.

use std::collections::BTreeMap;
use std::sync::Arc;

use numpy::{PyArray1, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyString};

use super::nmpc::settings_from as mpc_settings_from;
use crate::control::controller::Controller;
use crate::control::mpc::analytic::ProportionalLaw;
use crate::control::mpc::export_c::write_c;
use crate::control::mpc::lookup::{Interpolation, LookupController};
use crate::control::mpc::nmpc_law::NmpcLaw;
use crate::control::mpc::table::{
    Axis, BuildOutcome, LayoutKind, Setting, Storage, Table, TableInfo, TableLayout, FORMAT_VERSION, INPUTS,
};
use crate::error::check_finite;
use crate::python::control::controller::PyController;
use crate::python::errors::{guarded, InputError};
use crate::python::params::params_from;

/// One table axis: strictly increasing knots.
#[pyclass(module = "embcore._core", name = "TableAxis", frozen)]
pub struct PyTableAxis {
    inner: Axis,
}

#[pymethods]
impl PyTableAxis {
    #[new]
    fn new(knots: Vec<f64>) -> PyResult<Self> {
        Ok(Self { inner: guarded(|| Axis::new(knots))? })
    }

    #[staticmethod]
    fn uniform(lo: f64, hi: f64, points: usize) -> PyResult<Self> {
        Ok(Self { inner: guarded(|| Axis::uniform(lo, hi, points))? })
    }

    #[staticmethod]
    fn dense_near_zero(lo: f64, hi: f64, points: usize, spacing_at_zero: f64) -> PyResult<Self> {
        Ok(Self { inner: guarded(|| Axis::dense_near_zero(lo, hi, points, spacing_at_zero))? })
    }

    #[staticmethod]
    fn graded(lo: f64, hi: f64, points: usize, spacing_at_lo: f64) -> PyResult<Self> {
        Ok(Self { inner: guarded(|| Axis::graded(lo, hi, points, spacing_at_lo))? })
    }

    #[getter]
    fn knots<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.inner.knots())
    }

    /// (smallest, largest) knot spacing.
    fn spacing_range(&self) -> (f64, f64) {
        self.inner.spacing_range()
    }

    fn __len__(&self) -> usize {
        self.inner.len()
    }
}

fn layout_kind(kind: &str) -> PyResult<LayoutKind> {
    match kind {
        "thesis" => Ok(LayoutKind::Thesis),
        "force_error" => Ok(LayoutKind::ForceError),
        "error_at_force" => Ok(LayoutKind::ErrorAtForce),
        other => Err(InputError::new_err(format!("layout kind = {other:?}; allowed \"thesis\", \"force_error\" or \"error_at_force\""))),
    }
}

fn interpolation(mode: &str) -> PyResult<Interpolation> {
    Interpolation::from_name(mode)
        .ok_or_else(|| InputError::new_err(format!("mode = {mode:?}; allowed \"linear\" or \"nearest\"")))
}

fn storage(name: &str) -> PyResult<Storage> {
    Storage::from_name(name).ok_or_else(|| InputError::new_err(format!("storage = {name:?}; allowed \"f64\", \"f32\" or \"i16\"")))
}

/// A (m, 4) C-contiguous float64 array as a flat slice.
fn rows<'a>(name: &str, queries: &'a PyReadonlyArray2<'_, f64>) -> PyResult<&'a [f64]> {
    if queries.shape()[1] != INPUTS {
        return Err(InputError::new_err(format!("input `{name}` has shape {:?}; allowed (m, 4)", queries.shape())));
    }
    queries
        .as_slice()
        .map_err(|_| InputError::new_err(format!("input `{name}` must be a C-contiguous (m, 4) float64 array")))
}

/// Four axes and what the second one tabulates.
#[pyclass(module = "embcore._core", name = "TableLayout", frozen)]
pub struct PyTableLayout {
    inner: TableLayout,
}

#[pymethods]
impl PyTableLayout {
    #[new]
    fn new(kind: &str, axes: Vec<PyRef<'_, PyTableAxis>>) -> PyResult<Self> {
        let kind = layout_kind(kind)?;
        if axes.len() != INPUTS {
            return Err(InputError::new_err(format!("a table layout needs 4 axes, got {}", axes.len())));
        }
        let axes: [Axis; INPUTS] = std::array::from_fn(|i| axes[i].inner.clone());
        Ok(Self { inner: guarded(|| TableLayout::new(kind, axes))? })
    }

    #[staticmethod]
    fn thesis() -> Self {
        Self { inner: TableLayout::thesis() }
    }

    #[getter]
    fn kind(&self) -> &'static str {
        self.inner.kind().name()
    }

    #[getter]
    fn axis_names(&self) -> Vec<&'static str> {
        self.inner.kind().axis_names().to_vec()
    }

    #[getter]
    fn axes(&self) -> Vec<PyTableAxis> {
        self.inner.axes().iter().map(|a| PyTableAxis { inner: a.clone() }).collect()
    }

    #[getter]
    fn shape(&self) -> [usize; INPUTS] {
        self.inner.shape()
    }

    #[getter]
    fn points(&self) -> usize {
        self.inner.points()
    }

    /// Physical inputs (Fcl_r, Fcl, omega, Tm_prev) of grid points start .. start + count, (count, 4).
    fn grid_points<'py>(&self, py: Python<'py>, start: usize, count: usize) -> PyResult<Bound<'py, PyAny>> {
        let layout = &self.inner;
        let points = py.detach(|| {
            guarded(|| {
                let mut out = vec![[0.0; INPUTS]; count];
                layout.grid_points(start, &mut out)?;
                Ok(out.into_flattened())
            })
        })?;
        Ok(PyArray1::from_vec(py, points).reshape([count, INPUTS])?.into_any())
    }

    /// Table coordinates of physical queries (m, 4).
    fn coordinates<'py>(&self, py: Python<'py>, queries: PyReadonlyArray2<'py, f64>) -> PyResult<Bound<'py, PyAny>> {
        let flat = rows("queries", &queries)?;
        let out: Vec<f64> = flat.chunks_exact(INPUTS).flat_map(|q| self.inner.coordinates([q[0], q[1], q[2], q[3]])).collect();
        Ok(PyArray1::from_vec(py, out).reshape([flat.len() / INPUTS, INPUTS])?.into_any())
    }
}

fn settings_from(settings: Option<&Bound<'_, PyDict>>) -> PyResult<BTreeMap<String, Setting>> {
    let mut out = BTreeMap::new();
    let Some(settings) = settings else { return Ok(out) };
    for (key, value) in settings.iter() {
        let key: String = key.extract().map_err(|_| InputError::new_err("settings keys must be strings"))?;
        let setting = if value.is_instance_of::<PyString>() {
            Setting::Text(value.extract()?)
        } else if value.is_instance_of::<PyBool>() {
            return Err(InputError::new_err(format!("setting {key:?} is a bool; allowed a float or a string")));
        } else {
            Setting::Number(
                value
                    .extract::<f64>()
                    .map_err(|_| InputError::new_err(format!("setting {key:?} must be a float or a string")))?,
            )
        };
        out.insert(key, setting);
    }
    Ok(out)
}

/// Build a table through the one build engine (`Table::try_build_monitored`) on `threads` cores
/// (0: all) with the GIL released; the calling thread, one of them, calls `progress(done, total)`
/// after each of its chunks and checks for Ctrl-C, which stops the workers after their current chunk and raises
/// KeyboardInterrupt. `law(start, inputs, out)` evaluates the chunk starting at grid point
/// `start`; an error it returns (a Python law raising) stops the build and is raised, the first
/// failing chunk's in grid order. Every table built from a law comes through here: the analytic
/// law, the NMPC and Python callables.
fn build_through_engine<L>(
    py: Python<'_>,
    layout: TableLayout,
    info: TableInfo,
    law: L,
    chunk: usize,
    threads: usize,
    progress: Option<Py<PyAny>>,
) -> PyResult<Table>
where
    L: Fn(usize, &[[f64; INPUTS]], &mut [f64]) -> PyResult<()> + Sync + Send,
{
    let threads = if threads == 0 { std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1) } else { threads };
    let mut failure: Option<PyErr> = None;
    let built = py.detach(|| {
        guarded(|| {
            Table::try_build_monitored(layout, info, law, chunk, threads, |done, total| {
                Python::attach(|py| {
                    let result = py.check_signals().and_then(|()| match &progress {
                        Some(callback) => callback.call1(py, (done, total)).map(|_| ()),
                        None => Ok(()),
                    });
                    match result {
                        Ok(()) => true,
                        Err(e) => {
                            failure = Some(e);
                            false
                        }
                    }
                })
            })
        })
    });
    if let Some(e) = failure {
        return Err(e);
    }
    match built? {
        BuildOutcome::Built(table) => Ok(table),
        BuildOutcome::Cancelled => Err(pyo3::exceptions::PyKeyboardInterrupt::new_err("table build cancelled")),
        BuildOutcome::LawFailed(e) => Err(e),
    }
}

/// A Python law's values for one chunk: `law(start, inputs)` with `inputs` the (m, 4) float64
/// physical inputs of grid points start .. start + m must return a C-contiguous float64 array of
/// m values. The thread takes the GIL for the call (a law that releases it while it works runs in
/// parallel).
fn call_python_law(law: &Py<PyAny>, start: usize, inputs: &[[f64; INPUTS]], out: &mut [f64]) -> PyResult<()> {
    Python::attach(|py| {
        let points = PyArray1::from_slice(py, inputs.as_flattened()).reshape([inputs.len(), INPUTS])?;
        let returned = law.call1(py, (start, points))?;
        let values = returned.extract::<PyReadonlyArray1<'_, f64>>(py)?;
        let values = values
            .as_slice()
            .map_err(|_| InputError::new_err("the law must return a contiguous 1-D float64 array"))?;
        if values.len() != out.len() {
            return Err(InputError::new_err(format!("the law returned {} values for {} points", values.len(), out.len())));
        }
        out.copy_from_slice(values);
        Ok(())
    })
}

/// An explicit-MPC table (values ΔTm [N·m] over a layout, with metadata).
#[pyclass(module = "embcore._core", name = "MpcTable", frozen)]
pub struct PyMpcTable {
    inner: Arc<Table>,
}

#[pymethods]
impl PyMpcTable {
    /// A table from row-major values (one per grid point, finite), stored as `storage`.
    #[staticmethod]
    #[pyo3(signature = (layout, values, storage="f64", parameter_hash=0, settings=None, creator=None))]
    fn from_values(
        py: Python<'_>,
        layout: &PyTableLayout,
        values: PyReadonlyArray1<'_, f64>,
        storage: &str,
        parameter_hash: u64,
        settings: Option<&Bound<'_, PyDict>>,
        creator: Option<String>,
    ) -> PyResult<Self> {
        let storage = self::storage(storage)?;
        let mut info = TableInfo::now(parameter_hash, settings_from(settings)?);
        if let Some(creator) = creator {
            info.creator = creator;
        }
        let values = values.as_slice().map_err(|_| InputError::new_err("input `values` must be a contiguous 1-D float64 array"))?;
        let layout = layout.inner.clone();
        let table = py.detach(|| guarded(|| Table::from_values(layout, values, storage, info)))?;
        Ok(Self { inner: Arc::new(table) })
    }

    /// Build from the analytic rate-limited PD law (`mpc::analytic`) in Rust, on `threads`
    /// threads (0: all cores), calling `progress(done, total)` as chunks complete (Ctrl-C
    /// stops the build with KeyboardInterrupt): for tests and build-throughput benchmarks.
    #[staticmethod]
    #[pyo3(signature = (layout, force_gain, load_gain, speed_gain, max_step, torque_limit, chunk=4096, threads=0, parameter_hash=0, settings=None, progress=None))]
    #[allow(clippy::too_many_arguments)]
    fn build_proportional(
        py: Python<'_>,
        layout: &PyTableLayout,
        force_gain: f64,
        load_gain: f64,
        speed_gain: f64,
        max_step: f64,
        torque_limit: f64,
        chunk: usize,
        threads: usize,
        parameter_hash: u64,
        settings: Option<&Bound<'_, PyDict>>,
        progress: Option<Py<PyAny>>,
    ) -> PyResult<Self> {
        let law = guarded(|| ProportionalLaw::new(force_gain, load_gain, speed_gain, max_step, torque_limit))?;
        let info = TableInfo::now(parameter_hash, settings_from(settings)?);
        let evaluate = |_: usize, q: &[[f64; INPUTS]], out: &mut [f64]| {
            law.evaluate(q, out);
            Ok(())
        };
        let table = build_through_engine(py, layout.inner.clone(), info, evaluate, chunk, threads, progress)?;
        Ok(Self { inner: Arc::new(table) })
    }

    /// Build from the NMPC (`mpc::nmpc_law`): Problem 5.3 solved from cold at every grid point,
    /// on `threads` threads (0: all cores), with progress and Ctrl-C as `build_proportional`.
    #[staticmethod]
    #[pyo3(signature = (layout, params, mpc_settings, chunk=256, threads=0, parameter_hash=0, settings=None, progress=None))]
    #[allow(clippy::too_many_arguments)]
    fn build_nmpc(
        py: Python<'_>,
        layout: &PyTableLayout,
        params: &Bound<'_, PyAny>,
        mpc_settings: &Bound<'_, PyAny>,
        chunk: usize,
        threads: usize,
        parameter_hash: u64,
        settings: Option<&Bound<'_, PyDict>>,
        progress: Option<Py<PyAny>>,
    ) -> PyResult<Self> {
        let (params, mpc_settings) = (params_from(params)?, mpc_settings_from(mpc_settings)?);
        let law = guarded(|| NmpcLaw::new(params, mpc_settings))?;
        let info = TableInfo::now(parameter_hash, settings_from(settings)?);
        let evaluate = |_: usize, q: &[[f64; INPUTS]], out: &mut [f64]| {
            law.evaluate(q, out);
            Ok(())
        };
        let table = build_through_engine(py, layout.inner.clone(), info, evaluate, chunk, threads, progress)?;
        Ok(Self { inner: Arc::new(table) })
    }

    /// Build from a Python law `law(start, inputs) -> values` (see `call_python_law`) on `threads`
    /// threads (0: all cores), with progress and Ctrl-C as `build_proportional`; an exception
    /// the law raises stops the build and is raised (the first failing chunk's in grid order).
    #[staticmethod]
    #[pyo3(signature = (layout, law, chunk=4096, threads=0, parameter_hash=0, settings=None, progress=None))]
    #[allow(clippy::too_many_arguments)]
    fn build_callable(
        py: Python<'_>,
        layout: &PyTableLayout,
        law: Py<PyAny>,
        chunk: usize,
        threads: usize,
        parameter_hash: u64,
        settings: Option<&Bound<'_, PyDict>>,
        progress: Option<Py<PyAny>>,
    ) -> PyResult<Self> {
        let info = TableInfo::now(parameter_hash, settings_from(settings)?);
        let evaluate = |start: usize, q: &[[f64; INPUTS]], out: &mut [f64]| call_python_law(&law, start, q, out);
        let table = build_through_engine(py, layout.inner.clone(), info, evaluate, chunk, threads, progress)?;
        Ok(Self { inner: Arc::new(table) })
    }

    /// Read a table file; with `expected_hash`, a different parameter hash is a TableMismatchError.
    #[staticmethod]
    #[pyo3(signature = (path, expected_hash=None))]
    fn load(py: Python<'_>, path: &str, expected_hash: Option<u64>) -> PyResult<Self> {
        let table = py.detach(|| guarded(|| Table::load(path, expected_hash)))?;
        Ok(Self { inner: Arc::new(table) })
    }

    fn save(&self, py: Python<'_>, path: &str) -> PyResult<()> {
        let table = &self.inner;
        py.detach(|| guarded(|| table.save(path)))
    }

    /// The file's bytes.
    fn to_bytes<'py>(&self, py: Python<'py>) -> Bound<'py, pyo3::types::PyBytes> {
        pyo3::types::PyBytes::new(py, &self.inner.to_bytes())
    }

    /// ΔTm [N·m] at physical queries (m, 4) = (Fcl_r, Fcl, omega, Tm_prev); `mode` "linear" or "nearest".
    #[pyo3(signature = (queries, mode="linear"))]
    fn lookup<'py>(&self, py: Python<'py>, queries: PyReadonlyArray2<'py, f64>, mode: &str) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let mode = interpolation(mode)?;
        let flat = rows("queries", &queries)?;
        let table = &self.inner;
        let out = py.detach(|| {
            guarded(|| {
                check_finite("queries", flat)?;
                let mut out = vec![0.0; flat.len() / INPUTS];
                table.lookup_rows(flat, &mut out, mode)?;
                Ok(out)
            })
        })?;
        Ok(PyArray1::from_vec(py, out))
    }

    /// ΔTm at table coordinates (m, 4) (the force error on axis 1 in the force-error layout).
    #[pyo3(signature = (coordinates, mode="linear"))]
    fn lookup_coordinates<'py>(
        &self,
        py: Python<'py>,
        coordinates: PyReadonlyArray2<'py, f64>,
        mode: &str,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let mode = interpolation(mode)?;
        let flat = rows("coordinates", &coordinates)?;
        guarded(|| check_finite("coordinates", flat))?;
        let out: Vec<f64> =
            flat.chunks_exact(INPUTS).map(|c| self.inner.lookup_coordinates([c[0], c[1], c[2], c[3]], mode)).collect();
        Ok(PyArray1::from_vec(py, out))
    }

    /// Mean lookup cost [ns/query] over `repeats` passes through `queries` (m, 4): one call per
    /// query, or the batched path (for benchmarks).
    #[pyo3(signature = (queries, mode="linear", batched=false, repeats=10))]
    fn time_lookup(&self, py: Python<'_>, queries: PyReadonlyArray2<'_, f64>, mode: &str, batched: bool, repeats: usize) -> PyResult<f64> {
        let mode = interpolation(mode)?;
        let flat = rows("queries", &queries)?;
        let table = &self.inner;
        let n = flat.len() / INPUTS;
        py.detach(|| {
            guarded(|| {
                let mut out = vec![0.0; n];
                let start = std::time::Instant::now();
                for _ in 0..repeats {
                    if batched {
                        table.lookup_rows(std::hint::black_box(flat), &mut out, mode)?;
                    } else {
                        for (q, o) in flat.chunks_exact(INPUTS).zip(out.iter_mut()) {
                            *o = table.lookup(std::hint::black_box([q[0], q[1], q[2], q[3]]), mode);
                        }
                    }
                    std::hint::black_box(&out);
                }
                Ok(start.elapsed().as_secs_f64() * 1e9 / (n * repeats).max(1) as f64)
            })
        })
    }

    /// The same table stored as `storage` ("f64", "f32", "i16").
    fn with_storage(&self, storage: &str) -> PyResult<Self> {
        let storage = self::storage(storage)?;
        Ok(Self { inner: Arc::new(self.inner.with_storage(storage)) })
    }

    /// All values as float64 (row-major, flat).
    fn values<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.inner.values().to_f64())
    }

    /// Write NAME.h and NAME.c into `directory`; returns their paths.
    #[pyo3(signature = (directory, name, torque_limit=3.0, mode="linear"))]
    fn export_c(&self, py: Python<'_>, directory: &str, name: &str, torque_limit: f64, mode: &str) -> PyResult<(String, String)> {
        let mode = interpolation(mode)?;
        let table = &self.inner;
        py.detach(|| guarded(|| write_c(table, directory, name, torque_limit, mode)))
    }

    #[getter]
    fn layout(&self) -> PyTableLayout {
        PyTableLayout { inner: self.inner.layout().clone() }
    }

    #[getter]
    fn storage(&self) -> &'static str {
        self.inner.storage().name()
    }

    /// Scale of i16 storage (value = q·scale), 1 for float storage.
    #[getter]
    fn value_scale(&self) -> f64 {
        self.inner.values().scale()
    }

    #[getter]
    fn nbytes(&self) -> usize {
        self.inner.nbytes()
    }

    #[getter]
    fn axes_nbytes(&self) -> usize {
        self.inner.axes_nbytes()
    }

    #[getter]
    fn parameter_hash(&self) -> u64 {
        self.inner.info().parameter_hash
    }

    #[getter]
    fn created_unix_s(&self) -> i64 {
        self.inner.info().created_unix_s
    }

    #[getter]
    fn creator(&self) -> String {
        self.inner.info().creator.clone()
    }

    #[getter]
    fn settings<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let out = PyDict::new(py);
        for (k, v) in &self.inner.info().settings {
            match v {
                Setting::Number(x) => out.set_item(k, *x)?,
                Setting::Text(s) => out.set_item(k, s)?,
            }
        }
        Ok(out)
    }

    #[getter]
    fn format_version(&self) -> u32 {
        FORMAT_VERSION
    }
}

/// The explicit MPC controller (5.43) on `table`: Tm = clip(Tm_prev + ΔTm, ±torque_limit).
#[pyfunction]
#[pyo3(signature = (table, torque_limit=3.0, mode="linear"))]
pub fn explicit_mpc_controller(table: &PyMpcTable, torque_limit: f64, mode: &str) -> PyResult<PyController> {
    let mode = interpolation(mode)?;
    let inner = guarded(|| LookupController::new(table.inner.clone(), mode, torque_limit))?;
    Ok(PyController { inner: Controller::ExplicitMpc(inner) })
}
