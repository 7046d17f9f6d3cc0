//! FMI 2.0 Model Exchange (§3.2): the event iteration, the importer's solver setting time and
//! states and reading derivatives, event indicators and nominals.
#![allow(non_snake_case, clippy::missing_safety_doc)]

use super::call::{call, OK};
use super::state_table as rules;
use super::types::*;
use crate::fmi::c_boundary::{check_count, fill_array, slice, ModelArray};

#[no_mangle]
pub unsafe extern "C" fn fmi2EnterEventMode(c: fmi2Component) -> fmi2Status {
    call(c, rules::ENTER_EVENT_MODE, "fmi2EnterEventMode", |inst| {
        inst.enter_event_mode()?;
        OK
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2NewDiscreteStates(c: fmi2Component, eventInfo: *mut fmi2EventInfo) -> fmi2Status {
    call(c, rules::NEW_DISCRETE_STATES, "fmi2NewDiscreteStates", |inst| {
        if eventInfo.is_null() {
            return Err("eventInfo is NULL".into());
        }
        let update = inst.update_discrete_states()?;
        // The sampled parts settle in one iteration. They never set the continuous states, but
        // a controller sample changes their derivatives discontinuously: "values changed" makes
        // every importer restart its solver there (fmusim, for one, restarts only when told).
        eventInfo.write(fmi2EventInfo {
            newDiscreteStatesNeeded: fmi2False,
            terminateSimulation: fmi2False,
            nominalsOfContinuousStatesChanged: fmi2False,
            valuesOfContinuousStatesChanged: if update.dynamics_changed { fmi2True } else { fmi2False },
            nextEventTimeDefined: if update.next_event_time.is_some() {
                fmi2True
            } else {
                fmi2False
            },
            nextEventTime: update.next_event_time.unwrap_or(0.0),
        });
        OK
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2EnterContinuousTimeMode(c: fmi2Component) -> fmi2Status {
    call(
        c,
        rules::ENTER_CONTINUOUS_TIME_MODE,
        "fmi2EnterContinuousTimeMode",
        |inst| {
            inst.enter_continuous_time_mode()?;
            OK
        },
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi2CompletedIntegratorStep(
    c: fmi2Component,
    _noSetFMUStatePriorToCurrentPoint: fmi2Boolean,
    enterEventMode: *mut fmi2Boolean,
    terminateSimulation: *mut fmi2Boolean,
) -> fmi2Status {
    call(
        c,
        rules::COMPLETED_INTEGRATOR_STEP,
        "fmi2CompletedIntegratorStep",
        |inst| {
            if enterEventMode.is_null() || terminateSimulation.is_null() {
                return Err("enterEventMode or terminateSimulation is NULL".into());
            }
            inst.completed_integrator_step();
            // No step events: every switch has an event indicator, every sample a time event.
            enterEventMode.write(fmi2False);
            terminateSimulation.write(fmi2False);
            OK
        },
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetTime(c: fmi2Component, time: fmi2Real) -> fmi2Status {
    call(c, rules::SET_TIME, "fmi2SetTime", |inst| {
        inst.set_time(time)?;
        OK
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetContinuousStates(c: fmi2Component, x: *const fmi2Real, nx: size_t) -> fmi2Status {
    call(c, rules::SET_CONTINUOUS_STATES, "fmi2SetContinuousStates", |inst| {
        check_count(nx, inst.me_counts().0, "nx")?;
        let states = slice(x, nx, "x")?;
        inst.set_continuous_states(states)?;
        OK
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetContinuousStates(c: fmi2Component, x: *mut fmi2Real, nx: size_t) -> fmi2Status {
    call(c, rules::ME_INQUIRY, "fmi2GetContinuousStates", |inst| {
        fill_array(inst, ModelArray::ContinuousStates, x, nx, "nx")?;
        OK
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetDerivatives(c: fmi2Component, derivatives: *mut fmi2Real, nx: size_t) -> fmi2Status {
    call(c, rules::GET_DERIVATIVES, "fmi2GetDerivatives", |inst| {
        fill_array(inst, ModelArray::Derivatives, derivatives, nx, "nx")?;
        OK
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetEventIndicators(
    c: fmi2Component,
    eventIndicators: *mut fmi2Real,
    ni: size_t,
) -> fmi2Status {
    call(c, rules::ME_INQUIRY, "fmi2GetEventIndicators", |inst| {
        fill_array(inst, ModelArray::EventIndicators, eventIndicators, ni, "ni")?;
        OK
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetNominalsOfContinuousStates(
    c: fmi2Component,
    x_nominal: *mut fmi2Real,
    nx: size_t,
) -> fmi2Status {
    call(
        c,
        rules::GET_NOMINALS_OF_CONTINUOUS_STATES,
        "fmi2GetNominalsOfContinuousStates",
        |inst| {
            fill_array(inst, ModelArray::Nominals, x_nominal, nx, "nx")?;
            OK
        },
    )
}
