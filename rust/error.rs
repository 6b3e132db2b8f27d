//! The crate's one error type. The Python layer maps each variant to an exception
//! (`rust/python/errors.rs`); nothing in the core panics on bad input.

use thiserror::Error;

/// Everything that can go wrong in the embcore core.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum EmbError {
    /// A physical or numerical parameter is outside its allowed range.
    #[error("parameter `{name}` = {value} is invalid: allowed {allowed}")]
    InvalidParameter {
        name: &'static str,
        value: f64,
        allowed: String,
    },
    /// A model choice (stiffness curve, friction model) that a consumer does not support.
    #[error("parameter `{name}`: {reason}")]
    Unsupported { name: &'static str, reason: String },
    /// An input array or argument is malformed (non-finite entry, wrong length, bad step).
    #[error("input `{name}` is invalid: {reason}")]
    InvalidInput { name: &'static str, reason: String },
    /// A value lies outside the envelope where a model is defined.
    #[error("input `{name}` = {value} is outside the allowed range {allowed}")]
    OutOfRange {
        name: &'static str,
        value: f64,
        allowed: String,
    },
    /// A log file could not be written or read.
    #[error("log file `{path}`: {reason}")]
    Log { path: String, reason: String },
    /// A log would overwrite an existing file (logs are created exclusively).
    #[error("log file `{path}`: exists already (a log is never overwritten; choose another path)")]
    LogExists { path: String },
    /// An explicit-MPC table file is missing, foreign, truncated, corrupt or of an unknown format
    /// version (`mpc::table`).
    #[error("table file `{path}`: {reason}")]
    TableFile { path: String, reason: String },
    /// A table file was built for other parameters than the caller expects (`mpc::table`).
    #[error(
        "table file `{path}`: mismatched parameters: the table was built for parameter hash \
         {found:#018x} but {expected:#018x} was expected (rebuild the table for these parameters)"
    )]
    TableMismatch { path: String, expected: u64, found: u64 },
    /// The integrator could not advance (Newton failure at the smallest step, event storm).
    #[error("integration failed at t = {time} s: {reason}")]
    Integration { time: f64, reason: String },
    /// An FMU was called out of its life cycle's order or with a bad argument (`fmu::instance`).
    #[error("{call}: {reason}")]
    Fmi { call: &'static str, reason: String },
    /// A long loop was stopped by its caller's poll (Ctrl-C in Python, `resources::Poll`).
    #[error("interrupted")]
    Interrupted,
}

pub type Result<T> = std::result::Result<T, EmbError>;

/// Reject NaN and infinities in an input array, naming the offending index.
pub fn check_finite(name: &'static str, values: &[f64]) -> Result<()> {
    match values.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(i) => Err(EmbError::InvalidInput {
            name,
            reason: format!("element {i} is {} (all elements must be finite)", values[i]),
        }),
    }
}
