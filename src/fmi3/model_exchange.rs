//! FMI 3.0 Model Exchange (§3.2) and the discrete-state update that Co-Simulation with
//! eventModeUsed shares: the importer's solver setting time and states and reading
//! derivatives, event indicators and nominals.
#![allow(non_snake_case, clippy::missing_safety_doc, clippy::too_many_arguments)]

use super::call::{call, put, OK};
use super::state_table as rules;
use super::types::*;
use crate::fmi::c_boundary::{check_count, fill_array, slice, ModelArray};
use crate::fmi::model::EventUpdate;
use crate::fmi::state_machine::CallRule;
use crate::fmi::Interface;

#[no_mangle]
pub unsafe extern "C" fn fmi3EvaluateDiscreteStates(instance: fmi3Instance) -> fmi3Status {
    // No clocked partitions: nothing to evaluate.
    call(
        instance,
        rules::UPDATE_DISCRETE_STATES,
        "fmi3EvaluateDiscreteStates",
        |_, _| OK,
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi3UpdateDiscreteStates(
    instance: fmi3Instance,
    discreteStatesNeedUpdate: *mut fmi3Boolean,
    terminateSimulation: *mut fmi3Boolean,
    nominalsOfContinuousStatesChanged: *mut fmi3Boolean,
    valuesOfContinuousStatesChanged: *mut fmi3Boolean,
    nextEventTimeDefined: *mut fmi3Boolean,
    nextEventTime: *mut fmi3Float64,
) -> fmi3Status {
    call(
        instance,
        rules::UPDATE_DISCRETE_STATES,
        "fmi3UpdateDiscreteStates",
        |inst, _| {
            for (p, what) in [
                (discreteStatesNeedUpdate, "discreteStatesNeedUpdate"),
                (terminateSimulation, "terminateSimulation"),
                (nominalsOfContinuousStatesChanged, "nominalsOfContinuousStatesChanged"),
                (valuesOfContinuousStatesChanged, "valuesOfContinuousStatesChanged"),
                (nextEventTimeDefined, "nextEventTimeDefined"),
            ] {
                if p.is_null() {
                    return Err(format!("{what} is NULL"));
                }
            }
            // Model Exchange: the sampled parts due now run. Co-Simulation with event mode: the
            // samples run inside fmi3DoStep, so there is nothing to update here.
            let update = match inst.interface() {
                Interface::ModelExchange => inst.update_discrete_states()?,
                Interface::CoSimulation => EventUpdate {
                    next_event_time: None,
                    dynamics_changed: false,
                },
            };
            let next = update.next_event_time;
            put(discreteStatesNeedUpdate, fmi3False, "discreteStatesNeedUpdate")?;
            put(terminateSimulation, fmi3False, "terminateSimulation")?;
            put(
                nominalsOfContinuousStatesChanged,
                fmi3False,
                "nominalsOfContinuousStatesChanged",
            )?;
            // A controller sample changes the state derivatives discontinuously: "values
            // changed" makes every importer restart its solver there.
            put(
                valuesOfContinuousStatesChanged,
                if update.dynamics_changed { fmi3True } else { fmi3False },
                "valuesOfContinuousStatesChanged",
            )?;
            put(
                nextEventTimeDefined,
                if next.is_some() { fmi3True } else { fmi3False },
                "nextEventTimeDefined",
            )?;
            if let Some(t) = next {
                put(nextEventTime, t, "nextEventTime")?;
            }
            OK
        },
    )
}

// ---------------------------------------------------------------------------------------------
// Model Exchange

#[no_mangle]
pub unsafe extern "C" fn fmi3EnterContinuousTimeMode(instance: fmi3Instance) -> fmi3Status {
    call(
        instance,
        rules::ENTER_CONTINUOUS_TIME_MODE,
        "fmi3EnterContinuousTimeMode",
        |inst, _| {
            inst.enter_continuous_time_mode()?;
            OK
        },
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi3CompletedIntegratorStep(
    instance: fmi3Instance,
    _noSetFMUStatePriorToCurrentPoint: fmi3Boolean,
    enterEventMode: *mut fmi3Boolean,
    terminateSimulation: *mut fmi3Boolean,
) -> fmi3Status {
    call(
        instance,
        rules::CONTINUOUS_TIME,
        "fmi3CompletedIntegratorStep",
        |inst, _| {
            if enterEventMode.is_null() || terminateSimulation.is_null() {
                return Err("enterEventMode or terminateSimulation is NULL".into());
            }
            inst.completed_integrator_step();
            put(enterEventMode, fmi3False, "enterEventMode")?;
            put(terminateSimulation, fmi3False, "terminateSimulation")?;
            OK
        },
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SetTime(instance: fmi3Instance, time: fmi3Float64) -> fmi3Status {
    call(instance, rules::SET_TIME, "fmi3SetTime", |inst, _| {
        inst.set_time(time)?;
        OK
    })
}

/// An exported getter of a Model Exchange array: [`fill_array`] in the frame of [`call`].
unsafe fn model_array(
    instance: fmi3Instance,
    rule: CallRule,
    name: &str,
    array: ModelArray,
    out: *mut fmi3Float64,
    n: usize,
    count_name: &str,
) -> fmi3Status {
    call(instance, rule, name, |inst, _| {
        fill_array(inst, array, out, n, count_name)?;
        OK
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SetContinuousStates(
    instance: fmi3Instance,
    continuousStates: *const fmi3Float64,
    nContinuousStates: size_t,
) -> fmi3Status {
    call(
        instance,
        rules::CONTINUOUS_TIME,
        "fmi3SetContinuousStates",
        |inst, _| {
            check_count(nContinuousStates, inst.me_counts().0, "nContinuousStates")?;
            inst.set_continuous_states(slice(continuousStates, nContinuousStates, "continuousStates")?)?;
            OK
        },
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi3GetContinuousStateDerivatives(
    instance: fmi3Instance,
    derivatives: *mut fmi3Float64,
    nContinuousStates: size_t,
) -> fmi3Status {
    model_array(
        instance,
        rules::ME_INQUIRY,
        "fmi3GetContinuousStateDerivatives",
        ModelArray::Derivatives,
        derivatives,
        nContinuousStates,
        "nContinuousStates",
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi3GetEventIndicators(
    instance: fmi3Instance,
    eventIndicators: *mut fmi3Float64,
    nEventIndicators: size_t,
) -> fmi3Status {
    model_array(
        instance,
        rules::ME_INQUIRY,
        "fmi3GetEventIndicators",
        ModelArray::EventIndicators,
        eventIndicators,
        nEventIndicators,
        "nEventIndicators",
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi3GetContinuousStates(
    instance: fmi3Instance,
    continuousStates: *mut fmi3Float64,
    nContinuousStates: size_t,
) -> fmi3Status {
    model_array(
        instance,
        rules::ME_INQUIRY,
        "fmi3GetContinuousStates",
        ModelArray::ContinuousStates,
        continuousStates,
        nContinuousStates,
        "nContinuousStates",
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi3GetNominalsOfContinuousStates(
    instance: fmi3Instance,
    nominals: *mut fmi3Float64,
    nContinuousStates: size_t,
) -> fmi3Status {
    model_array(
        instance,
        rules::GET_NOMINALS_OF_CONTINUOUS_STATES,
        "fmi3GetNominalsOfContinuousStates",
        ModelArray::Nominals,
        nominals,
        nContinuousStates,
        "nContinuousStates",
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi3GetNumberOfEventIndicators(
    instance: fmi3Instance,
    nEventIndicators: *mut size_t,
) -> fmi3Status {
    call(
        instance,
        rules::GET_NUMBER_OF,
        "fmi3GetNumberOfEventIndicators",
        |inst, _| {
            put(nEventIndicators, inst.me_counts().1, "nEventIndicators")?;
            OK
        },
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi3GetNumberOfContinuousStates(
    instance: fmi3Instance,
    nContinuousStates: *mut size_t,
) -> fmi3Status {
    call(
        instance,
        rules::GET_NUMBER_OF,
        "fmi3GetNumberOfContinuousStates",
        |inst, _| {
            put(nContinuousStates, inst.me_counts().0, "nContinuousStates")?;
            OK
        },
    )
}
