//! FMU states, the same for FMI 2.0 and 3.0: a saved state is a boxed [`State`] behind the
//! host's opaque pointer; each function takes the calling function's name for its errors.

use std::ffi::c_void;

use embcore::error::EmbError;
use embcore::fmu::instance::State;

use crate::{array, array_mut, Component};

unsafe fn slot<'a>(call: &'static str, state: *mut *mut c_void) -> Result<&'a mut *mut c_void, EmbError> {
    state.as_mut().ok_or(EmbError::Fmi { call, reason: "null FMU-state pointer".into() })
}

unsafe fn saved<'a>(call: &'static str, state: *mut c_void) -> Result<&'a State, EmbError> {
    (state as *const State).as_ref().ok_or(EmbError::Fmi { call, reason: "null FMU state".into() })
}

/// Put `value` behind `*state`: a new box if it is null, else overwriting the state there.
unsafe fn store(state: &mut *mut c_void, value: State) {
    if state.is_null() {
        *state = Box::into_raw(Box::new(value)) as *mut c_void;
    } else {
        *(*state as *mut State) = value;
    }
}

/// Get FMU state.
///
/// # Safety
/// `state` is null or points to null or to a state of this library.
pub unsafe fn get(c: &Component, call: &'static str, state: *mut *mut c_void) -> Result<(), EmbError> {
    store(slot(call, state)?, c.instance.state().clone());
    Ok(())
}

/// Set FMU state.
///
/// # Safety
/// `state` is null or a state of this library.
pub unsafe fn set(c: &mut Component, call: &'static str, state: *mut c_void) -> Result<(), EmbError> {
    c.instance.set_state(saved(call, state)?)
}

/// Free FMU state, leaving null behind.
///
/// # Safety
/// `state` is null or points to null or to a state of this library.
pub unsafe fn free(call: &'static str, state: *mut *mut c_void) -> Result<(), EmbError> {
    let state = slot(call, state)?;
    if !state.is_null() {
        drop(Box::from_raw(*state as *mut State));
        *state = std::ptr::null_mut();
    }
    Ok(())
}

/// The serialised size of a state.
///
/// # Safety
/// `state` is null or a state of this library; `size` is null or writable.
pub unsafe fn serialized_size(c: &Component, call: &'static str, state: *mut c_void, size: *mut usize) -> Result<(), EmbError> {
    let bytes = c.instance.serialize_state(saved(call, state)?);
    *size.as_mut().ok_or(EmbError::Fmi { call, reason: "null size pointer".into() })? = bytes.len();
    Ok(())
}

/// Serialise a state into `size` bytes at `out` (the size the function above gave).
///
/// # Safety
/// `state` is null or a state of this library; `out` is null or holds `size` writable bytes.
pub unsafe fn serialize(c: &Component, call: &'static str, state: *mut c_void, out: *mut u8, size: usize) -> Result<(), EmbError> {
    let bytes = c.instance.serialize_state(saved(call, state)?);
    if bytes.len() != size {
        return Err(EmbError::Fmi { call, reason: format!("size {size}, but the state takes {} bytes (see the serialised-size function)", bytes.len()) });
    }
    array_mut(call, out, size)?.copy_from_slice(&bytes);
    Ok(())
}

/// Deserialise `size` bytes into `*state`.
///
/// # Safety
/// `bytes` is null or holds `size` bytes; `state` is null or points to null or to a state of
/// this library.
pub unsafe fn deserialize(c: &Component, call: &'static str, bytes: *const u8, size: usize, state: *mut *mut c_void) -> Result<(), EmbError> {
    let restored = c.instance.deserialize_state(array(call, bytes, size)?)?;
    store(slot(call, state)?, restored);
    Ok(())
}
