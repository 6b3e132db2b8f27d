//! FMI 2.0 co-simulation (fmi2Functions.h). The resources folder arrives as a file URI; there are
//! no integer, boolean or string variables, no asynchronous steps and no input interpolation.

use std::ffi::{c_char, c_int, c_void, CStr};
use std::path::PathBuf;

use embcore::error::EmbError;
use embcore::fmu::Phase;

use crate::{array, array_mut, free, get_reals, guarded, set_reals, states, unsupported, Component, Fmi2Log, Logger, ERROR};

type Instance = *mut c_void;
type Vr = u32;

/// fmi2CallbackFunctions.
#[repr(C)]
pub struct Callbacks {
    logger: Option<Fmi2Log>,
    allocate: *const c_void,
    free: *const c_void,
    step_finished: *const c_void,
    environment: *mut c_void,
}

/// fmi2CoSimulation in the fmi2Type enumeration.
const CO_SIMULATION: c_int = 1;
/// fmi2LastSuccessfulTime and fmi2Terminated in fmi2StatusKind.
const LAST_SUCCESSFUL_TIME: c_int = 2;
const TERMINATED: c_int = 3;

#[no_mangle]
pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
    c"default".as_ptr()
}

#[no_mangle]
pub extern "C" fn fmi2GetVersion() -> *const c_char {
    c"2.0".as_ptr()
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetDebugLogging(instance: Instance, _on: c_int, _n: usize, _categories: *const *const c_char) -> c_int {
    guarded(instance, "fmi2SetDebugLogging", |_| Ok(()))
}

/// The folder a `file:` URI names.
fn folder_of(uri: &str) -> Option<PathBuf> {
    url::Url::parse(uri).ok()?.to_file_path().ok()
}

#[no_mangle]
pub unsafe extern "C" fn fmi2Instantiate(
    name: *const c_char,
    fmu_type: c_int,
    guid: *const c_char,
    resource_location: *const c_char,
    callbacks: *const Callbacks,
    _visible: c_int,
    _logging_on: c_int,
) -> Instance {
    let (environment, callback) = callbacks.as_ref().map_or((std::ptr::null_mut(), None), |c| (c.environment, c.logger));
    let logger = Logger::Fmi2 { environment, callback };
    let uri = (!resource_location.is_null()).then(|| CStr::from_ptr(resource_location).to_string_lossy().into_owned());
    std::panic::catch_unwind(|| {
        let label = if name.is_null() { c"embcore" } else { CStr::from_ptr(name) };
        if fmu_type != CO_SIMULATION {
            logger.log(label, ERROR, "logStatusError", "fmi2Instantiate: model exchange is not supported: this FMU is co-simulation only");
            return None;
        }
        let folder = uri.as_deref().and_then(folder_of);
        if let (Some(uri), None) = (&uri, &folder) {
            logger.log(label, ERROR, "logStatusError", &format!("fmi2Instantiate: fmuResourceLocation {uri} is not a file URI"));
            return None;
        }
        Component::load(name, guid, folder.as_deref(), logger).map(|c| Box::into_raw(c) as Instance)
    })
    .ok()
    .flatten()
    .unwrap_or(std::ptr::null_mut())
}

#[no_mangle]
pub unsafe extern "C" fn fmi2FreeInstance(instance: Instance) {
    free(instance)
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetupExperiment(instance: Instance, _tol_defined: c_int, _tol: f64, start_time: f64, _stop_defined: c_int, _stop: f64) -> c_int {
    guarded(instance, "fmi2SetupExperiment", |c| {
        if c.instance.phase() != Phase::Instantiated {
            return Err(EmbError::Fmi { call: "fmi2SetupExperiment", reason: format!("called in the {:?} state; allowed in Instantiated", c.instance.phase()) });
        }
        if !start_time.is_finite() {
            return Err(EmbError::Fmi { call: "fmi2SetupExperiment", reason: format!("startTime = {start_time}; must be finite") });
        }
        c.start_time = start_time;
        Ok(())
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2EnterInitializationMode(instance: Instance) -> c_int {
    guarded(instance, "fmi2EnterInitializationMode", |c| c.instance.enter_initialization(c.start_time))
}

#[no_mangle]
pub unsafe extern "C" fn fmi2ExitInitializationMode(instance: Instance) -> c_int {
    guarded(instance, "fmi2ExitInitializationMode", |c| c.instance.exit_initialization())
}

#[no_mangle]
pub unsafe extern "C" fn fmi2Terminate(instance: Instance) -> c_int {
    guarded(instance, "fmi2Terminate", |c| c.instance.terminate())
}

#[no_mangle]
pub unsafe extern "C" fn fmi2Reset(instance: Instance) -> c_int {
    guarded(instance, "fmi2Reset", |c| {
        c.instance.reset();
        c.start_time = 0.0;
        Ok(())
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetReal(instance: Instance, vr: *const Vr, n: usize, values: *mut f64) -> c_int {
    guarded(instance, "fmi2GetReal", |c| get_reals(&mut c.instance, array("fmi2GetReal", vr, n)?, array_mut("fmi2GetReal", values, n)?))
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetReal(instance: Instance, vr: *const Vr, n: usize, values: *const f64) -> c_int {
    guarded(instance, "fmi2SetReal", |c| set_reals(&mut c.instance, array("fmi2SetReal", vr, n)?, array("fmi2SetReal", values, n)?))
}

macro_rules! no_variables_of_type {
    ($($name:ident: $t:ty, $what:literal;)*) => {$(
        #[no_mangle]
        pub unsafe extern "C" fn $name(instance: Instance, _vr: *const Vr, n: usize, _values: $t) -> c_int {
            guarded(instance, stringify!($name), |_| {
                if n == 0 { Ok(()) } else { Err(EmbError::Fmi { call: stringify!($name), reason: concat!("this FMU has no ", $what, " variables").into() }) }
            })
        }
    )*};
}

no_variables_of_type! {
    fmi2GetInteger: *mut c_int, "Integer";
    fmi2GetBoolean: *mut c_int, "Boolean";
    fmi2GetString: *mut *const c_char, "String";
    fmi2SetInteger: *const c_int, "Integer";
    fmi2SetBoolean: *const c_int, "Boolean";
    fmi2SetString: *const *const c_char, "String";
}

#[no_mangle]
pub unsafe extern "C" fn fmi2DoStep(instance: Instance, current_time: f64, step_size: f64, _no_set_prior: c_int) -> c_int {
    guarded(instance, "fmi2DoStep", |c| c.instance.do_step(current_time, step_size))
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetFMUstate(instance: Instance, state: *mut *mut c_void) -> c_int {
    guarded(instance, "fmi2GetFMUstate", |c| states::get(c, "fmi2GetFMUstate", state))
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetFMUstate(instance: Instance, state: *mut c_void) -> c_int {
    guarded(instance, "fmi2SetFMUstate", |c| states::set(c, "fmi2SetFMUstate", state))
}

#[no_mangle]
pub unsafe extern "C" fn fmi2FreeFMUstate(instance: Instance, state: *mut *mut c_void) -> c_int {
    guarded(instance, "fmi2FreeFMUstate", |_| states::free("fmi2FreeFMUstate", state))
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SerializedFMUstateSize(instance: Instance, state: *mut c_void, size: *mut usize) -> c_int {
    guarded(instance, "fmi2SerializedFMUstateSize", |c| states::serialized_size(c, "fmi2SerializedFMUstateSize", state, size))
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SerializeFMUstate(instance: Instance, state: *mut c_void, out: *mut u8, size: usize) -> c_int {
    guarded(instance, "fmi2SerializeFMUstate", |c| states::serialize(c, "fmi2SerializeFMUstate", state, out, size))
}

#[no_mangle]
pub unsafe extern "C" fn fmi2DeSerializeFMUstate(instance: Instance, bytes: *const u8, size: usize, state: *mut *mut c_void) -> c_int {
    guarded(instance, "fmi2DeSerializeFMUstate", |c| states::deserialize(c, "fmi2DeSerializeFMUstate", bytes, size, state))
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetStatus(instance: Instance, _kind: c_int, _value: *mut c_int) -> c_int {
    guarded(instance, "fmi2GetStatus", |_| Err(unsupported("fmi2GetStatus", "an asynchronous step")))
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetRealStatus(instance: Instance, kind: c_int, value: *mut f64) -> c_int {
    guarded(instance, "fmi2GetRealStatus", |c| match (kind, value.as_mut()) {
        (LAST_SUCCESSFUL_TIME, Some(value)) => {
            *value = c.instance.time();
            Ok(())
        }
        _ => Err(unsupported("fmi2GetRealStatus", "this status kind")),
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetBooleanStatus(instance: Instance, kind: c_int, value: *mut c_int) -> c_int {
    guarded(instance, "fmi2GetBooleanStatus", |_| match (kind, value.as_mut()) {
        (TERMINATED, Some(value)) => {
            *value = 0;
            Ok(())
        }
        _ => Err(unsupported("fmi2GetBooleanStatus", "this status kind")),
    })
}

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
    fmi2GetIntegerStatus(a: c_int, b: *mut c_int) => "this status kind";
    fmi2GetStringStatus(a: c_int, b: *mut *const c_char) => "this status kind";
    fmi2CancelStep() => "an asynchronous step";
    fmi2GetDirectionalDerivative(a: *const Vr, b: usize, c: *const Vr, d: usize, e: *const f64, f: *mut f64) => "the directional derivative";
    fmi2SetRealInputDerivatives(a: *const Vr, b: usize, c: *const c_int, d: *const f64) => "input interpolation";
    fmi2GetRealOutputDerivatives(a: *const Vr, b: usize, c: *const c_int, d: *mut f64) => "output derivatives";
}
