//! FMI 2.0 Co-Simulation: the communication step, and what these FMUs refuse or answer
//! trivially (input and output derivatives, asynchronous steps, status queries).
#![allow(non_snake_case, clippy::missing_safety_doc)]

use super::call::{call, OK};
use super::state_table as rules;
use super::types::*;
use crate::fmi::instance::FmuInstance;

#[no_mangle]
pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
    c: fmi2Component,
    _vr: *const fmi2ValueReference,
    _nvr: size_t,
    _order: *const fmi2Integer,
    _value: *const fmi2Real,
) -> fmi2Status {
    call(
        c,
        rules::SET_REAL_INPUT_DERIVATIVES,
        "fmi2SetRealInputDerivatives",
        |_| Err("not provided (canInterpolateInputs = false): inputs are held constant over a step".into()),
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
    c: fmi2Component,
    _vr: *const fmi2ValueReference,
    _nvr: size_t,
    _order: *const fmi2Integer,
    _value: *mut fmi2Real,
) -> fmi2Status {
    call(
        c,
        rules::GET_REAL_OUTPUT_DERIVATIVES,
        "fmi2GetRealOutputDerivatives",
        |_| Err("not provided (maxOutputDerivativeOrder = 0)".into()),
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi2DoStep(
    c: fmi2Component,
    currentCommunicationPoint: fmi2Real,
    communicationStepSize: fmi2Real,
    _noSetFMUStatePriorToCurrentCommunicationPoint: fmi2Boolean,
) -> fmi2Status {
    call(c, rules::DO_STEP, "fmi2DoStep", |inst| {
        inst.do_step(currentCommunicationPoint, communicationStepSize)?;
        OK
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2CancelStep(c: fmi2Component) -> fmi2Status {
    // fmi2DoStep never returns fmi2Pending, so there is never a step to cancel: the state
    // machine refuses this call in every reachable state.
    call(c, rules::CANCEL_STEP, "fmi2CancelStep", |_| OK)
}

/// Status queries: only the kinds that mean something for a synchronous FMU answer fmi2OK;
/// the others answer fmi2Discard ("not available"), which does not change the state. A NULL
/// value pointer is an error like every other NULL argument (docs/model.md §7).
unsafe fn status_query<T>(
    c: fmi2Component,
    name: &str,
    value: *mut T,
    body: impl FnOnce(&mut dyn FmuInstance) -> fmi2Status,
) -> fmi2Status {
    call(c, rules::GET_STATUS, name, |inst| {
        if value.is_null() {
            return Err("value is NULL".into());
        }
        Ok(body(inst))
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetStatus(c: fmi2Component, s: fmi2StatusKindRaw, value: *mut fmi2Status) -> fmi2Status {
    status_query(c, "fmi2GetStatus", value, |_| {
        if s == fmi2DoStepStatus {
            value.write(fmi2Status::fmi2OK);
            fmi2Status::fmi2OK
        } else {
            fmi2Status::fmi2Discard
        }
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetRealStatus(c: fmi2Component, s: fmi2StatusKindRaw, value: *mut fmi2Real) -> fmi2Status {
    status_query(c, "fmi2GetRealStatus", value, |inst| {
        if s == fmi2LastSuccessfulTime {
            value.write(inst.time());
            fmi2Status::fmi2OK
        } else {
            fmi2Status::fmi2Discard
        }
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetIntegerStatus(
    c: fmi2Component,
    _s: fmi2StatusKindRaw,
    value: *mut fmi2Integer,
) -> fmi2Status {
    status_query(c, "fmi2GetIntegerStatus", value, |_| fmi2Status::fmi2Discard)
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetBooleanStatus(
    c: fmi2Component,
    s: fmi2StatusKindRaw,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    status_query(c, "fmi2GetBooleanStatus", value, |_| {
        if s == fmi2Terminated {
            // The FMU never asks the master to stop.
            value.write(fmi2False);
            fmi2Status::fmi2OK
        } else {
            fmi2Status::fmi2Discard
        }
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetStringStatus(
    c: fmi2Component,
    _s: fmi2StatusKindRaw,
    value: *mut fmi2String,
) -> fmi2Status {
    status_query(c, "fmi2GetStringStatus", value, |_| fmi2Status::fmi2Discard)
}
