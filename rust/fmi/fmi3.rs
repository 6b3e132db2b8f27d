//! FMI 3.0 co-simulation (fmi3Functions.h). Model exchange, scheduled execution, clocks and the
//! integer, string and binary types are not offered: those functions log why and return fmi3Error.

use std::ffi::{c_char, c_int, c_void, CStr};
use std::path::PathBuf;

use embcore::error::EmbError;

use crate::{array, array_mut, free, get_reals, guarded, set_reals, states, unsupported, Component, Fmi3Log, Logger, ERROR};

type Instance = *mut c_void;
type Vr = u32;

#[no_mangle]
pub extern "C" fn fmi3GetVersion() -> *const c_char {
    c"3.0".as_ptr()
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SetDebugLogging(instance: Instance, _on: bool, _n: usize, _categories: *const *const c_char) -> c_int {
    guarded(instance, "fmi3SetDebugLogging", |_| Ok(()))
}

#[no_mangle]
pub unsafe extern "C" fn fmi3InstantiateCoSimulation(
    name: *const c_char,
    token: *const c_char,
    resource_path: *const c_char,
    _visible: bool,
    _logging_on: bool,
    event_mode_used: bool,
    _early_return_allowed: bool,
    _required_intermediate: *const Vr,
    _n_required_intermediate: usize,
    environment: *mut c_void,
    log: Option<Fmi3Log>,
    _intermediate_update: *const c_void,
) -> Instance {
    let logger = Logger::Fmi3 { environment, callback: log };
    let resources = (!resource_path.is_null()).then(|| native_path(CStr::from_ptr(resource_path)));
    std::panic::catch_unwind(|| {
        let component = Component::load(name, token, resources.as_deref(), logger)?;
        if event_mode_used {
            component.logger.log(&component.name, ERROR, "logStatusError", "fmi3InstantiateCoSimulation: event mode is not supported (eventModeUsed must be false)");
            return None;
        }
        Some(Box::into_raw(component) as Instance)
    })
    .ok()
    .flatten()
    .unwrap_or(std::ptr::null_mut())
}

/// FMI 3.0 passes the resources folder as a native path (bytes on Unix, not necessarily UTF-8).
fn native_path(path: &CStr) -> PathBuf {
    #[cfg(unix)]
    {
        use std::os::unix::ffi::OsStrExt;
        PathBuf::from(std::ffi::OsStr::from_bytes(path.to_bytes()))
    }
    #[cfg(not(unix))]
    {
        PathBuf::from(path.to_string_lossy().into_owned())
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi3InstantiateModelExchange(
    name: *const c_char,
    _token: *const c_char,
    _resource_path: *const c_char,
    _visible: bool,
    _logging_on: bool,
    environment: *mut c_void,
    log: Option<Fmi3Log>,
) -> Instance {
    refuse_interface(name, environment, log, "model exchange")
}

#[no_mangle]
pub unsafe extern "C" fn fmi3InstantiateScheduledExecution(
    name: *const c_char,
    _token: *const c_char,
    _resource_path: *const c_char,
    _visible: bool,
    _logging_on: bool,
    environment: *mut c_void,
    log: Option<Fmi3Log>,
    _clock_update: *const c_void,
    _lock: *const c_void,
    _unlock: *const c_void,
) -> Instance {
    refuse_interface(name, environment, log, "scheduled execution")
}

unsafe fn refuse_interface(name: *const c_char, environment: *mut c_void, log: Option<Fmi3Log>, interface: &str) -> Instance {
    let name = if name.is_null() { c"embcore" } else { CStr::from_ptr(name) };
    let logger = Logger::Fmi3 { environment, callback: log };
    logger.log(name, ERROR, "logStatusError", &format!("{interface} is not supported: this FMU is co-simulation only"));
    std::ptr::null_mut()
}

#[no_mangle]
pub unsafe extern "C" fn fmi3FreeInstance(instance: Instance) {
    free(instance)
}

#[no_mangle]
pub unsafe extern "C" fn fmi3EnterInitializationMode(instance: Instance, _tol_defined: bool, _tol: f64, start_time: f64, _stop_defined: bool, _stop: f64) -> c_int {
    guarded(instance, "fmi3EnterInitializationMode", |c| c.instance.enter_initialization(start_time))
}

#[no_mangle]
pub unsafe extern "C" fn fmi3ExitInitializationMode(instance: Instance) -> c_int {
    guarded(instance, "fmi3ExitInitializationMode", |c| c.instance.exit_initialization())
}

#[no_mangle]
pub unsafe extern "C" fn fmi3EnterEventMode(instance: Instance) -> c_int {
    guarded(instance, "fmi3EnterEventMode", |_| Err(unsupported("fmi3EnterEventMode", "event mode")))
}

#[no_mangle]
pub unsafe extern "C" fn fmi3EnterStepMode(instance: Instance) -> c_int {
    guarded(instance, "fmi3EnterStepMode", |_| Err(unsupported("fmi3EnterStepMode", "event mode")))
}

#[no_mangle]
pub unsafe extern "C" fn fmi3Terminate(instance: Instance) -> c_int {
    guarded(instance, "fmi3Terminate", |c| c.instance.terminate())
}

#[no_mangle]
pub unsafe extern "C" fn fmi3Reset(instance: Instance) -> c_int {
    guarded(instance, "fmi3Reset", |c| {
        c.instance.reset();
        Ok(())
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3GetFloat64(instance: Instance, vr: *const Vr, n_vr: usize, values: *mut f64, n_values: usize) -> c_int {
    guarded(instance, "fmi3GetFloat64", |c| {
        scalars("fmi3GetFloat64", n_vr, n_values)?;
        get_reals(&mut c.instance, array("fmi3GetFloat64", vr, n_vr)?, array_mut("fmi3GetFloat64", values, n_values)?)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SetFloat64(instance: Instance, vr: *const Vr, n_vr: usize, values: *const f64, n_values: usize) -> c_int {
    guarded(instance, "fmi3SetFloat64", |c| {
        scalars("fmi3SetFloat64", n_vr, n_values)?;
        set_reals(&mut c.instance, array("fmi3SetFloat64", vr, n_vr)?, array("fmi3SetFloat64", values, n_values)?)
    })
}

/// Every variable is a scalar: one value per value reference.
fn scalars(call: &'static str, n_vr: usize, n_values: usize) -> Result<(), EmbError> {
    if n_vr != n_values {
        return Err(EmbError::Fmi { call, reason: format!("{n_values} values for {n_vr} value references; every variable of this FMU is a scalar") });
    }
    Ok(())
}

/// The getters and setters of types this FMU has no variables of: fine with no value references.
macro_rules! no_variables_of_type {
    ($($name:ident: $t:ty, $what:literal;)*) => {$(
        #[no_mangle]
        pub unsafe extern "C" fn $name(instance: Instance, _vr: *const Vr, n_vr: usize, _values: $t, _n_values: usize) -> c_int {
            guarded(instance, stringify!($name), |_| {
                if n_vr == 0 { Ok(()) } else { Err(EmbError::Fmi { call: stringify!($name), reason: concat!("this FMU has no ", $what, " variables").into() }) }
            })
        }
    )*};
}

no_variables_of_type! {
    fmi3GetFloat32: *mut f32, "Float32";
    fmi3GetInt8: *mut i8, "Int8";
    fmi3GetUInt8: *mut u8, "UInt8";
    fmi3GetInt16: *mut i16, "Int16";
    fmi3GetUInt16: *mut u16, "UInt16";
    fmi3GetInt32: *mut i32, "Int32";
    fmi3GetUInt32: *mut u32, "UInt32";
    fmi3GetInt64: *mut i64, "Int64";
    fmi3GetUInt64: *mut u64, "UInt64";
    fmi3GetBoolean: *mut bool, "Boolean";
    fmi3GetString: *mut *const c_char, "String";
    fmi3SetFloat32: *const f32, "Float32";
    fmi3SetInt8: *const i8, "Int8";
    fmi3SetUInt8: *const u8, "UInt8";
    fmi3SetInt16: *const i16, "Int16";
    fmi3SetUInt16: *const u16, "UInt16";
    fmi3SetInt32: *const i32, "Int32";
    fmi3SetUInt32: *const u32, "UInt32";
    fmi3SetInt64: *const i64, "Int64";
    fmi3SetUInt64: *const u64, "UInt64";
    fmi3SetBoolean: *const bool, "Boolean";
    fmi3SetString: *const *const c_char, "String";
}

#[no_mangle]
pub unsafe extern "C" fn fmi3GetBinary(instance: Instance, _vr: *const Vr, n_vr: usize, _sizes: *mut usize, _values: *mut *const u8, _n: usize) -> c_int {
    guarded(instance, "fmi3GetBinary", |_| if n_vr == 0 { Ok(()) } else { Err(unsupported("fmi3GetBinary", "a Binary variable")) })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SetBinary(instance: Instance, _vr: *const Vr, n_vr: usize, _sizes: *const usize, _values: *const *const u8, _n: usize) -> c_int {
    guarded(instance, "fmi3SetBinary", |_| if n_vr == 0 { Ok(()) } else { Err(unsupported("fmi3SetBinary", "a Binary variable")) })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3GetClock(instance: Instance, _vr: *const Vr, n_vr: usize, _values: *mut bool) -> c_int {
    guarded(instance, "fmi3GetClock", |_| if n_vr == 0 { Ok(()) } else { Err(unsupported("fmi3GetClock", "a clock")) })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SetClock(instance: Instance, _vr: *const Vr, n_vr: usize, _values: *const bool) -> c_int {
    guarded(instance, "fmi3SetClock", |_| if n_vr == 0 { Ok(()) } else { Err(unsupported("fmi3SetClock", "a clock")) })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3DoStep(
    instance: Instance,
    current_time: f64,
    step_size: f64,
    _no_set_prior: bool,
    event_handling_needed: *mut bool,
    terminate: *mut bool,
    early_return: *mut bool,
    last_successful_time: *mut f64,
) -> c_int {
    guarded(instance, "fmi3DoStep", |c| {
        let result = c.instance.do_step(current_time, step_size);
        for flag in [event_handling_needed, terminate, early_return] {
            if !flag.is_null() {
                *flag = false;
            }
        }
        if !last_successful_time.is_null() {
            *last_successful_time = c.instance.time();
        }
        result
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3GetFMUState(instance: Instance, state: *mut *mut c_void) -> c_int {
    guarded(instance, "fmi3GetFMUState", |c| states::get(c, "fmi3GetFMUState", state))
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SetFMUState(instance: Instance, state: *mut c_void) -> c_int {
    guarded(instance, "fmi3SetFMUState", |c| states::set(c, "fmi3SetFMUState", state))
}

#[no_mangle]
pub unsafe extern "C" fn fmi3FreeFMUState(instance: Instance, state: *mut *mut c_void) -> c_int {
    guarded(instance, "fmi3FreeFMUState", |_| states::free("fmi3FreeFMUState", state))
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SerializedFMUStateSize(instance: Instance, state: *mut c_void, size: *mut usize) -> c_int {
    guarded(instance, "fmi3SerializedFMUStateSize", |c| states::serialized_size(c, "fmi3SerializedFMUStateSize", state, size))
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SerializeFMUState(instance: Instance, state: *mut c_void, out: *mut u8, size: usize) -> c_int {
    guarded(instance, "fmi3SerializeFMUState", |c| states::serialize(c, "fmi3SerializeFMUState", state, out, size))
}

#[no_mangle]
pub unsafe extern "C" fn fmi3DeserializeFMUState(instance: Instance, bytes: *const u8, size: usize, state: *mut *mut c_void) -> c_int {
    guarded(instance, "fmi3DeserializeFMUState", |c| states::deserialize(c, "fmi3DeserializeFMUState", bytes, size, state))
}

/// Entry points of what this FMU does not offer, each logging why.
macro_rules! not_offered {
    ($($name:ident($($arg:ident: $t:ty),*) => $what:literal;)*) => {$(
        #[no_mangle]
        pub unsafe extern "C" fn $name(instance: Instance, $($arg: $t),*) -> c_int {
            $(let _ = $arg;)*
            guarded(instance, stringify!($name), |_| Err(unsupported(stringify!($name), $what)))
        }
    )*};
}

not_offered! {
    fmi3GetNumberOfVariableDependencies(a: Vr, b: *mut usize) => "variable dependencies";
    fmi3GetVariableDependencies(a: Vr, b: *mut usize, c: *mut Vr, d: *mut usize, e: *mut c_int, f: usize) => "variable dependencies";
    fmi3GetDirectionalDerivative(a: *const Vr, b: usize, c: *const Vr, d: usize, e: *const f64, f: usize, g: *mut f64, h: usize) => "the directional derivative";
    fmi3GetAdjointDerivative(a: *const Vr, b: usize, c: *const Vr, d: usize, e: *const f64, f: usize, g: *mut f64, h: usize) => "the adjoint derivative";
    fmi3EnterConfigurationMode() => "configuration mode";
    fmi3ExitConfigurationMode() => "configuration mode";
    fmi3GetIntervalDecimal(a: *const Vr, b: usize, c: *mut f64, d: *mut c_int) => "a clock";
    fmi3GetIntervalFraction(a: *const Vr, b: usize, c: *mut u64, d: *mut u64, e: *mut c_int) => "a clock";
    fmi3GetShiftDecimal(a: *const Vr, b: usize, c: *mut f64) => "a clock";
    fmi3GetShiftFraction(a: *const Vr, b: usize, c: *mut u64, d: *mut u64) => "a clock";
    fmi3SetIntervalDecimal(a: *const Vr, b: usize, c: *const f64) => "a clock";
    fmi3SetIntervalFraction(a: *const Vr, b: usize, c: *const u64, d: *const u64) => "a clock";
    fmi3SetShiftDecimal(a: *const Vr, b: usize, c: *const f64) => "a clock";
    fmi3SetShiftFraction(a: *const Vr, b: usize, c: *const u64, d: *const u64) => "a clock";
    fmi3EvaluateDiscreteStates() => "event mode";
    fmi3UpdateDiscreteStates(a: *mut bool, b: *mut bool, c: *mut bool, d: *mut bool, e: *mut bool, f: *mut f64) => "event mode";
    fmi3EnterContinuousTimeMode() => "model exchange";
    fmi3CompletedIntegratorStep(a: bool, b: *mut bool, c: *mut bool) => "model exchange";
    fmi3SetTime(a: f64) => "model exchange";
    fmi3SetContinuousStates(a: *const f64, b: usize) => "model exchange";
    fmi3GetContinuousStateDerivatives(a: *mut f64, b: usize) => "model exchange";
    fmi3GetEventIndicators(a: *mut f64, b: usize) => "model exchange";
    fmi3GetContinuousStates(a: *mut f64, b: usize) => "model exchange";
    fmi3GetNominalsOfContinuousStates(a: *mut f64, b: usize) => "model exchange";
    fmi3GetNumberOfEventIndicators(a: *mut usize) => "model exchange";
    fmi3GetNumberOfContinuousStates(a: *mut usize) => "model exchange";
    fmi3GetOutputDerivatives(a: *const Vr, b: usize, c: *const i32, d: *mut f64, e: usize) => "output derivatives";
    fmi3ActivateModelPartition(a: Vr, b: f64) => "scheduled execution";
}
