//! The 44 functions of FMI 2.0: the 34 a co-simulation importer loads and the 10 of model
//! exchange (`fmi2EnterEventMode` … `fmi2GetNominalsOfContinuousStates`). Each one converts its C arguments (checking
//! every pointer), checks the state machine, calls into the instance, and turns an error into a
//! logged message ("<function>: <why>") and `fmi2Error`. Panics are caught here and answered
//! with `fmi2Fatal`, so none crosses the C boundary.
//!
//! # Safety
//! Every function is `unsafe`: it dereferences the importer's pointers, which must be what the
//! FMI 2.0 standard says they are (an `fmi2Component` returned by `fmi2Instantiate` and not yet
//! freed, used by one thread at a time; arrays of the announced length; NUL-terminated
//! strings). NULL pointers are checked and refused with a message.
//!
//! The importer's arrays are never borrowed as `&mut [T]`: C lets an output array overlap an
//! input array (the value references, say), which Rust references must not. Input arrays are
//! read as shared slices (shared references may alias each other, and every bit pattern is a
//! valid `u32`, `i32` or `f64`); results are copied out element by element with raw writes.
#![allow(non_snake_case, clippy::missing_safety_doc)]

use super::instance::Component;
use super::logging::{Category, Logger};
use super::registry;
use super::state_machine::{FmiState, Function, Interface};
use super::types::*;
use libc::c_char;
use std::ffi::CStr;
use std::io::Write;
use std::panic::{catch_unwind, AssertUnwindSafe};

/// What an `fmi2Component` points to: the instance behind its object-safe interface. (A
/// `Box<dyn Component>` is a fat pointer; boxing it again gives the thin pointer C needs.)
pub type ComponentBox = Box<dyn Component>;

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
pub(crate) unsafe fn c_str<'a>(p: *const c_char, what: &str) -> Result<&'a str, String> {
    if p.is_null() {
        return Err(format!("{what} is NULL"));
    }
    CStr::from_ptr(p)
        .to_str()
        .map_err(|_| format!("{what} is not valid UTF-8"))
}

/// Checks an importer's array of `n` elements: NULL is allowed only for zero length, and the
/// length must be possible for `T`.
pub(crate) fn check_array<T>(p: *const T, n: usize, what: &str) -> Result<(), String> {
    if n > 0 && p.is_null() {
        Err(format!("{what} is NULL but {n} elements were announced"))
    } else if n > (isize::MAX as usize) / std::mem::size_of::<T>().max(1) {
        Err(format!("{what}: {n} elements is not a possible array length"))
    } else {
        Ok(())
    }
}

/// A shared slice over an importer's input array (see the module documentation for why input
/// arrays may be borrowed and output arrays may not).
pub(crate) unsafe fn slice<'a, T>(p: *const T, n: usize, what: &str) -> Result<&'a [T], String> {
    check_array(p, n, what)?;
    Ok(if n == 0 { &[] } else { std::slice::from_raw_parts(p, n) })
}

pub(crate) fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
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

/// The instance behind a non-NULL component.
///
/// # Safety
/// `c` is what `fmi2Instantiate` returned and has not been freed; the importer does not use it
/// from another thread during the call (FMI 2.0 §2.1.5).
unsafe fn component<'a>(c: fmi2Component) -> &'a mut dyn Component {
    &mut **(c as *mut ComponentBox)
}

/// How a guarded call ended (see [`guarded`]).
pub(crate) enum Outcome<T> {
    Done(T),
    /// Refused or failed: the message is logged and the instance is in the error state.
    Failed,
    /// A panic was caught: logged as fatal, the instance is fatal.
    Panicked,
}

/// The frame of every function that takes an instance, FMI 2 and FMI 3 alike: the call trace,
/// the state machine (`allowed` states, functions of one `interface`), and the rendering of
/// errors ("<function>: <why>") and panics.
pub(crate) fn guarded<T>(
    instance: &mut dyn Component,
    name: &str,
    allowed: u16,
    interface: Option<Interface>,
    body: impl FnOnce(&mut dyn Component) -> Result<T, String>,
) -> Outcome<T> {
    let result = catch_unwind(AssertUnwindSafe(|| {
        if instance.logger().is_enabled(Category::Calls) {
            instance.logger().log(fmi2Status::fmi2OK, Category::Calls, name);
        }
        if instance.take_injected_panic() {
            injected_panic(name);
        }
        instance.check_allowed(allowed, interface)?;
        body(&mut *instance)
    }));
    match result {
        Ok(Ok(value)) => Outcome::Done(value),
        Ok(Err(message)) => {
            if instance.fmi_state() != FmiState::Fatal {
                instance.set_fmi_state(FmiState::Error);
            }
            // The logger calls back into the importer; a panic there must not unwind into C.
            let _ = catch_unwind(AssertUnwindSafe(|| {
                instance.logger().error(&format!("{name}: {message}"))
            }));
            Outcome::Failed
        }
        Err(payload) => {
            instance.set_fmi_state(FmiState::Fatal);
            let message = format!(
                "{name}: internal error (panic: {}); the instance is unusable",
                panic_message(&*payload)
            );
            let _ = catch_unwind(AssertUnwindSafe(|| {
                instance.logger().log(fmi2Status::fmi2Fatal, Category::Error, &message)
            }));
            Outcome::Panicked
        }
    }
}

/// [`guarded`] for the FMI 2 functions.
unsafe fn call(
    c: fmi2Component,
    function: Function,
    name: &str,
    body: impl FnOnce(&mut dyn Component) -> Result<fmi2Status, String>,
) -> fmi2Status {
    if c.is_null() {
        return fmi2Status::fmi2Error;
    }
    match guarded(
        component(c),
        name,
        function.allowed_states(),
        function.interface(),
        body,
    ) {
        Outcome::Done(status) => status,
        Outcome::Failed => fmi2Status::fmi2Error,
        Outcome::Panicked => fmi2Status::fmi2Fatal,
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
    Logger::new(
        callbacks.logger,
        callbacks.componentEnvironment,
        c_str(instanceName, "instanceName").unwrap_or("(unnamed)"),
        loggingOn != fmi2False,
    )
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
        let name = c_str(instanceName, "instanceName");
        let refuse = |logger: &Logger, message: String| {
            logger.error(&format!("fmi2Instantiate: {message}; no instance created"));
            std::ptr::null_mut()
        };
        match name {
            // The standard requires at least one character that is not white space.
            Ok(n) if !n.trim().is_empty() => {}
            Ok(_) => return refuse(&logger, "instanceName is empty".into()),
            Err(e) => return refuse(&logger, e),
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
        let create = match c_str(fmuGUID, "fmuGUID").and_then(registry::constructor) {
            Ok(create) => create,
            Err(e) => return refuse(&logger, e),
        };
        let instance: Box<ComponentBox> = Box::new(create(logger, interface));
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
                    logger.log(fmi2Status::fmi2Fatal, Category::Error, &message);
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
    if c.is_null() {
        return;
    }
    let _ = catch_unwind(|| {
        // SAFETY: c came from fmi2Instantiate and is freed once, as the standard requires.
        let mut instance = Box::from_raw(c as *mut ComponentBox);
        if instance.take_injected_panic() {
            injected_panic("fmi2FreeInstance"); // unwinding drops (frees) the instance
        }
        drop(instance);
    });
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetDebugLogging(
    c: fmi2Component,
    loggingOn: fmi2Boolean,
    nCategories: size_t,
    categories: *const fmi2String,
) -> fmi2Status {
    call(c, Function::SetDebugLogging, "fmi2SetDebugLogging", |inst| {
        let raw = slice(categories, nCategories, "categories")?;
        let names = raw
            .iter()
            .map(|&p| c_str(p, "category name").map(str::to_string))
            .collect::<Result<Vec<_>, _>>()?;
        inst.logger_mut().set_debug_logging(loggingOn != fmi2False, &names)?;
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
        inst.setup_experiment(startTime, stop)?;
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
            inst.enter_initialization_mode()?;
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
            inst.exit_initialization_mode()?;
            OK
        },
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi2Terminate(c: fmi2Component) -> fmi2Status {
    call(c, Function::Terminate, "fmi2Terminate", |inst| {
        inst.set_fmi_state(FmiState::Terminated);
        OK
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2Reset(c: fmi2Component) -> fmi2Status {
    call(c, Function::Reset, "fmi2Reset", |inst| {
        inst.reset();
        OK
    })
}

/// Values per chunk of a get: the value references are copied in and the results copied out
/// through fixed buffers, so a get allocates nothing for any `nvr` and never borrows the
/// importer's output array.
const CHUNK: usize = 64;

macro_rules! getter {
    ($fn_name:ident, $c_type:ty, $method:ident, $rust:ty, $convert:expr) => {
        #[no_mangle]
        pub unsafe extern "C" fn $fn_name(
            c: fmi2Component,
            vr: *const fmi2ValueReference,
            nvr: size_t,
            value: *mut $c_type,
        ) -> fmi2Status {
            call(c, Function::GetValues, stringify!($fn_name), |inst| {
                check_array(vr, nvr, "vr")?;
                check_array(value.cast_const(), nvr, "value")?;
                let mut refs = [0 as fmi2ValueReference; CHUNK];
                let mut results: [$rust; CHUNK] = [Default::default(); CHUNK];
                for start in (0..nvr).step_by(CHUNK) {
                    let n = CHUNK.min(nvr - start);
                    for (k, r) in refs[..n].iter_mut().enumerate() {
                        // SAFETY: start + k < nvr elements, checked non-NULL above.
                        *r = vr.add(start + k).read();
                    }
                    inst.$method(&refs[..n], &mut results[..n])?;
                    for (k, x) in results[..n].iter().enumerate() {
                        // SAFETY: as above; a raw write, since `value` may overlap `vr`.
                        value.add(start + k).write($convert(*x));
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
// set allocates nothing. Both arrays are only read (shared slices may overlap).
macro_rules! setter {
    ($fn_name:ident, $c_type:ty, $method:ident) => {
        #[no_mangle]
        pub unsafe extern "C" fn $fn_name(
            c: fmi2Component,
            vr: *const fmi2ValueReference,
            nvr: size_t,
            value: *const $c_type,
        ) -> fmi2Status {
            call(c, Function::SetValues, stringify!($fn_name), |inst| {
                let vrs = slice(vr, nvr, "vr")?;
                let values = slice(value, nvr, "value")?;
                inst.$method(vrs, values)?;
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
    nvr: size_t,
    value: *mut fmi2String,
) -> fmi2Status {
    call(c, Function::GetValues, "fmi2GetString", |_| {
        let vrs = slice(vr, nvr, "vr")?;
        check_array(value.cast_const(), nvr, "value")?;
        match vrs.first() {
            Some(v) => Err(format!(
                "unknown value reference {v} (this model has no String variables)"
            )),
            None => OK,
        }
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetString(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: size_t,
    value: *const fmi2String,
) -> fmi2Status {
    call(c, Function::SetValues, "fmi2SetString", |_| {
        let vrs = slice(vr, nvr, "vr")?;
        slice(value, nvr, "value")?;
        match vrs.first() {
            Some(v) => Err(format!(
                "unknown value reference {v} (this model has no String variables)"
            )),
            None => OK,
        }
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetFMUstate(c: fmi2Component, FMUstate: *mut fmi2FMUstate) -> fmi2Status {
    call(c, Function::FmuState, "fmi2GetFMUstate", |inst| {
        if FMUstate.is_null() {
            return Err("FMUstate is NULL".into());
        }
        // The standard defines *FMUstate on entry: NULL for a new state, or a state this
        // instance handed out, to be overwritten.
        let state = inst.get_fmu_state(*FMUstate)?;
        *FMUstate = state;
        OK
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetFMUstate(c: fmi2Component, FMUstate: fmi2FMUstate) -> fmi2Status {
    call(c, Function::FmuState, "fmi2SetFMUstate", |inst| {
        inst.set_fmu_state(FMUstate)?;
        OK
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2FreeFMUstate(c: fmi2Component, FMUstate: *mut fmi2FMUstate) -> fmi2Status {
    call(c, Function::FmuState, "fmi2FreeFMUstate", |inst| {
        if FMUstate.is_null() {
            return Err("FMUstate is NULL".into());
        }
        let state = *FMUstate;
        if state.is_null() {
            return OK; // freeing nothing is allowed and does nothing
        }
        inst.free_fmu_state(state)?;
        *FMUstate = std::ptr::null_mut();
        OK
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
    c: fmi2Component,
    FMUstate: fmi2FMUstate,
    size: *mut size_t,
) -> fmi2Status {
    call(c, Function::FmuState, "fmi2SerializedFMUstateSize", |inst| {
        if size.is_null() {
            return Err("size is NULL".into());
        }
        let bytes = inst.serialize_fmu_state(FMUstate)?;
        *size = bytes.len();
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
    call(c, Function::FmuState, "fmi2SerializeFMUstate", |inst| {
        let bytes = inst.serialize_fmu_state(FMUstate)?;
        if size < bytes.len() {
            return Err(format!(
                "the buffer holds {size} bytes but the state needs {}",
                bytes.len()
            ));
        }
        check_array(serializedState.cast_const(), bytes.len(), "serializedState")?;
        // SAFETY: the importer's buffer holds `size >= bytes.len()` bytes; our Vec cannot
        // overlap it.
        std::ptr::copy_nonoverlapping(bytes.as_ptr(), serializedState as *mut u8, bytes.len());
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
    call(c, Function::FmuState, "fmi2DeSerializeFMUstate", |inst| {
        if FMUstate.is_null() {
            return Err("FMUstate is NULL".into());
        }
        let bytes = slice(serializedState as *const u8, size, "serializedState")?;
        // *FMUstate is an output here and may be uninitialised: it is only written.
        let state = inst.deserialize_fmu_state(bytes)?;
        FMUstate.write(state);
        OK
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
    c: fmi2Component,
    vUnknown_ref: *const fmi2ValueReference,
    nUnknown: size_t,
    vKnown_ref: *const fmi2ValueReference,
    nKnown: size_t,
    dvKnown: *const fmi2Real,
    dvUnknown: *mut fmi2Real,
) -> fmi2Status {
    call(
        c,
        Function::GetDirectionalDerivative,
        "fmi2GetDirectionalDerivative",
        |inst| {
            let known = slice(vKnown_ref, nKnown, "vKnown_ref")?;
            let seed = slice(dvKnown, nKnown, "dvKnown")?;
            check_array(vUnknown_ref, nUnknown, "vUnknown_ref")?;
            check_array(dvUnknown.cast_const(), nUnknown, "dvUnknown")?;
            // In chunks through our own buffers, like the getters: `dvUnknown` may overlap
            // the importer's other arrays.
            let mut refs = [0 as fmi2ValueReference; CHUNK];
            let mut results = [0.0; CHUNK];
            for start in (0..nUnknown).step_by(CHUNK) {
                let n = CHUNK.min(nUnknown - start);
                for (k, r) in refs[..n].iter_mut().enumerate() {
                    // SAFETY: start + k < nUnknown elements, checked non-NULL above.
                    *r = vUnknown_ref.add(start + k).read();
                }
                inst.get_directional_derivative(&refs[..n], known, seed, &mut results[..n])?;
                for (k, x) in results[..n].iter().enumerate() {
                    // SAFETY: as above; a raw write.
                    dvUnknown.add(start + k).write(*x);
                }
            }
            OK
        },
    )
}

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
        Function::SetRealInputDerivatives,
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
        Function::GetRealOutputDerivatives,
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
    call(c, Function::DoStep, "fmi2DoStep", |inst| {
        inst.do_step(currentCommunicationPoint, communicationStepSize)?;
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
unsafe fn status_query<T>(
    c: fmi2Component,
    name: &str,
    value: *mut T,
    body: impl FnOnce(&mut dyn Component) -> fmi2Status,
) -> fmi2Status {
    call(c, Function::GetStatus, name, |inst| {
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

// ---------------------------------------------------------------------------------------------
// Model Exchange (FMI 2.0 §3.2)

/// Largest number of continuous states or event indicators of any model here (the arrays go
/// through a buffer of this size, so nothing is allocated and the importer's array is never
/// borrowed mutably).
const ME_BUFFER: usize = 32;

/// Checks that the importer's array length `n` is the model's count `expected`.
pub(crate) fn check_count(n: usize, expected: usize, what: &str) -> Result<(), String> {
    if n != expected {
        Err(format!("{what} = {n}, but this model has {expected}"))
    } else if expected > ME_BUFFER {
        Err(format!("{what} = {n} exceeds the supported {ME_BUFFER}"))
    } else {
        Ok(())
    }
}

/// Fills the importer's output array `out` of `n` elements, after checking `n` against the
/// model's count, through a buffer (FMI 2 and FMI 3 alike).
pub(crate) unsafe fn fill_array(
    inst: &mut dyn Component,
    out: *mut fmi2Real,
    n: usize,
    expected: usize,
    what: &str,
    fill: impl FnOnce(&mut dyn Component, &mut [f64]) -> Result<(), String>,
) -> Result<(), String> {
    check_count(n, expected, what)?;
    check_array(out.cast_const(), n, "the array")?;
    let mut buffer = [0.0; ME_BUFFER];
    fill(inst, &mut buffer[..n])?;
    for (k, x) in buffer[..n].iter().enumerate() {
        // SAFETY: the importer's array holds n elements (checked non-NULL for n > 0).
        out.add(k).write(*x);
    }
    Ok(())
}

#[no_mangle]
pub unsafe extern "C" fn fmi2EnterEventMode(c: fmi2Component) -> fmi2Status {
    call(c, Function::EnterEventMode, "fmi2EnterEventMode", |inst| {
        inst.enter_event_mode()?;
        OK
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2NewDiscreteStates(c: fmi2Component, eventInfo: *mut fmi2EventInfo) -> fmi2Status {
    call(c, Function::NewDiscreteStates, "fmi2NewDiscreteStates", |inst| {
        if eventInfo.is_null() {
            return Err("eventInfo is NULL".into());
        }
        let update = inst.new_discrete_states()?;
        // The sampled parts settle in one iteration. They never set the continuous states, but
        // a controller sample changes their derivatives discontinuously: "values changed" makes
        // every importer restart its solver there (fmusim, for one, restarts only when told).
        eventInfo.write(fmi2EventInfo {
            newDiscreteStatesNeeded: fmi2False,
            terminateSimulation: fmi2False,
            nominalsOfContinuousStatesChanged: fmi2False,
            valuesOfContinuousStatesChanged: if update.dynamics_changed { fmi2True } else { fmi2False },
            nextEventTimeDefined: if update.next_event_time.is_some() { fmi2True } else { fmi2False },
            nextEventTime: update.next_event_time.unwrap_or(0.0),
        });
        OK
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2EnterContinuousTimeMode(c: fmi2Component) -> fmi2Status {
    call(
        c,
        Function::EnterContinuousTimeMode,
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
        Function::CompletedIntegratorStep,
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
    call(c, Function::SetTime, "fmi2SetTime", |inst| {
        inst.set_time(time)?;
        OK
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetContinuousStates(c: fmi2Component, x: *const fmi2Real, nx: size_t) -> fmi2Status {
    call(c, Function::SetContinuousStates, "fmi2SetContinuousStates", |inst| {
        check_count(nx, inst.me_counts().0, "nx")?;
        let states = slice(x, nx, "x")?;
        inst.set_continuous_states(states)?;
        OK
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetContinuousStates(c: fmi2Component, x: *mut fmi2Real, nx: size_t) -> fmi2Status {
    call(c, Function::GetContinuousStates, "fmi2GetContinuousStates", |inst| {
        let n = inst.me_counts().0;
        fill_array(inst, x, nx, n, "nx", |i, b| i.get_continuous_states(b))?;
        OK
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetDerivatives(c: fmi2Component, derivatives: *mut fmi2Real, nx: size_t) -> fmi2Status {
    call(c, Function::GetDerivatives, "fmi2GetDerivatives", |inst| {
        let n = inst.me_counts().0;
        fill_array(inst, derivatives, nx, n, "nx", |i, b| i.get_derivatives(b))?;
        OK
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetEventIndicators(
    c: fmi2Component,
    eventIndicators: *mut fmi2Real,
    ni: size_t,
) -> fmi2Status {
    call(c, Function::GetEventIndicators, "fmi2GetEventIndicators", |inst| {
        let n = inst.me_counts().1;
        fill_array(inst, eventIndicators, ni, n, "ni", |i, b| i.get_event_indicators(b))?;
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
        Function::GetNominalsOfContinuousStates,
        "fmi2GetNominalsOfContinuousStates",
        |inst| {
            let n = inst.me_counts().0;
            fill_array(inst, x_nominal, nx, n, "nx", |i, b| i.get_nominals(b))?;
            OK
        },
    )
}
