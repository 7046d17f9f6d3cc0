//! FMU states: get, set, free, serialise and deserialise (FMI 2.0 §2.1.8).
#![allow(non_snake_case, clippy::missing_safety_doc)]

use super::call::{call, OK};
use super::state_table as rules;
use super::types::*;
use crate::fmi::c_boundary::{check_array, slice};

#[no_mangle]
pub unsafe extern "C" fn fmi2GetFMUstate(c: fmi2Component, FMUstate: *mut fmi2FMUstate) -> fmi2Status {
    call(c, rules::FMU_STATE, "fmi2GetFMUstate", |inst| {
        if FMUstate.is_null() {
            return Err("FMUstate is NULL".into());
        }
        // The standard defines *FMUstate on entry: NULL for a new state, or a state this
        // instance handed out, to be overwritten.
        let state = inst.get_fmu_state(*FMUstate)?;
        *FMUstate = state;
        OK
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetFMUstate(c: fmi2Component, FMUstate: fmi2FMUstate) -> fmi2Status {
    call(c, rules::FMU_STATE, "fmi2SetFMUstate", |inst| {
        inst.set_fmu_state(FMUstate)?;
        OK
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2FreeFMUstate(c: fmi2Component, FMUstate: *mut fmi2FMUstate) -> fmi2Status {
    call(c, rules::FMU_STATE, "fmi2FreeFMUstate", |inst| {
        if FMUstate.is_null() {
            return Err("FMUstate is NULL".into());
        }
        let state = *FMUstate;
        if state.is_null() {
            return OK; // freeing nothing is allowed and does nothing
        }
        inst.free_fmu_state(state)?;
        *FMUstate = std::ptr::null_mut();
        OK
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
    c: fmi2Component,
    FMUstate: fmi2FMUstate,
    size: *mut size_t,
) -> fmi2Status {
    call(c, rules::FMU_STATE, "fmi2SerializedFMUstateSize", |inst| {
        if size.is_null() {
            return Err("size is NULL".into());
        }
        let bytes = inst.serialize_fmu_state(FMUstate)?;
        *size = bytes.len();
        OK
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SerializeFMUstate(
    c: fmi2Component,
    FMUstate: fmi2FMUstate,
    serializedState: *mut fmi2Byte,
    size: size_t,
) -> fmi2Status {
    call(c, rules::FMU_STATE, "fmi2SerializeFMUstate", |inst| {
        let bytes = inst.serialize_fmu_state(FMUstate)?;
        if size < bytes.len() {
            return Err(format!(
                "the buffer holds {size} bytes but the state needs {}",
                bytes.len()
            ));
        }
        check_array(serializedState.cast_const(), bytes.len(), "serializedState")?;
        // SAFETY: the importer's buffer holds `size >= bytes.len()` bytes; our Vec cannot
        // overlap it.
        std::ptr::copy_nonoverlapping(bytes.as_ptr(), serializedState as *mut u8, bytes.len());
        OK
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
    c: fmi2Component,
    serializedState: *const fmi2Byte,
    size: size_t,
    FMUstate: *mut fmi2FMUstate,
) -> fmi2Status {
    call(c, rules::FMU_STATE, "fmi2DeSerializeFMUstate", |inst| {
        if FMUstate.is_null() {
            return Err("FMUstate is NULL".into());
        }
        let bytes = slice(serializedState as *const u8, size, "serializedState")?;
        // *FMUstate is an output here and may be uninitialised: it is only written.
        let state = inst.deserialize_fmu_state(bytes)?;
        FMUstate.write(state);
        OK
    })
}
