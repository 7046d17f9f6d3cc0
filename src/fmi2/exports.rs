//! The 34 functions a co-simulation importer loads. Each one converts its C arguments (checking
//! every pointer), checks the state machine, calls into the instance, and turns an error into a
//! logged message and `fmi2Error`. Panics are caught here and answered with `fmi2Fatal`, so none
//! crosses the C boundary.
#![allow(non_snake_case, clippy::missing_safety_doc)]

use super::instance::{Common, Slave};
use super::logging::{Category, Logger};
use super::registry;
use super::resources::resource_directory;
use super::state_machine::{FmiState, Function};
use super::types::*;
use std::ffi::{c_char, CStr};
use std::panic::{catch_unwind, AssertUnwindSafe};

/// What `fmi2Component` points to.
pub struct Instance {
    pub common: Common,
    pub slave: Box<dyn Slave>,
}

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

/// Reads a C string argument; NULL and invalid UTF-8 are errors naming the argument.
unsafe fn c_str<'a>(p: *const c_char, what: &str) -> Result<&'a str, String> {
    if p.is_null() {
        return Err(format!("{what} is NULL"));
    }
    CStr::from_ptr(p)
        .to_str()
        .map_err(|_| format!("{what} is not valid UTF-8"))
}

/// A slice from an importer's array; NULL is allowed only for zero length.
unsafe fn slice<'a, T>(p: *const T, n: usize, what: &str) -> Result<&'a [T], String> {
    if n == 0 {
        Ok(&[])
    } else if p.is_null() {
        Err(format!("{what} is NULL but {n} elements were announced"))
    } else if n > (isize::MAX as usize) / std::mem::size_of::<T>().max(1) {
        Err(format!("{what}: {n} elements is not a possible array length"))
    } else {
        Ok(std::slice::from_raw_parts(p, n))
    }
}

unsafe fn slice_mut<'a, T>(p: *mut T, n: usize, what: &str) -> Result<&'a mut [T], String> {
    if n == 0 {
        Ok(&mut [])
    } else if p.is_null() {
        Err(format!("{what} is NULL but {n} elements were announced"))
    } else if n > (isize::MAX as usize) / std::mem::size_of::<T>().max(1) {
        Err(format!("{what}: {n} elements is not a possible array length"))
    } else {
        Ok(std::slice::from_raw_parts_mut(p, n))
    }
}

fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".into())
}

/// The panic of the test hooks in [`super::testing`].
pub(crate) fn injected_panic(name: &str) -> ! {
    panic!("{name}: panic injected by pneumatic_robot::fmi2::testing")
}

/// The common frame of every function that takes an instance.
fn call(
    c: fmi2Component,
    function: Function,
    name: &str,
    body: impl FnOnce(&mut Instance) -> Result<fmi2Status, String>,
) -> fmi2Status {
    if c.is_null() {
        return fmi2Status::fmi2Error;
    }
    // SAFETY: a non-NULL component is what fmi2Instantiate returned (the standard forbids
    // passing anything else) and is not used concurrently by the importer.
    let instance = unsafe { &mut *(c as *mut Instance) };
    let result = catch_unwind(AssertUnwindSafe(|| {
        if instance.common.logger.is_enabled(Category::Calls) {
            instance.common.logger.log(fmi2Status::fmi2OK, Category::Calls, name);
        }
        if std::mem::take(&mut instance.common.panic_on_next_call) {
            injected_panic(name);
        }
        instance.common.check_state(function, name)?;
        body(instance)
    }));
    match result {
        Ok(Ok(status)) => status,
        Ok(Err(message)) => {
            if instance.common.state != FmiState::Fatal {
                instance.common.state = FmiState::Error;
            }
            if message.starts_with("fmi2") {
                instance.common.logger.error(&message);
            } else {
                instance.common.logger.error(&format!("{name}: {message}"));
            }
            fmi2Status::fmi2Error
        }
        Err(payload) => {
            instance.common.state = FmiState::Fatal;
            let message = format!(
                "{name}: internal error (panic: {}); the instance is unusable",
                panic_message(&*payload)
            );
            instance
                .common
                .logger
                .log(fmi2Status::fmi2Fatal, Category::Error, &message);
            fmi2Status::fmi2Fatal
        }
    }
}

const OK: Result<fmi2Status, String> = Ok(fmi2Status::fmi2OK);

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

/// The body of `fmi2Instantiate`. `fault` runs inside the panic frame just before the instance
/// is handed out; it does nothing except for [`super::testing::instantiate_with_panic`].
pub(crate) fn instantiate(
    instanceName: fmi2String,
    fmuType: fmi2TypeRaw,
    fmuGUID: fmi2String,
    fmuResourceLocation: fmi2String,
    functions: *const fmi2CallbackFunctions,
    loggingOn: fmi2Boolean,
    fault: impl FnOnce(),
) -> fmi2Component {
    if functions.is_null() {
        eprintln!("fmi2Instantiate: the callback functions are NULL; no instance created");
        return std::ptr::null_mut();
    }
    // SAFETY: non-NULL and provided by the importer for the duration of the call; the struct
    // is copied.
    let callbacks = unsafe { *functions };
    // The name for messages; NULL or invalid is refused below.
    let display_name = unsafe { c_str(instanceName, "instanceName") }
        .map(str::to_string)
        .unwrap_or_else(|_| "(unnamed)".into());
    catch_unwind(AssertUnwindSafe(|| {
        // A NULL logger is accepted (as by the FMI reference FMUs): the instance reports nothing.
        let logger = Logger::new(
            callbacks.logger,
            callbacks.componentEnvironment,
            &display_name,
            loggingOn != fmi2False,
        );
        let fail = |message: String| {
            logger.error(&format!("fmi2Instantiate: {message}; no instance created"));
            std::ptr::null_mut()
        };
        match unsafe { c_str(instanceName, "instanceName") } {
            // The standard requires at least one character that is not white space.
            Ok(n) if !n.trim().is_empty() => {}
            Ok(_) => return fail("instanceName is empty".into()),
            Err(e) => return fail(e),
        }
        if fmuType != fmi2CoSimulation {
            return fail(format!(
                "fmuType {fmuType} requested, but this FMU supports Co-Simulation (1) only"
            ));
        }
        let guid = match unsafe { c_str(fmuGUID, "fmuGUID") } {
            Ok(g) => g,
            Err(e) => return fail(e),
        };
        let slave = match registry::instantiate(guid) {
            Ok(s) => s,
            Err(e) => return fail(e),
        };
        let resource_dir =
            match unsafe { c_str(fmuResourceLocation, "fmuResourceLocation") }.and_then(resource_directory) {
                Ok(dir) => Some(dir),
                Err(e) => return fail(format!("{e} (expected a file: URI of the FMU's resources directory)")),
            };
        let instance = Box::new(Instance {
            common: Common {
                logger,
                state: FmiState::Instantiated,
                resource_dir,
                panic_on_next_call: false,
            },
            slave,
        });
        fault();
        Box::into_raw(instance) as fmi2Component
    }))
    .unwrap_or_else(|payload| {
        let message = format!(
            "fmi2Instantiate: internal error (panic: {}); no instance created",
            panic_message(&*payload)
        );
        // Reported through the importer's logger if there is one (the logger itself must not
        // take the process down either).
        let logged = catch_unwind(AssertUnwindSafe(|| {
            let logger = Logger::new(
                callbacks.logger,
                callbacks.componentEnvironment,
                &display_name,
                loggingOn != fmi2False,
            );
            logger.log(fmi2Status::fmi2Fatal, Category::Error, &message);
            logger.is_enabled(Category::Error) && callbacks.logger.is_some()
        }))
        .unwrap_or(false);
        if !logged {
            eprintln!("{message}");
        }
        std::ptr::null_mut()
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2FreeInstance(c: fmi2Component) {
    if c.is_null() {
        return;
    }
    let _ = catch_unwind(|| {
        // SAFETY: c came from fmi2Instantiate and is freed once, as the standard requires.
        let instance = unsafe { Box::from_raw(c as *mut Instance) };
        if instance.common.panic_on_next_call {
            injected_panic("fmi2FreeInstance"); // unwinding drops (frees) the instance
        }
        drop(instance);
    });
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetDebugLogging(
    c: fmi2Component,
    loggingOn: fmi2Boolean,
    nCategories: usize,
    categories: *const fmi2String,
) -> fmi2Status {
    call(c, Function::SetDebugLogging, "fmi2SetDebugLogging", |inst| {
        let raw = unsafe { slice(categories, nCategories, "categories") }?;
        let names = raw
            .iter()
            .map(|&p| unsafe { c_str(p, "category name") }.map(str::to_string))
            .collect::<Result<Vec<_>, _>>()?;
        inst.common.logger.set_debug_logging(loggingOn != fmi2False, &names)?;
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
    call(c, Function::SetupExperiment, "fmi2SetupExperiment", |inst| {
        // The integrator tolerance is the parameter plant.solver.rtol; the master's tolerance,
        // meant for its own error control, is not applied to the FMU's internal solver.
        let stop = (stopTimeDefined != fmi2False).then_some(stopTime);
        inst.slave.setup_experiment(startTime, stop)?;
        OK
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2EnterInitializationMode(c: fmi2Component) -> fmi2Status {
    call(
        c,
        Function::EnterInitializationMode,
        "fmi2EnterInitializationMode",
        |inst| {
            inst.slave.enter_initialization_mode(&mut inst.common)?;
            inst.common.state = FmiState::InitializationMode;
            OK
        },
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi2ExitInitializationMode(c: fmi2Component) -> fmi2Status {
    call(
        c,
        Function::ExitInitializationMode,
        "fmi2ExitInitializationMode",
        |inst| {
            inst.slave.exit_initialization_mode(&mut inst.common)?;
            inst.common.state = FmiState::StepComplete;
            OK
        },
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi2Terminate(c: fmi2Component) -> fmi2Status {
    call(c, Function::Terminate, "fmi2Terminate", |inst| {
        inst.common.state = FmiState::Terminated;
        OK
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2Reset(c: fmi2Component) -> fmi2Status {
    call(c, Function::Reset, "fmi2Reset", |inst| {
        inst.slave.reset();
        inst.common.state = FmiState::Instantiated;
        OK
    })
}

macro_rules! getter {
    ($fn_name:ident, $c_type:ty, $method:ident, $rust:ty, $convert:expr) => {
        #[no_mangle]
        pub unsafe extern "C" fn $fn_name(
            c: fmi2Component,
            vr: *const fmi2ValueReference,
            nvr: usize,
            value: *mut $c_type,
        ) -> fmi2Status {
            call(c, Function::GetValues, stringify!($fn_name), |inst| {
                let vrs = unsafe { slice(vr, nvr, "vr") }?;
                let out = unsafe { slice_mut(value, nvr, "value") }?;
                let mut buffer: [$rust; 64] = [Default::default(); 64];
                // Chunks keep this allocation-free for any nvr.
                for (vrs, out) in vrs.chunks(64).zip(out.chunks_mut(64)) {
                    inst.slave
                        .$method(&mut inst.common, vrs, &mut buffer[..vrs.len()])?;
                    for (o, b) in out.iter_mut().zip(&buffer) {
                        *o = $convert(*b);
                    }
                }
                OK
            })
        }
    };
}

getter!(fmi2GetReal, fmi2Real, get_real, f64, |x| x);
getter!(fmi2GetInteger, fmi2Integer, get_integer, i32, |x| x);
getter!(fmi2GetBoolean, fmi2Boolean, get_boolean, bool, |x: bool| if x {
    fmi2True
} else {
    fmi2False
});

// The values go to the instance as the importer passed them (fmi2Boolean stays an int), so a
// set allocates nothing.
macro_rules! setter {
    ($fn_name:ident, $c_type:ty, $method:ident) => {
        #[no_mangle]
        pub unsafe extern "C" fn $fn_name(
            c: fmi2Component,
            vr: *const fmi2ValueReference,
            nvr: usize,
            value: *const $c_type,
        ) -> fmi2Status {
            call(c, Function::SetValues, stringify!($fn_name), |inst| {
                let vrs = unsafe { slice(vr, nvr, "vr") }?;
                let values = unsafe { slice(value, nvr, "value") }?;
                inst.slave.$method(&mut inst.common, vrs, values)?;
                OK
            })
        }
    };
}

setter!(fmi2SetReal, fmi2Real, set_real);
setter!(fmi2SetInteger, fmi2Integer, set_integer);
setter!(fmi2SetBoolean, fmi2Boolean, set_boolean);

#[no_mangle]
pub unsafe extern "C" fn fmi2GetString(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2String,
) -> fmi2Status {
    call(c, Function::GetValues, "fmi2GetString", |_| {
        let vrs = unsafe { slice(vr, nvr, "vr") }?;
        unsafe { slice_mut(value, nvr, "value") }?;
        match vrs.first() {
            Some(v) => Err(format!(
                "fmi2GetString: unknown value reference {v} (this model has no String variables)"
            )),
            None => OK,
        }
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetString(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2String,
) -> fmi2Status {
    call(c, Function::SetValues, "fmi2SetString", |_| {
        let vrs = unsafe { slice(vr, nvr, "vr") }?;
        unsafe { slice(value, nvr, "value") }?;
        match vrs.first() {
            Some(v) => Err(format!(
                "fmi2SetString: unknown value reference {v} (this model has no String variables)"
            )),
            None => OK,
        }
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetFMUstate(c: fmi2Component, FMUstate: *mut fmi2FMUstate) -> fmi2Status {
    call(c, Function::FmuState, "fmi2GetFMUstate", |inst| {
        if FMUstate.is_null() {
            return Err("fmi2GetFMUstate: FMUstate is NULL".into());
        }
        let existing = unsafe { *FMUstate };
        let state = inst.slave.get_fmu_state(&inst.common, existing)?;
        unsafe { *FMUstate = state };
        OK
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetFMUstate(c: fmi2Component, FMUstate: fmi2FMUstate) -> fmi2Status {
    call(c, Function::FmuState, "fmi2SetFMUstate", |inst| {
        inst.slave.set_fmu_state(&mut inst.common, FMUstate)?;
        OK
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2FreeFMUstate(c: fmi2Component, FMUstate: *mut fmi2FMUstate) -> fmi2Status {
    call(c, Function::FmuState, "fmi2FreeFMUstate", |inst| {
        if FMUstate.is_null() {
            return Err("fmi2FreeFMUstate: FMUstate is NULL".into());
        }
        let state = unsafe { *FMUstate };
        if state.is_null() {
            return OK; // freeing nothing is allowed and does nothing
        }
        inst.slave.free_fmu_state(state)?;
        unsafe { *FMUstate = std::ptr::null_mut() };
        OK
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SerializedFMUstateSize(c: fmi2Component, FMUstate: fmi2FMUstate, size: *mut usize) -> fmi2Status {
    call(c, Function::FmuState, "fmi2SerializedFMUstateSize", |inst| {
        if size.is_null() {
            return Err("fmi2SerializedFMUstateSize: size is NULL".into());
        }
        let bytes = inst.slave.serialize_fmu_state(FMUstate)?;
        unsafe { *size = bytes.len() };
        OK
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SerializeFMUstate(
    c: fmi2Component,
    FMUstate: fmi2FMUstate,
    serializedState: *mut fmi2Byte,
    size: usize,
) -> fmi2Status {
    call(c, Function::FmuState, "fmi2SerializeFMUstate", |inst| {
        let bytes = inst.slave.serialize_fmu_state(FMUstate)?;
        if size < bytes.len() {
            return Err(format!(
                "fmi2SerializeFMUstate: the buffer holds {size} bytes but the state needs {}",
                bytes.len()
            ));
        }
        let out = unsafe { slice_mut(serializedState as *mut u8, bytes.len(), "serializedState") }?;
        out.copy_from_slice(&bytes);
        OK
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
    c: fmi2Component,
    serializedState: *const fmi2Byte,
    size: usize,
    FMUstate: *mut fmi2FMUstate,
) -> fmi2Status {
    call(c, Function::FmuState, "fmi2DeSerializeFMUstate", |inst| {
        if FMUstate.is_null() {
            return Err("fmi2DeSerializeFMUstate: FMUstate is NULL".into());
        }
        let bytes = unsafe { slice(serializedState as *const u8, size, "serializedState") }?;
        // *FMUstate is reused if it is one of this instance's states; otherwise (NULL, or an
        // uninitialised variable) it is only overwritten.
        let existing = unsafe { *FMUstate };
        let state = inst.slave.deserialize_fmu_state(bytes, existing)?;
        unsafe { *FMUstate = state };
        OK
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
    c: fmi2Component,
    _vUnknown_ref: *const fmi2ValueReference,
    _nUnknown: usize,
    _vKnown_ref: *const fmi2ValueReference,
    _nKnown: usize,
    _dvKnown: *const fmi2Real,
    _dvUnknown: *mut fmi2Real,
) -> fmi2Status {
    call(
        c,
        Function::GetDirectionalDerivative,
        "fmi2GetDirectionalDerivative",
        |_| Err("fmi2GetDirectionalDerivative is not provided (providesDirectionalDerivative = false)".into()),
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
    c: fmi2Component,
    _vr: *const fmi2ValueReference,
    _nvr: usize,
    _order: *const fmi2Integer,
    _value: *const fmi2Real,
) -> fmi2Status {
    call(
        c,
        Function::SetRealInputDerivatives,
        "fmi2SetRealInputDerivatives",
        |_| {
            Err("fmi2SetRealInputDerivatives is not provided (canInterpolateInputs = false): inputs are held constant over a step".into())
        },
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
    c: fmi2Component,
    _vr: *const fmi2ValueReference,
    _nvr: usize,
    _order: *const fmi2Integer,
    _value: *mut fmi2Real,
) -> fmi2Status {
    call(
        c,
        Function::GetRealOutputDerivatives,
        "fmi2GetRealOutputDerivatives",
        |_| Err("fmi2GetRealOutputDerivatives is not provided (maxOutputDerivativeOrder = 0)".into()),
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi2DoStep(
    c: fmi2Component,
    currentCommunicationPoint: fmi2Real,
    communicationStepSize: fmi2Real,
    _noSetFMUStatePriorToCurrentCommunicationPoint: fmi2Boolean,
) -> fmi2Status {
    call(c, Function::DoStep, "fmi2DoStep", |inst| {
        inst.slave
            .do_step(&mut inst.common, currentCommunicationPoint, communicationStepSize)?;
        OK
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2CancelStep(c: fmi2Component) -> fmi2Status {
    // fmi2DoStep never returns fmi2Pending, so there is never a step to cancel: the state
    // machine refuses this call in every reachable state.
    call(c, Function::CancelStep, "fmi2CancelStep", |_| OK)
}

/// Status queries: only the kinds that mean something for a synchronous FMU answer fmi2OK;
/// the others answer fmi2Discard ("not available"), which does not change the state. A NULL
/// value pointer is an error like every other NULL argument (SPEC §7).
fn status_query<T>(
    c: fmi2Component,
    name: &str,
    value: *mut T,
    body: impl FnOnce(&mut Instance) -> fmi2Status,
) -> fmi2Status {
    call(c, Function::GetStatus, name, |inst| {
        if value.is_null() {
            return Err(format!("{name}: value is NULL"));
        }
        Ok(body(inst))
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetStatus(c: fmi2Component, s: fmi2StatusKindRaw, value: *mut fmi2Status) -> fmi2Status {
    status_query(c, "fmi2GetStatus", value, |_| {
        if s == fmi2DoStepStatus {
            unsafe { *value = fmi2Status::fmi2OK };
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
            unsafe { *value = inst.slave.time() };
            fmi2Status::fmi2OK
        } else {
            fmi2Status::fmi2Discard
        }
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetIntegerStatus(c: fmi2Component, _s: fmi2StatusKindRaw, value: *mut fmi2Integer) -> fmi2Status {
    status_query(c, "fmi2GetIntegerStatus", value, |_| fmi2Status::fmi2Discard)
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetBooleanStatus(c: fmi2Component, s: fmi2StatusKindRaw, value: *mut fmi2Boolean) -> fmi2Status {
    status_query(c, "fmi2GetBooleanStatus", value, |_| {
        if s == fmi2Terminated {
            // The FMU never asks the master to stop.
            unsafe { *value = fmi2False };
            fmi2Status::fmi2OK
        } else {
            fmi2Status::fmi2Discard
        }
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetStringStatus(c: fmi2Component, _s: fmi2StatusKindRaw, value: *mut fmi2String) -> fmi2Status {
    status_query(c, "fmi2GetStringStatus", value, |_| fmi2Status::fmi2Discard)
}
