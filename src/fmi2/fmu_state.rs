//! FMU states: get, set, free, serialise and deserialise (FMI 2.0 §2.1.8).
#![allow(non_snake_case, clippy::missing_safety_doc)]

use super::call::{call, OK};
use super::state_table as rules;
use super::types::*;
use crate::fmi::fmu_state_calls;

#[no_mangle]
pub unsafe extern "C" fn fmi2GetFMUstate(c: fmi2Component, FMUstate: *mut fmi2FMUstate) -> fmi2Status {
    call(c, rules::FMU_STATE, "fmi2GetFMUstate", |inst| {
        fmu_state_calls::get(inst, FMUstate, "FMUstate")?;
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
        fmu_state_calls::free(inst, FMUstate, "FMUstate")?;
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
        fmu_state_calls::serialized_size(inst, FMUstate, size)?;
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
        fmu_state_calls::serialize(inst, FMUstate, serializedState.cast(), size)?;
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
        fmu_state_calls::deserialize(inst, serializedState.cast(), size, FMUstate, "FMUstate")?;
        OK
    })
}
