//! FMU states in FMI 3.0: the same snapshots as in FMI 2.0, get, set, free, serialise and
//! deserialise.
#![allow(non_snake_case, clippy::missing_safety_doc)]

use super::call::{call, OK};
use super::state_table as rules;
use super::types::*;
use crate::fmi::fmu_state_calls;

// ---------------------------------------------------------------------------------------------
// FMU state: the same snapshots as FMI 2.

#[no_mangle]
pub unsafe extern "C" fn fmi3GetFMUState(instance: fmi3Instance, FMUState: *mut fmi3FMUState) -> fmi3Status {
    call(instance, rules::FMU_STATE, "fmi3GetFMUState", |inst, _| {
        fmu_state_calls::get(inst, FMUState, "FMUState")?;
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
        fmu_state_calls::free(inst, FMUState, "FMUState")?;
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
        fmu_state_calls::serialized_size(inst, FMUState, size)?;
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
        fmu_state_calls::serialize(inst, FMUState, serializedState, size)?;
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
        fmu_state_calls::deserialize(inst, serializedState, size, FMUState, "FMUState")?;
        OK
    })
}
