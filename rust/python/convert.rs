//! Conversions the bindings share: input arrays to checked slices and result columns to a dict of
//! float64 arrays.

use numpy::{PyArray1, PyReadonlyArray1};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::error::{check_finite, EmbError, Result};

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

/// Named columns as a dict of float64 arrays.
pub fn columns_dict<'py, N: AsRef<str>>(py: Python<'py>, columns: impl IntoIterator<Item = (N, Vec<f64>)>) -> PyResult<Bound<'py, PyDict>> {
    let out = PyDict::new(py);
    for (name, column) in columns {
        out.set_item(name.as_ref(), PyArray1::from_vec(py, column))?;
    }
    Ok(out)
}
