//! The one place where core errors and panics become Python exceptions
//! (classes defined in `embcore/errors.py`).

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::time::{Duration, Instant};

use pyo3::prelude::*;

use crate::error::EmbError;

pyo3::import_exception!(embcore.errors, EmbcoreError);
pyo3::import_exception!(embcore.errors, ParameterError);
pyo3::import_exception!(embcore.errors, InputError);
pyo3::import_exception!(embcore.errors, OutOfRangeError);
pyo3::import_exception!(embcore.errors, IntegrationError);
pyo3::import_exception!(embcore.errors, LogError);
pyo3::import_exception!(embcore.errors, LogExistsError);
pyo3::import_exception!(embcore.errors, TableFileError);
pyo3::import_exception!(embcore.errors, TableMismatchError);

pub fn to_py(error: EmbError) -> PyErr {
    let message = error.to_string();
    match error {
        EmbError::InvalidParameter { .. } | EmbError::Unsupported { .. } => ParameterError::new_err(message),
        EmbError::InvalidInput { .. } | EmbError::Fmi { .. } => InputError::new_err(message),
        EmbError::OutOfRange { .. } => OutOfRangeError::new_err(message),
        EmbError::Integration { .. } => IntegrationError::new_err(message),
        EmbError::Log { .. } => LogError::new_err(message),
        EmbError::LogExists { .. } => LogExistsError::new_err(message),
        EmbError::TableFile { .. } => TableFileError::new_err(message),
        EmbError::TableMismatch { .. } => TableMismatchError::new_err(message),
        EmbError::Interrupted => pyo3::exceptions::PyKeyboardInterrupt::new_err(message),
    }
}

/// The poll handed to long core loops: at most every 50 ms of work it takes the GIL and runs
/// Python's signal handlers; an exception from them (KeyboardInterrupt on Ctrl-C) stops the loop
/// and is what [`Self::result`] raises.
pub struct SignalPoll {
    last: Instant,
    raised: Option<PyErr>,
}

impl SignalPoll {
    pub fn new() -> Self {
        Self { last: Instant::now(), raised: None }
    }

    pub fn poll(&mut self) -> Result<(), EmbError> {
        if self.last.elapsed() < Duration::from_millis(50) {
            return Ok(());
        }
        self.last = Instant::now();
        match Python::attach(|py| py.check_signals()) {
            Ok(()) => Ok(()),
            Err(error) => {
                self.raised = Some(error);
                Err(EmbError::Interrupted)
            }
        }
    }

    /// `result`, with the signal handler's exception in place of the core's `Interrupted`.
    pub fn result<T>(self, result: PyResult<T>) -> PyResult<T> {
        match (result, self.raised) {
            (Err(_), Some(raised)) => Err(raised),
            (result, _) => result,
        }
    }
}

/// [`guarded`] with a [`SignalPoll`] for the core code's long loops, run with the GIL released.
pub fn guarded_polled<T: Send>(
    py: Python<'_>,
    f: impl FnOnce(&mut dyn FnMut() -> Result<(), EmbError>) -> Result<T, EmbError> + Send,
) -> PyResult<T> {
    let mut poll = SignalPoll::new();
    let result = py.detach(|| guarded(|| f(&mut || poll.poll())));
    poll.result(result)
}

/// Whether a chunked run was interrupted inside a chunk: its state then no longer matches its
/// time, so it refuses to advance again (`finish()` still completes its log up to the last
/// whole chunk).
#[derive(Debug, Default)]
pub struct Interrupted(bool);

impl Interrupted {
    pub fn check(&self) -> PyResult<()> {
        if self.0 {
            return Err(EmbcoreError::new_err(
                "this run was interrupted inside a chunk (Ctrl-C): its state no longer matches its time; \
                 finish() it and start a new run",
            ));
        }
        Ok(())
    }

    /// `result`, remembering a KeyboardInterrupt.
    pub fn note<T>(&mut self, py: Python<'_>, result: PyResult<T>) -> PyResult<T> {
        if result.as_ref().is_err_and(|e| e.is_instance_of::<pyo3::exceptions::PyKeyboardInterrupt>(py)) {
            self.0 = true;
        }
        result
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
