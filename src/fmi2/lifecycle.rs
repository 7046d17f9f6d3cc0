//! The FMI 2.0 lifecycle: version and types platform, instantiation (the model chosen by the
//! GUID, the interface by `fmuType`), freeing, debug logging, the experiment, initialisation,
//! termination and reset.
#![allow(non_snake_case, clippy::missing_safety_doc)]

use super::call::Fmi2Instance;
use super::call::{call, Fmi2Log, OK};
use super::model_description::guid;
use super::state_table as rules;
use super::types::*;
use crate::fmi::c_boundary::{c_str, free_instance, instance_name, panic_message, set_debug_logging};
use crate::fmi::logging::{Category, Logger, Status};
use crate::fmi::registry::KeyTable;
use crate::fmi::{FmiState, Interface};
use libc::c_char;
use std::ffi::CStr;
use std::io::Write;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::OnceLock;

static TYPES_PLATFORM: &CStr = c"default";
static VERSION: &CStr = c"2.0";

#[no_mangle]
pub unsafe extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
    TYPES_PLATFORM.as_ptr()
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetVersion() -> *const c_char {
    VERSION.as_ptr()
}

#[no_mangle]
pub unsafe extern "C" fn fmi2Instantiate(
    instanceName: fmi2String,
    fmuType: fmi2TypeRaw,
    fmuGUID: fmi2String,
    fmuResourceLocation: fmi2String,
    functions: *const fmi2CallbackFunctions,
    _visible: fmi2Boolean,
    loggingOn: fmi2Boolean,
) -> fmi2Component {
    instantiate(
        instanceName,
        fmuType,
        fmuGUID,
        fmuResourceLocation,
        functions,
        loggingOn,
        || {},
    )
}

/// The logger of a new instance: the importer's callback, under the instance's name ("(unnamed)"
/// when the name is NULL or not UTF-8, which `fmi2Instantiate` then refuses).
///
/// # Safety
/// `instanceName` is NULL or a NUL-terminated string.
unsafe fn importer_logger(
    callbacks: &fmi2CallbackFunctions,
    instanceName: fmi2String,
    loggingOn: fmi2Boolean,
) -> Logger {
    let name = c_str(instanceName, "instanceName").unwrap_or("(unnamed)");
    Logger::new(
        Fmi2Log::sink(callbacks.logger, callbacks.componentEnvironment, name),
        loggingOn != fmi2False,
    )
}

/// The models of this binary by their FMI 2.0 GUID.
fn models_by_guid() -> &'static KeyTable {
    static TABLE: OnceLock<KeyTable> = OnceLock::new();
    TABLE.get_or_init(|| KeyTable::new("GUID", guid, crate::exported_models()))
}

/// The body of `fmi2Instantiate`. `fault` runs inside the panic frame just before the instance
/// is handed out; it does nothing except for [`super::testing::instantiate_with_panic`].
///
/// The resource location is not looked at: the FMUs need no resources, and importers pass
/// every form (NULL, empty, plain paths, URIs of any scheme), so none is a reason to refuse.
pub(crate) unsafe fn instantiate(
    instanceName: fmi2String,
    fmuType: fmi2TypeRaw,
    fmuGUID: fmi2String,
    _fmuResourceLocation: fmi2String,
    functions: *const fmi2CallbackFunctions,
    loggingOn: fmi2Boolean,
    fault: impl FnOnce(),
) -> fmi2Component {
    catch_unwind(AssertUnwindSafe(|| {
        if functions.is_null() {
            // No logger to tell: stderr is the only channel left (a closed stderr is ignored).
            let _ = writeln!(
                std::io::stderr(),
                "fmi2Instantiate: the callback functions are NULL; no instance created"
            );
            return std::ptr::null_mut();
        }
        // SAFETY: non-NULL and provided by the importer for the duration of the call; the
        // struct is copied.
        let callbacks = *functions;
        // A NULL logger is accepted (as by the FMI reference FMUs): the instance reports nothing.
        let logger = importer_logger(&callbacks, instanceName, loggingOn);
        let refuse = |logger: &Logger, message: String| {
            logger.error(&format!("fmi2Instantiate: {message}; no instance created"));
            std::ptr::null_mut()
        };
        if let Err(e) = instance_name(instanceName) {
            return refuse(&logger, e);
        }
        let interface = match fmuType {
            t if t == fmi2ModelExchange => Interface::ModelExchange,
            t if t == fmi2CoSimulation => Interface::CoSimulation,
            other => {
                return refuse(
                    &logger,
                    format!("fmuType {other} is neither fmi2ModelExchange (0) nor fmi2CoSimulation (1)"),
                )
            }
        };
        let create = match c_str(fmuGUID, "fmuGUID").and_then(|g| models_by_guid().constructor(g)) {
            Ok(create) => create,
            Err(e) => return refuse(&logger, e),
        };
        let instance = Box::new(Fmi2Instance {
            instance: create(logger, interface),
        });
        fault();
        Box::into_raw(instance) as fmi2Component
    }))
    .unwrap_or_else(|payload| {
        let message = format!(
            "fmi2Instantiate: internal error (panic: {}); no instance created",
            panic_message(&*payload)
        );
        // Reported through the importer's logger if there is one; neither that nor stderr may
        // take the process down.
        let _ = catch_unwind(AssertUnwindSafe(|| {
            let logged = match functions.as_ref() {
                Some(callbacks) if callbacks.logger.is_some() => {
                    let logger = importer_logger(callbacks, instanceName, loggingOn);
                    logger.log(Status::Fatal, Category::Error, &message);
                    true
                }
                _ => false,
            };
            if !logged {
                let _ = writeln!(std::io::stderr(), "{message}");
            }
        }));
        std::ptr::null_mut()
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2FreeInstance(c: fmi2Component) {
    free_instance(c as *mut Fmi2Instance, "fmi2FreeInstance", |i| {
        i.instance.take_injected_panic()
    });
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetDebugLogging(
    c: fmi2Component,
    loggingOn: fmi2Boolean,
    nCategories: size_t,
    categories: *const fmi2String,
) -> fmi2Status {
    call(c, rules::SET_DEBUG_LOGGING, "fmi2SetDebugLogging", |inst| {
        set_debug_logging(inst, loggingOn != fmi2False, categories, nCategories)?;
        OK
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetupExperiment(
    c: fmi2Component,
    _toleranceDefined: fmi2Boolean,
    _tolerance: fmi2Real,
    startTime: fmi2Real,
    stopTimeDefined: fmi2Boolean,
    stopTime: fmi2Real,
) -> fmi2Status {
    call(c, rules::SETUP_EXPERIMENT, "fmi2SetupExperiment", |inst| {
        // The integrator tolerance is the parameter plant.solver.rtol; the master's tolerance,
        // meant for its own error control, is not applied to the FMU's internal solver.
        let stop = (stopTimeDefined != fmi2False).then_some(stopTime);
        inst.setup_experiment(startTime, stop)?;
        OK
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2EnterInitializationMode(c: fmi2Component) -> fmi2Status {
    call(
        c,
        rules::ENTER_INITIALIZATION_MODE,
        "fmi2EnterInitializationMode",
        |inst| {
            inst.enter_initialization_mode()?;
            OK
        },
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi2ExitInitializationMode(c: fmi2Component) -> fmi2Status {
    call(
        c,
        rules::EXIT_INITIALIZATION_MODE,
        "fmi2ExitInitializationMode",
        |inst| {
            inst.exit_initialization_mode()?;
            OK
        },
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi2Terminate(c: fmi2Component) -> fmi2Status {
    call(c, rules::TERMINATE, "fmi2Terminate", |inst| {
        inst.set_fmi_state(FmiState::Terminated);
        OK
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2Reset(c: fmi2Component) -> fmi2Status {
    call(c, rules::RESET, "fmi2Reset", |inst| {
        inst.reset();
        OK
    })
}
