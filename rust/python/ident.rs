//! Identification kernels: the identification model with its sensitivities.

use numpy::{PyArray1, PyArrayMethods, PyReadonlyArray1};
use pyo3::prelude::*;

use super::errors::{guarded, InputError};
use super::params::params_from;
use crate::ident::sensitivity::{simulate_with_sensitivities, N_PARAMS};

type Arrays<'py> = (Bound<'py, PyAny>, Bound<'py, PyAny>, Bound<'py, PyAny>);

/// Outputs h̄ (n+1, 2), ∂h̄/∂p̄ (n+1, 2, 7) and ∂h̄/∂x0 (n+1, 2, 2) of the identification model.
#[pyfunction]
#[pyo3(signature = (params, p_bar, p_nom, x0, torque, sample_time=1e-3, substeps=4))]
#[allow(clippy::too_many_arguments)]
pub fn ident_sensitivities<'py>(
    py: Python<'py>,
    params: &Bound<'py, PyAny>,
    p_bar: [f64; N_PARAMS],
    p_nom: [f64; N_PARAMS],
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
    let d_params: Vec<f64> = run.output_parameter.iter().flatten().flatten().copied().collect();
    let d_x0: Vec<f64> = run.output_initial.iter().flatten().flatten().copied().collect();
    Ok((
        PyArray1::from_vec(py, outputs).reshape([rows, 2])?.into_any(),
        PyArray1::from_vec(py, d_params).reshape([rows, 2, N_PARAMS])?.into_any(),
        PyArray1::from_vec(py, d_x0).reshape([rows, 2, 2])?.into_any(),
    ))
}
