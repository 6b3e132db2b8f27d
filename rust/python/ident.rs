//! Identification kernels: the identification model with its sensitivities, and the extended
//! Kalman filter of the prediction-error method with the gradient of its cost.

use numpy::{PyArray1, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::prelude::*;

use super::errors::{guarded, InputError};
use super::params::params_from;
use crate::ident::design::{Criterion, DesignProblem};
use crate::ident::ekf::{ekf_cost, run_ekf, EkfParameters, EkfProblem};
use crate::ident::model::{identified, parameter_names};
use crate::ident::sensitivity::simulate_with_sensitivities;
use crate::params::EmbParams;

type Arrays<'py> = (Bound<'py, PyAny>, Bound<'py, PyAny>, Bound<'py, PyAny>);

/// The names and values of the identified parameters of `params`' model structure.
#[pyfunction]
pub fn ident_structure(params: &Bound<'_, PyAny>) -> PyResult<(Vec<String>, Vec<f64>)> {
    let p = params_from(params)?;
    Ok((parameter_names(&p), identified(&p)))
}

/// Outputs h̄ (n+1, 2), ∂h̄/∂p̄ (n+1, 2, np) and ∂h̄/∂x0 (n+1, 2, 2) of the identification model.
#[pyfunction]
#[pyo3(signature = (params, p_bar, p_nom, x0, torque, sample_time=1e-3, substeps=4))]
#[allow(clippy::too_many_arguments)]
pub fn ident_sensitivities<'py>(
    py: Python<'py>,
    params: &Bound<'py, PyAny>,
    p_bar: Vec<f64>,
    p_nom: Vec<f64>,
    x0: [f64; 2],
    torque: PyReadonlyArray1<'py, f64>,
    sample_time: f64,
    substeps: usize,
) -> PyResult<Arrays<'py>> {
    let base = params_from(params)?;
    let torque = torque
        .as_slice()
        .map_err(|_| InputError::new_err("input `torque` is invalid: must be a contiguous 1-D float64 array"))?;
    let run = py.detach(|| guarded(|| simulate_with_sensitivities(&base, &p_bar, &p_nom, x0, torque, sample_time, substeps)))?;
    let rows = run.outputs.len();
    let outputs: Vec<f64> = run.outputs.iter().flatten().copied().collect();
    let np = run.parameters;
    let d_x0: Vec<f64> = run.output_initial.iter().flatten().flatten().copied().collect();
    Ok((
        PyArray1::from_vec(py, outputs).reshape([rows, 2])?.into_any(),
        PyArray1::from_vec(py, run.output_parameter).reshape([rows, 2, np])?.into_any(),
        PyArray1::from_vec(py, d_x0).reshape([rows, 2, 2])?.into_any(),
    ))
}

/// The design problem of `embcore.ident.design` (Problem 4.1), read by attribute.
#[derive(FromPyObject)]
pub struct DesignArg<'py> {
    params: Bound<'py, PyAny>,
    p_bar: Vec<f64>,
    p_nom: Vec<f64>,
    hold: usize,
    sample_time: f64,
    noise: [f64; 2],
    criterion: String,
    force_limit: f64,
    speed_limit: f64,
}

/// The experiment-design criterion of the hold `levels` (Problem 4.1) on the model p̄·p_nom
/// (the rest from `params`, eps included): (cost, value, log det M, peak force [N], peak |ω| [rad/s], ∂cost/∂levels or None).
/// With `gradient_step`, the gradient by central differences of that relative step.
#[pyfunction]
#[pyo3(signature = (problem, levels, *, substeps, gradient_step=None))]
pub fn ident_design<'py>(
    py: Python<'py>,
    problem: DesignArg<'py>,
    levels: PyReadonlyArray1<'py, f64>,
    substeps: usize,
    gradient_step: Option<f64>,
) -> PyResult<(f64, f64, f64, f64, f64, Option<Bound<'py, PyAny>>)> {
    let DesignArg { params, p_bar, p_nom, hold, sample_time, noise: output_noise_std, criterion, force_limit, speed_limit } = problem;
    let base = params_from(&params)?;
    let criterion = match criterion.as_str() {
        "D" => Criterion::D,
        "A" => Criterion::A,
        other => return Err(InputError::new_err(format!("input `criterion` = {other:?}; allowed 'D' or 'A'"))),
    };
    let levels = levels
        .as_slice()
        .map_err(|_| InputError::new_err("input `levels` is invalid: must be a contiguous 1-D float64 array"))?;
    let problem = DesignProblem { base, p_bar, p_nom, hold, sample_time, substeps, output_noise_std, criterion, force_limit, speed_limit };
    let (point, gradient) = py.detach(|| {
        guarded(|| match gradient_step {
            None => problem.evaluate(levels).map(|point| (point, None)),
            Some(step) => problem.evaluate_with_gradient(levels, step).map(|(point, g)| (point, Some(g))),
        })
    })?;
    let gradient = gradient.map(|g| PyArray1::from_vec(py, g).into_any());
    Ok((point.cost, point.value, point.log_det, point.peak_force, point.peak_speed, gradient))
}

/// Predictions, innovations, S_k, filtered states, filtered covariances, cost, gradient or None.
type EkfArrays<'py> = (
    Bound<'py, PyAny>,
    Bound<'py, PyAny>,
    Bound<'py, PyAny>,
    Bound<'py, PyAny>,
    Bound<'py, PyAny>,
    f64,
    Option<Bound<'py, PyAny>>,
);

/// The torque and the (n + 1, 2) scaled measurements as slices the core takes.
fn ekf_data<'a>(
    torque: &'a PyReadonlyArray1<'_, f64>,
    measurements: &'a PyReadonlyArray2<'_, f64>,
) -> PyResult<(&'a [f64], Vec<[f64; 2]>)> {
    let torque = torque
        .as_slice()
        .map_err(|_| InputError::new_err("input `torque` is invalid: must be a contiguous 1-D float64 array"))?;
    if measurements.shape()[1] != 2 {
        return Err(InputError::new_err(format!(
            "input `measurements_scaled` has shape {:?}; allowed (n + 1, 2)",
            measurements.shape()
        )));
    }
    let flat = measurements.as_slice().map_err(|_| {
        InputError::new_err("input `measurements_scaled` is invalid: must be a C-contiguous (n + 1, 2) float64 array")
    })?;
    Ok((torque, flat.chunks_exact(2).map(|row| [row[0], row[1]]).collect()))
}

#[allow(clippy::too_many_arguments)]
fn ekf_problem<'a>(
    base: EmbParams,
    p_nom: &'a [f64],
    p0: [[f64; 2]; 2],
    torque: &'a [f64],
    measurements: &'a [[f64; 2]],
    sample_time: f64,
    substeps: usize,
) -> EkfProblem<'a> {
    EkfProblem { base, p_nom, torque, measurements, initial_covariance: p0, sample_time, substeps }
}

/// One pass of the extended Kalman filter of the prediction-error method (4.13)–(4.18) on the
/// identification model: predictions ŷ (n+1, 2), innovations (n+1, 2), S (n+1, 2, 2), filtered
/// states (n+1, 2), filtered covariances (n+1, 2, 2), the cost V and, with `gradient`, ∂V/∂θ
/// (np + 5) for θ = [p̄ (np), x0 (2), log q, log r1, log r2] (else None). Outputs in scaled units (4.9).
#[pyfunction]
#[pyo3(signature = (params, p_bar, p_nom, x0, p0, q, r, torque, measurements_scaled, sample_time=1e-3, substeps=4, gradient=true))]
#[allow(clippy::too_many_arguments)]
pub fn ident_ekf<'py>(
    py: Python<'py>,
    params: &Bound<'py, PyAny>,
    p_bar: Vec<f64>,
    p_nom: Vec<f64>,
    x0: [f64; 2],
    p0: [[f64; 2]; 2],
    q: f64,
    r: [f64; 2],
    torque: PyReadonlyArray1<'py, f64>,
    measurements_scaled: PyReadonlyArray2<'py, f64>,
    sample_time: f64,
    substeps: usize,
    gradient: bool,
) -> PyResult<EkfArrays<'py>> {
    let base = params_from(params)?;
    let (torque, measurements) = ekf_data(&torque, &measurements_scaled)?;
    let problem = ekf_problem(base, &p_nom, p0, torque, &measurements, sample_time, substeps);
    let parameters = EkfParameters { p_bar, x0, torque_noise_variance: q, output_noise_variance: r };
    let run = py.detach(|| guarded(|| run_ekf(&problem, &parameters, gradient)))?;
    let rows = run.predictions.len();
    let pairs = |v: &[[f64; 2]]| -> Vec<f64> { v.iter().flatten().copied().collect() };
    let matrices = |v: &[[[f64; 2]; 2]]| -> Vec<f64> { v.iter().flatten().flatten().copied().collect() };
    let gradient = run.gradient.map(|g| PyArray1::from_vec(py, g).into_any());
    Ok((
        PyArray1::from_vec(py, pairs(&run.predictions)).reshape([rows, 2])?.into_any(),
        PyArray1::from_vec(py, pairs(&run.innovations)).reshape([rows, 2])?.into_any(),
        PyArray1::from_vec(py, matrices(&run.innovation_covariances)).reshape([rows, 2, 2])?.into_any(),
        PyArray1::from_vec(py, pairs(&run.filtered_states)).reshape([rows, 2])?.into_any(),
        PyArray1::from_vec(py, matrices(&run.filtered_covariances)).reshape([rows, 2, 2])?.into_any(),
        run.cost,
        gradient,
    ))
}

/// The PEM cost V alone (f64, nothing recorded): the fast path for line searches.
#[pyfunction]
#[pyo3(signature = (params, p_bar, p_nom, x0, p0, q, r, torque, measurements_scaled, sample_time=1e-3, substeps=4))]
#[allow(clippy::too_many_arguments)]
pub fn ident_ekf_cost<'py>(
    py: Python<'py>,
    params: &Bound<'py, PyAny>,
    p_bar: Vec<f64>,
    p_nom: Vec<f64>,
    x0: [f64; 2],
    p0: [[f64; 2]; 2],
    q: f64,
    r: [f64; 2],
    torque: PyReadonlyArray1<'py, f64>,
    measurements_scaled: PyReadonlyArray2<'py, f64>,
    sample_time: f64,
    substeps: usize,
) -> PyResult<f64> {
    let base = params_from(params)?;
    let (torque, measurements) = ekf_data(&torque, &measurements_scaled)?;
    let problem = ekf_problem(base, &p_nom, p0, torque, &measurements, sample_time, substeps);
    let parameters = EkfParameters { p_bar, x0, torque_noise_variance: q, output_noise_variance: r };
    py.detach(|| guarded(|| ekf_cost(&problem, &parameters)))
}
