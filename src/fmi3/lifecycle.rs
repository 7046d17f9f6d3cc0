//! The FMI 3.0 lifecycle: version, the three instantiate functions (the model chosen by the
//! instantiation token), freeing, debug logging, initialisation, Event Mode, termination and
//! reset.
#![allow(non_snake_case, clippy::missing_safety_doc, clippy::too_many_arguments)]

use super::call::{call, Fmi3Instance, Fmi3Log, OK};
use super::model_description::instantiation_token;
use super::state_table as rules;
use super::types::*;
use crate::fmi::c_boundary::{c_str, free_instance, instance_name, panic_message, set_debug_logging};
use crate::fmi::logging::Logger;
use crate::fmi::registry::KeyTable;
use crate::fmi::{FmiState, Interface};
use libc::c_char;
use std::ffi::CStr;
use std::io::Write;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::OnceLock;

static VERSION: &CStr = c"3.0";
#[no_mangle]
pub unsafe extern "C" fn fmi3GetVersion() -> *const c_char {
    VERSION.as_ptr()
}

/// The models of this binary by their FMI 3.0 instantiation token.
fn models_by_token() -> &'static KeyTable {
    static TABLE: OnceLock<KeyTable> = OnceLock::new();
    TABLE.get_or_init(|| KeyTable::new("instantiationToken", instantiation_token, crate::exported_models()))
}

/// The body of the three instantiate functions.
unsafe fn instantiate(
    name_fn: &str,
    instanceName: fmi3String,
    instantiationToken: fmi3String,
    loggingOn: fmi3Boolean,
    instanceEnvironment: fmi3InstanceEnvironment,
    logMessage: fmi3LogMessageCallback,
    interface: Interface,
    event_mode_used: bool,
) -> fmi3Instance {
    catch_unwind(AssertUnwindSafe(|| {
        let logger = Logger::new(Fmi3Log::sink(logMessage, instanceEnvironment), loggingOn != fmi3False);
        let refuse = |logger: &Logger, message: String| {
            logger.error(&format!("{name_fn}: {message}; no instance created"));
            std::ptr::null_mut()
        };
        if let Err(e) = instance_name(instanceName) {
            return refuse(&logger, e);
        }
        let create =
            match c_str(instantiationToken, "instantiationToken").and_then(|t| models_by_token().constructor(t)) {
                Ok(create) => create,
                Err(e) => return refuse(&logger, e),
            };
        let instance = Box::new(Fmi3Instance {
            instance: create(logger, interface),
            event_mode_used,
        });
        Box::into_raw(instance) as fmi3Instance
    }))
    .unwrap_or_else(|payload| {
        let _ = writeln!(
            std::io::stderr(),
            "{name_fn}: internal error (panic: {}); no instance created",
            panic_message(&*payload)
        );
        std::ptr::null_mut()
    })
}

/// The resource path is not looked at: the FMUs need no resources (docs/model.md §7).
#[no_mangle]
pub unsafe extern "C" fn fmi3InstantiateModelExchange(
    instanceName: fmi3String,
    instantiationToken: fmi3String,
    _resourcePath: fmi3String,
    _visible: fmi3Boolean,
    loggingOn: fmi3Boolean,
    instanceEnvironment: fmi3InstanceEnvironment,
    logMessage: fmi3LogMessageCallback,
) -> fmi3Instance {
    instantiate(
        "fmi3InstantiateModelExchange",
        instanceName,
        instantiationToken,
        loggingOn,
        instanceEnvironment,
        logMessage,
        Interface::ModelExchange,
        false,
    )
}

/// `earlyReturnAllowed` and the intermediate-update callback are accepted and never used: a
/// step always completes (no early return, no intermediate update). `eventModeUsed` is honoured
/// (Event Mode after initialisation), though the models never need an event in Co-Simulation.
#[no_mangle]
pub unsafe extern "C" fn fmi3InstantiateCoSimulation(
    instanceName: fmi3String,
    instantiationToken: fmi3String,
    _resourcePath: fmi3String,
    _visible: fmi3Boolean,
    loggingOn: fmi3Boolean,
    eventModeUsed: fmi3Boolean,
    _earlyReturnAllowed: fmi3Boolean,
    _requiredIntermediateVariables: *const fmi3ValueReference,
    _nRequiredIntermediateVariables: size_t,
    instanceEnvironment: fmi3InstanceEnvironment,
    logMessage: fmi3LogMessageCallback,
    _intermediateUpdate: fmi3IntermediateUpdateCallback,
) -> fmi3Instance {
    instantiate(
        "fmi3InstantiateCoSimulation",
        instanceName,
        instantiationToken,
        loggingOn,
        instanceEnvironment,
        logMessage,
        Interface::CoSimulation,
        eventModeUsed != fmi3False,
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi3InstantiateScheduledExecution(
    _instanceName: fmi3String,
    _instantiationToken: fmi3String,
    _resourcePath: fmi3String,
    _visible: fmi3Boolean,
    loggingOn: fmi3Boolean,
    instanceEnvironment: fmi3InstanceEnvironment,
    logMessage: fmi3LogMessageCallback,
    _clockUpdate: fmi3ClockUpdateCallback,
    _lockPreemption: fmi3LockPreemptionCallback,
    _unlockPreemption: fmi3UnlockPreemptionCallback,
) -> fmi3Instance {
    let _ = catch_unwind(AssertUnwindSafe(|| {
        Logger::new(Fmi3Log::sink(logMessage, instanceEnvironment), loggingOn != fmi3False).error(
            "fmi3InstantiateScheduledExecution: this FMU offers Model Exchange and Co-Simulation, not Scheduled Execution; no instance created",
        );
    }));
    std::ptr::null_mut()
}

#[no_mangle]
pub unsafe extern "C" fn fmi3FreeInstance(instance: fmi3Instance) {
    free_instance(instance as *mut Fmi3Instance, "fmi3FreeInstance", |i| {
        i.instance.take_injected_panic()
    });
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SetDebugLogging(
    instance: fmi3Instance,
    loggingOn: fmi3Boolean,
    nCategories: size_t,
    categories: *const fmi3String,
) -> fmi3Status {
    call(instance, rules::SET_DEBUG_LOGGING, "fmi3SetDebugLogging", |inst, _| {
        set_debug_logging(inst, loggingOn != fmi3False, categories, nCategories)?;
        OK
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3EnterInitializationMode(
    instance: fmi3Instance,
    _toleranceDefined: fmi3Boolean,
    _tolerance: fmi3Float64,
    startTime: fmi3Float64,
    stopTimeDefined: fmi3Boolean,
    stopTime: fmi3Float64,
) -> fmi3Status {
    call(
        instance,
        rules::ENTER_INITIALIZATION_MODE,
        "fmi3EnterInitializationMode",
        |inst, _| {
            // As in FMI 2: the tolerance is the parameter plant.solver.rtol, not the master's.
            let stop = (stopTimeDefined != fmi3False).then_some(stopTime);
            inst.setup_experiment(startTime, stop)?;
            inst.enter_initialization_mode()?;
            OK
        },
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi3ExitInitializationMode(instance: fmi3Instance) -> fmi3Status {
    call(
        instance,
        rules::EXIT_INITIALIZATION_MODE,
        "fmi3ExitInitializationMode",
        |inst, event_mode_used| {
            inst.exit_initialization_mode()?;
            if *event_mode_used && inst.interface() == Interface::CoSimulation {
                inst.set_fmi_state(FmiState::EventMode);
            }
            OK
        },
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi3EnterEventMode(instance: fmi3Instance) -> fmi3Status {
    call(
        instance,
        rules::ENTER_EVENT_MODE,
        "fmi3EnterEventMode",
        |inst, event_mode_used| {
            if inst.interface() == Interface::CoSimulation && !*event_mode_used {
                return Err("the instance was created with eventModeUsed = false".into());
            }
            inst.enter_event_mode()?;
            OK
        },
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi3Terminate(instance: fmi3Instance) -> fmi3Status {
    call(instance, rules::TERMINATE, "fmi3Terminate", |inst, _| {
        inst.set_fmi_state(FmiState::Terminated);
        OK
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3Reset(instance: fmi3Instance) -> fmi3Status {
    call(instance, rules::RESET, "fmi3Reset", |inst, _| {
        inst.reset();
        OK
    })
}
