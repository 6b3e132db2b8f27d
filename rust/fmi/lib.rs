//! The C ABI of embcore's FMUs: FMI 3.0 (`fmi3.rs`) and FMI 2.0 (`fmi2.rs`) co-simulation over
//! one [`embcore::fmu::Instance`]. This library links no Python: a host that has none loads it.
//!
//! Every entry point checks its pointers, catches any panic (a panic is reported as a fatal
//! status with a logged message, never unwound into the host) and logs each error with the
//! function's name and the rule that was broken.

mod fmi2;
mod fmi3;
mod states;

use std::ffi::{c_char, c_int, c_void, CStr, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::Path;

use embcore::error::EmbError;
use embcore::fmu::{FmuConfig, Instance};

/// FMI's status codes, the same numbers in 2.0 and 3.0.
pub const OK: c_int = 0;
pub const ERROR: c_int = 3;
pub const FATAL: c_int = 4;

/// The name of the configuration file in the FMU's `resources/` folder.
pub const CONFIG_FILE: &str = "embcore.config";

pub type Fmi3Log = unsafe extern "C" fn(*mut c_void, c_int, *const c_char, *const c_char);
pub type Fmi2Log = unsafe extern "C" fn(*mut c_void, *const c_char, c_int, *const c_char, *const c_char, ...);

/// Where log messages go: the host's callback of either standard.
#[derive(Clone, Copy)]
pub enum Logger {
    Fmi3 { environment: *mut c_void, callback: Option<Fmi3Log> },
    Fmi2 { environment: *mut c_void, callback: Option<Fmi2Log> },
}

impl Logger {
    fn log(&self, name: &CStr, status: c_int, category: &str, message: &str) {
        let category = CString::new(category).unwrap_or_default();
        let message = CString::new(message.replace('\0', " ")).unwrap_or_default();
        let escaped = CString::new(message.to_string_lossy().replace('%', "%%").replace('#', "##")).unwrap_or_default();
        // SAFETY: the host gave these callbacks for exactly this use; the strings outlive the call.
        unsafe {
            match *self {
                Logger::Fmi3 { environment, callback: Some(log) } => log(environment, status, category.as_ptr(), message.as_ptr()),
                // FMI 2.0's logger takes a printf format in which `#…#` names a variable: the
                // message is that format with '%' and '#' doubled, as the standard asks (a host
                // that prints it raw, as FMPy does, shows them doubled).
                Logger::Fmi2 { environment, callback: Some(log) } => log(environment, name.as_ptr(), status, category.as_ptr(), escaped.as_ptr()),
                _ => {}
            }
        }
    }
}

/// One instantiated FMU as the host holds it (behind an opaque pointer).
pub struct Component {
    pub instance: Instance,
    name: CString,
    logger: Logger,
    /// FMI 2.0's setupExperiment start time, used when initialisation begins.
    start_time: f64,
}

impl Component {
    /// Read the configuration from `resources` and check it is the FMU the host meant (`token`).
    fn load(name: *const c_char, token: *const c_char, resources: Option<&Path>, logger: Logger) -> Option<Box<Self>> {
        let name = if name.is_null() { CString::from(c"embcore") } else { unsafe { CStr::from_ptr(name) }.to_owned() };
        let fail = |message: String| {
            logger.log(&name, ERROR, "logStatusError", &message);
            None
        };
        let Some(resources) = resources else {
            return fail("instantiate: the FMU's resources folder was not given; it holds the model's configuration".into());
        };
        let path = resources.join(CONFIG_FILE);
        let bytes = match std::fs::read(&path) {
            Ok(bytes) => bytes,
            Err(e) => return fail(format!("instantiate: cannot read {}: {e}", path.display())),
        };
        let config = match FmuConfig::from_bytes(&bytes) {
            Ok(config) => config,
            Err(e) => return fail(format!("instantiate: {}: {e}", path.display())),
        };
        if !token.is_null() {
            let given = unsafe { CStr::from_ptr(token) }.to_string_lossy();
            if given != config.token {
                return fail(format!("instantiate: instantiation token {given} does not match this FMU's {}", config.token));
            }
        }
        Some(Box::new(Self { instance: Instance::new(config), name, logger, start_time: 0.0 }))
    }

    fn log_error(&self, call: &str, error: &EmbError) {
        let reason = match error {
            EmbError::Fmi { reason, .. } => reason.clone(),
            other => other.to_string(),
        };
        self.logger.log(&self.name, ERROR, "logStatusError", &format!("{call}: {reason}"));
    }
}

/// Run `body` on the component behind `pointer`: errors are logged and returned as fmiError, a
/// panic as fmiFatal.
///
/// # Safety
/// `pointer` is null or a component this library instantiated and has not freed.
pub unsafe fn guarded(pointer: *mut c_void, call: &str, body: impl FnOnce(&mut Component) -> Result<(), EmbError>) -> c_int {
    if pointer.is_null() {
        return ERROR;
    }
    let component = &mut *(pointer as *mut Component);
    match catch_unwind(AssertUnwindSafe(|| body(component))) {
        Ok(Ok(())) => OK,
        Ok(Err(error)) => {
            component.log_error(call, &error);
            ERROR
        }
        Err(panic) => {
            let what = panic.downcast_ref::<&str>().map(|s| s.to_string()).or_else(|| panic.downcast_ref::<String>().cloned()).unwrap_or_default();
            component.logger.log(&component.name, FATAL, "logStatusFatal", &format!("{call}: internal error: {what}"));
            component.instance.fail();
            FATAL
        }
    }
}

/// An error for a function this co-simulation FMU does not offer.
pub fn unsupported(call: &'static str, what: &str) -> EmbError {
    EmbError::Fmi { call, reason: format!("{what} is not supported by this co-simulation FMU") }
}

/// `n` elements at `pointer` (empty when n is 0, whatever the pointer).
///
/// # Safety
/// A non-null `pointer` points to `n` elements.
pub unsafe fn array<'a, T>(call: &'static str, pointer: *const T, n: usize) -> Result<&'a [T], EmbError> {
    if n == 0 {
        return Ok(&[]);
    }
    if pointer.is_null() {
        return Err(EmbError::Fmi { call, reason: "null array pointer".into() });
    }
    Ok(std::slice::from_raw_parts(pointer, n))
}

/// [`array`], writable.
///
/// # Safety
/// A non-null `pointer` points to `n` writable elements.
pub unsafe fn array_mut<'a, T>(call: &'static str, pointer: *mut T, n: usize) -> Result<&'a mut [T], EmbError> {
    if n == 0 {
        return Ok(&mut []);
    }
    if pointer.is_null() {
        return Err(EmbError::Fmi { call, reason: "null array pointer".into() });
    }
    Ok(std::slice::from_raw_parts_mut(pointer, n))
}

/// Get `values[i]` of `vr[i]` for every i.
pub fn get_reals(instance: &mut Instance, vr: &[u32], values: &mut [f64]) -> Result<(), EmbError> {
    for (v, out) in vr.iter().zip(values.iter_mut()) {
        *out = instance.get(*v)?;
    }
    Ok(())
}

pub fn set_reals(instance: &mut Instance, vr: &[u32], values: &[f64]) -> Result<(), EmbError> {
    for (v, value) in vr.iter().zip(values) {
        instance.set(*v, *value)?;
    }
    Ok(())
}

/// Free a component made by `Component::load`.
///
/// # Safety
/// `pointer` is null or a live component.
pub unsafe fn free(pointer: *mut c_void) {
    if !pointer.is_null() {
        drop(Box::from_raw(pointer as *mut Component));
    }
}
