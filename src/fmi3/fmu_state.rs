//! FMU states in FMI 3.0: the same snapshots as in FMI 2.0, get, set, free, serialise and
//! deserialise.
#![allow(non_snake_case, clippy::missing_safety_doc)]

use super::call::{call, OK};
use super::state_table as rules;
use super::types::*;
use crate::fmi::c_boundary::{check_array, slice};

// ---------------------------------------------------------------------------------------------
// FMU state: the same snapshots as FMI 2.

#[no_mangle]
pub unsafe extern "C" fn fmi3GetFMUState(instance: fmi3Instance, FMUState: *mut fmi3FMUState) -> fmi3Status {
    call(instance, rules::FMU_STATE, "fmi3GetFMUState", |inst, _| {
        if FMUState.is_null() {
            return Err("FMUState is NULL".into());
        }
        let state = inst.get_fmu_state(*FMUState)?;
        *FMUState = state;
        OK
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SetFMUState(instance: fmi3Instance, FMUState: fmi3FMUState) -> fmi3Status {
    call(instance, rules::FMU_STATE, "fmi3SetFMUState", |inst, _| {
        inst.set_fmu_state(FMUState)?;
        OK
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3FreeFMUState(instance: fmi3Instance, FMUState: *mut fmi3FMUState) -> fmi3Status {
    call(instance, rules::FMU_STATE, "fmi3FreeFMUState", |inst, _| {
        if FMUState.is_null() {
            return Err("FMUState is NULL".into());
        }
        let state = *FMUState;
        if state.is_null() {
            return OK;
        }
        inst.free_fmu_state(state)?;
        *FMUState = std::ptr::null_mut();
        OK
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SerializedFMUStateSize(
    instance: fmi3Instance,
    FMUState: fmi3FMUState,
    size: *mut size_t,
) -> fmi3Status {
    call(instance, rules::FMU_STATE, "fmi3SerializedFMUStateSize", |inst, _| {
        if size.is_null() {
            return Err("size is NULL".into());
        }
        *size = inst.serialize_fmu_state(FMUState)?.len();
        OK
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SerializeFMUState(
    instance: fmi3Instance,
    FMUState: fmi3FMUState,
    serializedState: *mut fmi3Byte,
    size: size_t,
) -> fmi3Status {
    call(instance, rules::FMU_STATE, "fmi3SerializeFMUState", |inst, _| {
        let bytes = inst.serialize_fmu_state(FMUState)?;
        if size < bytes.len() {
            return Err(format!(
                "the buffer holds {size} bytes but the state needs {}",
                bytes.len()
            ));
        }
        check_array(serializedState.cast_const(), bytes.len(), "serializedState")?;
        // SAFETY: the importer's buffer holds at least bytes.len() bytes; ours cannot overlap it.
        std::ptr::copy_nonoverlapping(bytes.as_ptr(), serializedState, bytes.len());
        OK
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3DeserializeFMUState(
    instance: fmi3Instance,
    serializedState: *const fmi3Byte,
    size: size_t,
    FMUState: *mut fmi3FMUState,
) -> fmi3Status {
    call(instance, rules::FMU_STATE, "fmi3DeserializeFMUState", |inst, _| {
        if FMUState.is_null() {
            return Err("FMUState is NULL".into());
        }
        let bytes = slice(serializedState, size, "serializedState")?;
        let state = inst.deserialize_fmu_state(bytes)?;
        FMUState.write(state);
        OK
    })
}
