//! FMI 3.0 Co-Simulation: Step Mode and the communication step.
#![allow(non_snake_case, clippy::missing_safety_doc, clippy::too_many_arguments)]

use super::call::{call, put, OK};
use super::state_table as rules;
use super::types::*;
use crate::fmi::FmiState;

// ---------------------------------------------------------------------------------------------
// Co-Simulation

#[no_mangle]
pub unsafe extern "C" fn fmi3EnterStepMode(instance: fmi3Instance) -> fmi3Status {
    call(instance, rules::ENTER_STEP_MODE, "fmi3EnterStepMode", |inst, _| {
        inst.set_fmi_state(FmiState::StepMode);
        OK
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3GetOutputDerivatives(
    instance: fmi3Instance,
    _valueReferences: *const fmi3ValueReference,
    _nValueReferences: size_t,
    _orders: *const fmi3Int32,
    _values: *mut fmi3Float64,
    _nValues: size_t,
) -> fmi3Status {
    call(
        instance,
        rules::GET_OUTPUT_DERIVATIVES,
        "fmi3GetOutputDerivatives",
        |_, _| Err("not provided (maxOutputDerivativeOrder = 0)".into()),
    )
}

/// A step always completes: no event handling is needed, no early return.
#[no_mangle]
pub unsafe extern "C" fn fmi3DoStep(
    instance: fmi3Instance,
    currentCommunicationPoint: fmi3Float64,
    communicationStepSize: fmi3Float64,
    _noSetFMUStatePriorToCurrentCommunicationPoint: fmi3Boolean,
    eventHandlingNeeded: *mut fmi3Boolean,
    terminateSimulation: *mut fmi3Boolean,
    earlyReturn: *mut fmi3Boolean,
    lastSuccessfulTime: *mut fmi3Float64,
) -> fmi3Status {
    call(instance, rules::DO_STEP, "fmi3DoStep", |inst, _| {
        for (p, what) in [
            (eventHandlingNeeded, "eventHandlingNeeded"),
            (terminateSimulation, "terminateSimulation"),
            (earlyReturn, "earlyReturn"),
        ] {
            if p.is_null() {
                return Err(format!("{what} is NULL"));
            }
        }
        if lastSuccessfulTime.is_null() {
            return Err("lastSuccessfulTime is NULL".into());
        }
        inst.do_step(currentCommunicationPoint, communicationStepSize)?;
        put(eventHandlingNeeded, fmi3False, "eventHandlingNeeded")?;
        put(terminateSimulation, fmi3False, "terminateSimulation")?;
        put(earlyReturn, fmi3False, "earlyReturn")?;
        put(lastSuccessfulTime, inst.time(), "lastSuccessfulTime")?;
        OK
    })
}
