//! The one place where core errors and panics become Python exceptions
//! (classes defined in `embcore/errors.py`).

use std::panic::{catch_unwind, AssertUnwindSafe};

use pyo3::prelude::*;

use crate::error::EmbError;

pyo3::import_exception!(embcore.errors, EmbcoreError);
pyo3::import_exception!(embcore.errors, ParameterError);
pyo3::import_exception!(embcore.errors, InputError);
pyo3::import_exception!(embcore.errors, OutOfRangeError);
pyo3::import_exception!(embcore.errors, IntegrationError);
pyo3::import_exception!(embcore.errors, LogError);
pyo3::import_exception!(embcore.errors, TableFileError);
pyo3::import_exception!(embcore.errors, TableMismatchError);

pub fn to_py(error: EmbError) -> PyErr {
    let message = error.to_string();
    match error {
        EmbError::InvalidParameter { .. } => ParameterError::new_err(message),
        EmbError::InvalidInput { .. } => InputError::new_err(message),
        EmbError::OutOfRange { .. } => OutOfRangeError::new_err(message),
        EmbError::Integration { .. } => IntegrationError::new_err(message),
        EmbError::Log { .. } => LogError::new_err(message),
        EmbError::TableFile { .. } => TableFileError::new_err(message),
        EmbError::TableMismatch { .. } => TableMismatchError::new_err(message),
    }
}

/// Run core code, turning its errors and any panic into Python exceptions.
pub fn guarded<T>(f: impl FnOnce() -> Result<T, EmbError>) -> PyResult<T> {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(result) => result.map_err(to_py),
        Err(panic) => {
            let detail = panic
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| panic.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".into());
            Err(EmbcoreError::new_err(format!("internal error in embcore core (please report): {detail}")))
        }
    }
}
