//! Brake-torque-variation compensation (`crate::judder`) from Python: the disc and dynamometer,
//! the brake corner, the LPV and AFC compensators, the judder rig and the quarter vehicle.

pub mod afc;
pub mod corner;
pub mod disc;
pub mod lpv;
pub mod quarter_vehicle;
pub mod rig;

use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::prelude::*;

use super::errors::InputError;
use afc::PyAfcCompensator;
use lpv::PyLpvCompensator;
use crate::judder::lpv::DenseMatrix;
use crate::judder::Compensator;

pub(super) fn matrix<'py>(py: Python<'py>, m: DenseMatrix) -> PyResult<Bound<'py, PyArray2<f64>>> {
    PyArray1::from_vec(py, m.values).reshape([m.rows, m.cols])
}

/// A copy of an `LpvCompensator` or `AfcCompensator` (None: none).
pub fn compensator_from(compensator: Option<&Bound<'_, PyAny>>) -> PyResult<Option<Compensator>> {
    let Some(c) = compensator else { return Ok(None) };
    if let Ok(lpv) = c.cast::<PyLpvCompensator>() {
        Ok(Some(Compensator::Lpv(lpv.borrow().inner.clone())))
    } else if let Ok(afc) = c.cast::<PyAfcCompensator>() {
        Ok(Some(Compensator::Afc(afc.borrow().inner.clone())))
    } else {
        Err(InputError::new_err("compensator must be an LpvCompensator, an AfcCompensator or None"))
    }
}

