//! The 75 functions of FMI 3.0, over the same instances as FMI 2.0. Each converts its C
//! arguments (checking every pointer and array length), checks the FMI 3 state machine
//! ([`super::state_machine`]), maps FMI 3 (array) value references to the declaration's scalars
//! ([`super::variables`]) and calls the instance; errors are logged ("<function>: <why>") and
//! answered with `fmi3Error`, panics with `fmi3Fatal` ([`crate::fmi2::exports::guarded`]).
//!
//! What FMI 3 offers and these models do not use is refused with a message: clocks, structural
//! parameters (configuration mode), scheduled execution, intermediate updates, adjoint and
//! output derivatives, and the types Float32, (U)Int8/16/64, UInt32, String, Binary.
//!
//! # Safety
//! As for FMI 2 ([`crate::fmi2::exports`]): the importer's pointers must be what the standard
//! says; NULL pointers are checked; output arrays are written element by element with raw
//! writes, never borrowed as `&mut [T]`; `fmi3Boolean` is read as a byte (0 false).
#![allow(non_snake_case, clippy::missing_safety_doc, clippy::too_many_arguments)]

use super::state_machine::{self as sm, COMMON, CS, ME};
use super::types::*;
use super::variables::{view, ArrayVariable};
use crate::fmi2::exports::{
    c_str, check_array, check_count, fill_array, guarded, panic_message, slice, ComponentBox, Outcome,
};
use crate::fmi2::instance::Component;
use crate::fmi2::logging::Logger;
use crate::fmi2::registry;
use crate::fmi2::state_machine::{FmiState, Interface};
use crate::models::variables::VarType;
use crate::models::EventUpdate;
use libc::c_char;
use std::ffi::CStr;
use std::io::Write;
use std::panic::{catch_unwind, AssertUnwindSafe};

static VERSION: &CStr = c"3.0";

/// What an `fmi3Instance` points to: the instance and what FMI 3 adds to it.
pub struct Fmi3Instance {
    pub(super) component: ComponentBox,
    /// Co-Simulation: the importer handles Event Mode (`eventModeUsed`); after initialisation
    /// the instance is then in Event Mode and enters Step Mode with `fmi3EnterStepMode`. The
    /// models have no events in Co-Simulation, so nothing else changes.
    event_mode_used: bool,
}

const OK: Result<fmi3Status, String> = Ok(fmi3Status::fmi3OK);

/// The frame of every function that takes an instance.
unsafe fn call(
    c: fmi3Instance,
    allowed: u16,
    interface: Option<Interface>,
    name: &str,
    body: impl FnOnce(&mut dyn Component, &mut bool) -> Result<fmi3Status, String>,
) -> fmi3Status {
    if c.is_null() {
        return fmi3Status::fmi3Error;
    }
    // SAFETY: `c` came from an fmi3Instantiate* and is not freed; one thread at a time.
    let instance = &mut *(c as *mut Fmi3Instance);
    let event_mode_used = &mut instance.event_mode_used;
    match guarded(&mut *instance.component, name, allowed, interface, |inst| {
        body(inst, event_mode_used)
    }) {
        Outcome::Done(status) => status,
        Outcome::Failed => fmi3Status::fmi3Error,
        Outcome::Panicked => fmi3Status::fmi3Fatal,
    }
}

/// A function this FMU does not provide: refused with `why` in every state but the fatal one.
unsafe fn not_provided(c: fmi3Instance, name: &str, why: &str) -> fmi3Status {
    call(c, sm::ANY_BUT_FATAL, COMMON, name, |_, _| {
        Err(format!("not provided: {why}"))
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3GetVersion() -> *const c_char {
    VERSION.as_ptr()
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
        let name = c_str(instanceName, "instanceName");
        let logger = Logger::fmi3(
            logMessage,
            instanceEnvironment,
            name.as_deref().unwrap_or("(unnamed)"),
            loggingOn != fmi3False,
        );
        let refuse = |logger: &Logger, message: String| {
            logger.error(&format!("{name_fn}: {message}; no instance created"));
            std::ptr::null_mut()
        };
        match name {
            Ok(n) if !n.trim().is_empty() => {}
            Ok(_) => return refuse(&logger, "instanceName is empty".into()),
            Err(e) => return refuse(&logger, e),
        }
        let create = match c_str(instantiationToken, "instantiationToken").and_then(registry::constructor_for_token) {
            Ok(create) => create,
            Err(e) => return refuse(&logger, e),
        };
        let instance = Box::new(Fmi3Instance {
            component: create(logger, interface),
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

/// The resource path is not looked at: the FMUs need no resources (SPEC §7).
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
    instanceName: fmi3String,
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
        let name = c_str(instanceName, "instanceName").unwrap_or("(unnamed)");
        Logger::fmi3(logMessage, instanceEnvironment, name, loggingOn != fmi3False).error(
            "fmi3InstantiateScheduledExecution: this FMU offers Model Exchange and Co-Simulation, not Scheduled Execution; no instance created",
        );
    }));
    std::ptr::null_mut()
}

#[no_mangle]
pub unsafe extern "C" fn fmi3FreeInstance(instance: fmi3Instance) {
    if instance.is_null() {
        return;
    }
    let _ = catch_unwind(|| {
        // SAFETY: from an fmi3Instantiate* and freed once, as the standard requires.
        drop(Box::from_raw(instance as *mut Fmi3Instance));
    });
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SetDebugLogging(
    instance: fmi3Instance,
    loggingOn: fmi3Boolean,
    nCategories: size_t,
    categories: *const fmi3String,
) -> fmi3Status {
    call(instance, sm::ANY_BUT_FATAL, COMMON, "fmi3SetDebugLogging", |inst, _| {
        let raw = slice(categories, nCategories, "categories")?;
        let names = raw
            .iter()
            .map(|&p| c_str(p, "category name").map(str::to_string))
            .collect::<Result<Vec<_>, _>>()?;
        inst.logger_mut().set_debug_logging(loggingOn != fmi3False, &names)?;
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
        sm::ENTER_INITIALIZATION,
        COMMON,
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
        sm::EXIT_INITIALIZATION,
        COMMON,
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
        sm::ENTER_EVENT_MODE,
        COMMON,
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
    call(instance, sm::TERMINATE, COMMON, "fmi3Terminate", |inst, _| {
        inst.set_fmi_state(FmiState::Terminated);
        OK
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3Reset(instance: fmi3Instance) -> fmi3Status {
    call(instance, sm::ANY_BUT_FATAL, COMMON, "fmi3Reset", |inst, _| {
        inst.reset();
        OK
    })
}

// ---------------------------------------------------------------------------------------------
// Values: FMI 3 value references name (array) variables; the values of all of them, flattened
// in row-major order, fill the importer's array of nValues elements.

/// Values per chunk: the scalars go through fixed buffers, so nothing is allocated.
const CHUNK: usize = 64;

/// The FMI 3 variables behind `vrs`, checked to be of type `ty` (named `type_name` in
/// messages), and the total number of values they hold.
fn checked_variables<'a>(
    inst: &dyn Component,
    vrs: &'a [fmi3ValueReference],
    ty: VarType,
    type_name: &str,
) -> Result<(impl Iterator<Item = &'static ArrayVariable> + 'a, usize), String> {
    let v = view(inst.declaration());
    let mut total = 0;
    for &vr in vrs {
        let a = v.variable(vr).ok_or_else(|| {
            format!(
                "unknown value reference {vr} (this model has value references 0 to {})",
                v.variables.len() - 1
            )
        })?;
        if a.var_type != ty {
            return Err(format!(
                "value reference {vr} ({}) is not a {type_name} variable",
                a.name
            ));
        }
        total += a.elements.len();
    }
    Ok((vrs.iter().map(move |&vr| v.variable(vr).expect("checked above")), total))
}

/// Reads the values of `vrs` into the importer's array `out` of `n_values` elements.
unsafe fn get_values<T: Copy + Default, C>(
    inst: &mut dyn Component,
    vr: *const fmi3ValueReference,
    nvr: usize,
    out: *mut C,
    n_values: usize,
    ty: VarType,
    type_name: &str,
    get: impl Fn(&mut dyn Component, &[u32], &mut [T]) -> Result<(), String>,
    convert: impl Fn(T) -> C,
) -> Result<fmi3Status, String> {
    let vrs = slice(vr, nvr, "valueReferences")?;
    check_array(out.cast_const(), n_values, "values")?;
    let (variables, total) = checked_variables(inst, vrs, ty, type_name)?;
    if total != n_values {
        return Err(format!(
            "the value references hold {total} values, but nValues = {n_values}"
        ));
    }
    let mut buffer = [T::default(); CHUNK];
    let mut offset = 0;
    for a in variables {
        for scalars in a.elements.chunks(CHUNK) {
            get(inst, scalars, &mut buffer[..scalars.len()])?;
            for (k, &x) in buffer[..scalars.len()].iter().enumerate() {
                // SAFETY: offset + k < total = n_values elements, checked non-NULL above.
                out.add(offset + k).write(convert(x));
            }
            offset += scalars.len();
        }
    }
    OK
}

/// Sets the values of `vrs` from the importer's array of `n_values` elements. The whole call
/// is checked before anything is set only per chunk of scalars; a refused assignment in a later
/// variable leaves earlier variables set (as FMI 3 allows for an fmi3Error), and the message
/// says which variable was refused.
unsafe fn set_values<T: Copy + Default, C: Copy>(
    inst: &mut dyn Component,
    vr: *const fmi3ValueReference,
    nvr: usize,
    values: *const C,
    n_values: usize,
    ty: VarType,
    type_name: &str,
    set: impl Fn(&mut dyn Component, &[u32], &[T]) -> Result<(), String>,
    convert: impl Fn(C) -> T,
) -> Result<fmi3Status, String> {
    let vrs = slice(vr, nvr, "valueReferences")?;
    let values = slice(values, n_values, "values")?;
    let (variables, total) = checked_variables(inst, vrs, ty, type_name)?;
    if total != n_values {
        return Err(format!(
            "the value references hold {total} values, but nValues = {n_values}"
        ));
    }
    let mut buffer = [T::default(); CHUNK];
    let mut offset = 0;
    for a in variables {
        for scalars in a.elements.chunks(CHUNK) {
            for (k, b) in buffer[..scalars.len()].iter_mut().enumerate() {
                *b = convert(values[offset + k]);
            }
            set(inst, scalars, &buffer[..scalars.len()])?;
            offset += scalars.len();
        }
    }
    OK
}

#[no_mangle]
pub unsafe extern "C" fn fmi3GetFloat64(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: size_t,
    values: *mut fmi3Float64,
    nValues: size_t,
) -> fmi3Status {
    call(instance, sm::GETTABLE, COMMON, "fmi3GetFloat64", |inst, _| {
        get_values(
            inst,
            valueReferences,
            nValueReferences,
            values,
            nValues,
            VarType::Real,
            "Float64",
            |i, v, o| i.get_real(v, o),
            |x: f64| x,
        )
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3GetInt32(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: size_t,
    values: *mut fmi3Int32,
    nValues: size_t,
) -> fmi3Status {
    call(instance, sm::GETTABLE, COMMON, "fmi3GetInt32", |inst, _| {
        get_values(
            inst,
            valueReferences,
            nValueReferences,
            values,
            nValues,
            VarType::Integer,
            "Int32",
            |i, v, o| i.get_integer(v, o),
            |x: i32| x,
        )
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3GetBoolean(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: size_t,
    values: *mut fmi3Boolean,
    nValues: size_t,
) -> fmi3Status {
    call(instance, sm::GETTABLE, COMMON, "fmi3GetBoolean", |inst, _| {
        get_values(
            inst,
            valueReferences,
            nValueReferences,
            values,
            nValues,
            VarType::Boolean,
            "Boolean",
            |i, v, o| i.get_boolean(v, o),
            |x: bool| if x { fmi3True } else { fmi3False },
        )
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SetFloat64(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: size_t,
    values: *const fmi3Float64,
    nValues: size_t,
) -> fmi3Status {
    call(instance, sm::FLOAT_SETTABLE, COMMON, "fmi3SetFloat64", |inst, _| {
        set_values(
            inst,
            valueReferences,
            nValueReferences,
            values,
            nValues,
            VarType::Real,
            "Float64",
            |i, v, x| i.set_real(v, x),
            |x: f64| x,
        )
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SetInt32(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: size_t,
    values: *const fmi3Int32,
    nValues: size_t,
) -> fmi3Status {
    call(instance, sm::DISCRETE_SETTABLE, COMMON, "fmi3SetInt32", |inst, _| {
        set_values(
            inst,
            valueReferences,
            nValueReferences,
            values,
            nValues,
            VarType::Integer,
            "Int32",
            |i, v, x| i.set_integer(v, x),
            |x: i32| x,
        )
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SetBoolean(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: size_t,
    values: *const fmi3Boolean,
    nValues: size_t,
) -> fmi3Status {
    call(instance, sm::DISCRETE_SETTABLE, COMMON, "fmi3SetBoolean", |inst, _| {
        set_values(
            inst,
            valueReferences,
            nValueReferences,
            values,
            nValues,
            VarType::Boolean,
            "Boolean",
            |i, v, x| i.set_boolean(v, x),
            |x: u8| i32::from(x != 0),
        )
    })
}

/// The getters and setters of the types no variable of these models has: nothing to do for
/// no value references, an unknown value reference otherwise. `$settable` is where the setter
/// is allowed: in Continuous-Time Mode only continuous-time variables may be set, which only
/// the floating-point types can be.
macro_rules! absent_type {
    ($get:ident, $set:ident, $c_type:ty, $type_name:literal, $settable:expr) => {
        #[no_mangle]
        pub unsafe extern "C" fn $get(
            instance: fmi3Instance,
            valueReferences: *const fmi3ValueReference,
            nValueReferences: size_t,
            values: *mut $c_type,
            nValues: size_t,
        ) -> fmi3Status {
            call(instance, sm::GETTABLE, COMMON, stringify!($get), |_, _| {
                absent(
                    valueReferences,
                    nValueReferences,
                    values.cast_const(),
                    nValues,
                    $type_name,
                )
            })
        }

        #[no_mangle]
        pub unsafe extern "C" fn $set(
            instance: fmi3Instance,
            valueReferences: *const fmi3ValueReference,
            nValueReferences: size_t,
            values: *const $c_type,
            nValues: size_t,
        ) -> fmi3Status {
            call(instance, $settable, COMMON, stringify!($set), |_, _| {
                absent(valueReferences, nValueReferences, values, nValues, $type_name)
            })
        }
    };
}

unsafe fn absent<C>(
    vr: *const fmi3ValueReference,
    nvr: usize,
    values: *const C,
    n: usize,
    type_name: &str,
) -> Result<fmi3Status, String> {
    let vrs = slice(vr, nvr, "valueReferences")?;
    check_array(values, n, "values")?;
    match vrs.first() {
        Some(v) => Err(format!(
            "unknown value reference {v} (this model has no {type_name} variables)"
        )),
        None if n != 0 => Err(format!("no value references, but nValues = {n}")),
        None => OK,
    }
}

absent_type!(
    fmi3GetFloat32,
    fmi3SetFloat32,
    fmi3Float32,
    "Float32",
    sm::FLOAT_SETTABLE
);
absent_type!(fmi3GetInt8, fmi3SetInt8, fmi3Int8, "Int8", sm::DISCRETE_SETTABLE);
absent_type!(fmi3GetUInt8, fmi3SetUInt8, fmi3UInt8, "UInt8", sm::DISCRETE_SETTABLE);
absent_type!(fmi3GetInt16, fmi3SetInt16, fmi3Int16, "Int16", sm::DISCRETE_SETTABLE);
absent_type!(
    fmi3GetUInt16,
    fmi3SetUInt16,
    fmi3UInt16,
    "UInt16",
    sm::DISCRETE_SETTABLE
);
absent_type!(
    fmi3GetUInt32,
    fmi3SetUInt32,
    fmi3UInt32,
    "UInt32",
    sm::DISCRETE_SETTABLE
);
absent_type!(fmi3GetInt64, fmi3SetInt64, fmi3Int64, "Int64", sm::DISCRETE_SETTABLE);
absent_type!(
    fmi3GetUInt64,
    fmi3SetUInt64,
    fmi3UInt64,
    "UInt64",
    sm::DISCRETE_SETTABLE
);
absent_type!(
    fmi3GetString,
    fmi3SetString,
    fmi3String,
    "String",
    sm::DISCRETE_SETTABLE
);
absent_type!(fmi3GetClock, fmi3SetClock, fmi3Clock, "Clock", sm::DISCRETE_SETTABLE);

#[no_mangle]
pub unsafe extern "C" fn fmi3GetBinary(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: size_t,
    valueSizes: *mut size_t,
    values: *mut fmi3Binary,
    nValues: size_t,
) -> fmi3Status {
    call(instance, sm::GETTABLE, COMMON, "fmi3GetBinary", |_, _| {
        check_array(valueSizes.cast_const(), nValues, "valueSizes")?;
        absent(
            valueReferences,
            nValueReferences,
            values.cast_const(),
            nValues,
            "Binary",
        )
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SetBinary(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: size_t,
    valueSizes: *const size_t,
    values: *const fmi3Binary,
    nValues: size_t,
) -> fmi3Status {
    call(instance, sm::DISCRETE_SETTABLE, COMMON, "fmi3SetBinary", |_, _| {
        check_array(valueSizes, nValues, "valueSizes")?;
        absent(valueReferences, nValueReferences, values, nValues, "Binary")
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3GetNumberOfVariableDependencies(
    instance: fmi3Instance,
    _valueReference: fmi3ValueReference,
    _nDependencies: *mut size_t,
) -> fmi3Status {
    not_provided(
        instance,
        "fmi3GetNumberOfVariableDependencies",
        "the dependencies are listed in the model description's ModelStructure",
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi3GetVariableDependencies(
    instance: fmi3Instance,
    _dependent: fmi3ValueReference,
    _elementIndicesOfDependent: *mut size_t,
    _independents: *mut fmi3ValueReference,
    _elementIndicesOfIndependents: *mut size_t,
    _dependencyKinds: *mut libc::c_int,
    _nDependencies: size_t,
) -> fmi3Status {
    not_provided(
        instance,
        "fmi3GetVariableDependencies",
        "the dependencies are listed in the model description's ModelStructure",
    )
}

// ---------------------------------------------------------------------------------------------
// FMU state: the same snapshots as FMI 2.

#[no_mangle]
pub unsafe extern "C" fn fmi3GetFMUState(instance: fmi3Instance, FMUState: *mut fmi3FMUState) -> fmi3Status {
    call(instance, sm::ANY_BUT_FATAL, COMMON, "fmi3GetFMUState", |inst, _| {
        if FMUState.is_null() {
            return Err("FMUState is NULL".into());
        }
        let state = inst.get_fmu_state(*FMUState)?;
        *FMUState = state;
        OK
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SetFMUState(instance: fmi3Instance, FMUState: fmi3FMUState) -> fmi3Status {
    call(instance, sm::ANY_BUT_FATAL, COMMON, "fmi3SetFMUState", |inst, _| {
        inst.set_fmu_state(FMUState)?;
        OK
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3FreeFMUState(instance: fmi3Instance, FMUState: *mut fmi3FMUState) -> fmi3Status {
    call(instance, sm::ANY_BUT_FATAL, COMMON, "fmi3FreeFMUState", |inst, _| {
        if FMUState.is_null() {
            return Err("FMUState is NULL".into());
        }
        let state = *FMUState;
        if state.is_null() {
            return OK;
        }
        inst.free_fmu_state(state)?;
        *FMUState = std::ptr::null_mut();
        OK
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SerializedFMUStateSize(
    instance: fmi3Instance,
    FMUState: fmi3FMUState,
    size: *mut size_t,
) -> fmi3Status {
    call(
        instance,
        sm::ANY_BUT_FATAL,
        COMMON,
        "fmi3SerializedFMUStateSize",
        |inst, _| {
            if size.is_null() {
                return Err("size is NULL".into());
            }
            *size = inst.serialize_fmu_state(FMUState)?.len();
            OK
        },
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SerializeFMUState(
    instance: fmi3Instance,
    FMUState: fmi3FMUState,
    serializedState: *mut fmi3Byte,
    size: size_t,
) -> fmi3Status {
    call(
        instance,
        sm::ANY_BUT_FATAL,
        COMMON,
        "fmi3SerializeFMUState",
        |inst, _| {
            let bytes = inst.serialize_fmu_state(FMUState)?;
            if size < bytes.len() {
                return Err(format!(
                    "the buffer holds {size} bytes but the state needs {}",
                    bytes.len()
                ));
            }
            check_array(serializedState.cast_const(), bytes.len(), "serializedState")?;
            // SAFETY: the importer's buffer holds at least bytes.len() bytes; ours cannot overlap it.
            std::ptr::copy_nonoverlapping(bytes.as_ptr(), serializedState, bytes.len());
            OK
        },
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi3DeserializeFMUState(
    instance: fmi3Instance,
    serializedState: *const fmi3Byte,
    size: size_t,
    FMUState: *mut fmi3FMUState,
) -> fmi3Status {
    call(
        instance,
        sm::ANY_BUT_FATAL,
        COMMON,
        "fmi3DeserializeFMUState",
        |inst, _| {
            if FMUState.is_null() {
                return Err("FMUState is NULL".into());
            }
            let bytes = slice(serializedState, size, "serializedState")?;
            let state = inst.deserialize_fmu_state(bytes)?;
            FMUState.write(state);
            OK
        },
    )
}

// ---------------------------------------------------------------------------------------------
// Partial derivatives

/// The declaration scalars of the FMI 3 variables `vrs`, in order.
fn scalars_of(inst: &dyn Component, vrs: &[fmi3ValueReference], what: &str) -> Result<Vec<u32>, String> {
    let v = view(inst.declaration());
    let mut out = Vec::new();
    for &vr in vrs {
        let a = v
            .variable(vr)
            .ok_or_else(|| format!("{what}: unknown value reference {vr}"))?;
        out.extend_from_slice(&a.elements);
    }
    Ok(out)
}

#[no_mangle]
pub unsafe extern "C" fn fmi3GetDirectionalDerivative(
    instance: fmi3Instance,
    unknowns: *const fmi3ValueReference,
    nUnknowns: size_t,
    knowns: *const fmi3ValueReference,
    nKnowns: size_t,
    seed: *const fmi3Float64,
    nSeed: size_t,
    sensitivity: *mut fmi3Float64,
    nSensitivity: size_t,
) -> fmi3Status {
    call(
        instance,
        sm::DIRECTIONAL_DERIVATIVE,
        COMMON,
        "fmi3GetDirectionalDerivative",
        |inst, _| {
            let unknown = scalars_of(inst, slice(unknowns, nUnknowns, "unknowns")?, "unknowns")?;
            let known = scalars_of(inst, slice(knowns, nKnowns, "knowns")?, "knowns")?;
            let seed = slice(seed, nSeed, "seed")?;
            check_array(sensitivity.cast_const(), nSensitivity, "sensitivity")?;
            if seed.len() != known.len() || nSensitivity != unknown.len() {
                return Err(format!(
                "the knowns hold {} values and the unknowns {}, but nSeed = {nSeed} and nSensitivity = {nSensitivity}",
                known.len(),
                unknown.len()
            ));
            }
            let mut out = vec![0.0; unknown.len()];
            inst.get_directional_derivative(&unknown, &known, seed, &mut out)?;
            for (k, x) in out.iter().enumerate() {
                // SAFETY: nSensitivity = out.len() elements, checked non-NULL.
                sensitivity.add(k).write(*x);
            }
            OK
        },
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi3GetAdjointDerivative(
    instance: fmi3Instance,
    _unknowns: *const fmi3ValueReference,
    _nUnknowns: size_t,
    _knowns: *const fmi3ValueReference,
    _nKnowns: size_t,
    _seed: *const fmi3Float64,
    _nSeed: size_t,
    _sensitivity: *mut fmi3Float64,
    _nSensitivity: size_t,
) -> fmi3Status {
    not_provided(
        instance,
        "fmi3GetAdjointDerivative",
        "providesAdjointDerivatives = false",
    )
}

// ---------------------------------------------------------------------------------------------
// Configuration, clocks, scheduled execution: none in these models.

#[no_mangle]
pub unsafe extern "C" fn fmi3EnterConfigurationMode(instance: fmi3Instance) -> fmi3Status {
    not_provided(
        instance,
        "fmi3EnterConfigurationMode",
        "the models have no structural parameters",
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi3ExitConfigurationMode(instance: fmi3Instance) -> fmi3Status {
    not_provided(
        instance,
        "fmi3ExitConfigurationMode",
        "the models have no structural parameters",
    )
}

macro_rules! no_clock {
    ($name:ident, $($arg:ident: $ty:ty),*) => {
        #[no_mangle]
        pub unsafe extern "C" fn $name(instance: fmi3Instance, $($arg: $ty),*) -> fmi3Status {
            $(let _ = $arg;)*
            not_provided(instance, stringify!($name), "the models have no clocks")
        }
    };
}

no_clock!(fmi3GetIntervalDecimal, _vr: *const fmi3ValueReference, _n: size_t, _interval: *mut fmi3Float64, _qualifier: *mut fmi3IntervalQualifierRaw);
no_clock!(fmi3GetIntervalFraction, _vr: *const fmi3ValueReference, _n: size_t, _counter: *mut fmi3UInt64, _resolution: *mut fmi3UInt64, _qualifier: *mut fmi3IntervalQualifierRaw);
no_clock!(fmi3GetShiftDecimal, _vr: *const fmi3ValueReference, _n: size_t, _shift: *mut fmi3Float64);
no_clock!(fmi3GetShiftFraction, _vr: *const fmi3ValueReference, _n: size_t, _counter: *mut fmi3UInt64, _resolution: *mut fmi3UInt64);
no_clock!(fmi3SetIntervalDecimal, _vr: *const fmi3ValueReference, _n: size_t, _interval: *const fmi3Float64);
no_clock!(fmi3SetIntervalFraction, _vr: *const fmi3ValueReference, _n: size_t, _counter: *const fmi3UInt64, _resolution: *const fmi3UInt64);
no_clock!(fmi3SetShiftDecimal, _vr: *const fmi3ValueReference, _n: size_t, _shift: *const fmi3Float64);
no_clock!(fmi3SetShiftFraction, _vr: *const fmi3ValueReference, _n: size_t, _counter: *const fmi3UInt64, _resolution: *const fmi3UInt64);
no_clock!(fmi3ActivateModelPartition, _clock: fmi3ValueReference, _time: fmi3Float64);

#[no_mangle]
pub unsafe extern "C" fn fmi3EvaluateDiscreteStates(instance: fmi3Instance) -> fmi3Status {
    // No clocked partitions: nothing to evaluate.
    call(
        instance,
        sm::UPDATE_DISCRETE_STATES,
        COMMON,
        "fmi3EvaluateDiscreteStates",
        |_, _| OK,
    )
}

/// Writes `value` through the importer's pointer `p`; NULL is an error naming it.
unsafe fn put<T>(p: *mut T, value: T, what: &str) -> Result<(), String> {
    if p.is_null() {
        return Err(format!("{what} is NULL"));
    }
    p.write(value);
    Ok(())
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
        sm::UPDATE_DISCRETE_STATES,
        COMMON,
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
                Interface::ModelExchange => inst.new_discrete_states()?,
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
        sm::ENTER_CONTINUOUS_TIME_MODE,
        ME,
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
        sm::CONTINUOUS_TIME,
        ME,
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
    call(instance, sm::SET_TIME, ME, "fmi3SetTime", |inst, _| {
        inst.set_time(time)?;
        OK
    })
}

/// Fills an importer's state or indicator array (the FMI 2 helper: counts checked, through a
/// buffer, raw writes).
unsafe fn fill(
    inst: &mut dyn Component,
    out: *mut f64,
    n: usize,
    expected: usize,
    what: &str,
    get: impl FnOnce(&mut dyn Component, &mut [f64]) -> Result<(), String>,
) -> Result<fmi3Status, String> {
    fill_array(inst, out, n, expected, what, get)?;
    OK
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SetContinuousStates(
    instance: fmi3Instance,
    continuousStates: *const fmi3Float64,
    nContinuousStates: size_t,
) -> fmi3Status {
    call(
        instance,
        sm::CONTINUOUS_TIME,
        ME,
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
    call(
        instance,
        sm::ME_INQUIRY,
        ME,
        "fmi3GetContinuousStateDerivatives",
        |inst, _| {
            let n = inst.me_counts().0;
            fill(inst, derivatives, nContinuousStates, n, "nContinuousStates", |i, b| {
                i.get_derivatives(b)
            })
        },
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi3GetEventIndicators(
    instance: fmi3Instance,
    eventIndicators: *mut fmi3Float64,
    nEventIndicators: size_t,
) -> fmi3Status {
    call(instance, sm::ME_INQUIRY, ME, "fmi3GetEventIndicators", |inst, _| {
        let n = inst.me_counts().1;
        fill(
            inst,
            eventIndicators,
            nEventIndicators,
            n,
            "nEventIndicators",
            |i, b| i.get_event_indicators(b),
        )
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3GetContinuousStates(
    instance: fmi3Instance,
    continuousStates: *mut fmi3Float64,
    nContinuousStates: size_t,
) -> fmi3Status {
    call(instance, sm::ME_INQUIRY, ME, "fmi3GetContinuousStates", |inst, _| {
        let n = inst.me_counts().0;
        fill(
            inst,
            continuousStates,
            nContinuousStates,
            n,
            "nContinuousStates",
            |i, b| i.get_continuous_states(b),
        )
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3GetNominalsOfContinuousStates(
    instance: fmi3Instance,
    nominals: *mut fmi3Float64,
    nContinuousStates: size_t,
) -> fmi3Status {
    call(
        instance,
        sm::ME_INQUIRY | FmiState::Instantiated.bit(),
        ME,
        "fmi3GetNominalsOfContinuousStates",
        |inst, _| {
            let n = inst.me_counts().0;
            fill(inst, nominals, nContinuousStates, n, "nContinuousStates", |i, b| {
                i.get_nominals(b)
            })
        },
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi3GetNumberOfEventIndicators(
    instance: fmi3Instance,
    nEventIndicators: *mut size_t,
) -> fmi3Status {
    call(
        instance,
        sm::ANY_BUT_FATAL,
        ME,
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
        sm::ANY_BUT_FATAL,
        ME,
        "fmi3GetNumberOfContinuousStates",
        |inst, _| {
            put(nContinuousStates, inst.me_counts().0, "nContinuousStates")?;
            OK
        },
    )
}

// ---------------------------------------------------------------------------------------------
// Co-Simulation

#[no_mangle]
pub unsafe extern "C" fn fmi3EnterStepMode(instance: fmi3Instance) -> fmi3Status {
    call(instance, sm::ENTER_STEP_MODE, CS, "fmi3EnterStepMode", |inst, _| {
        inst.set_fmi_state(FmiState::StepComplete);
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
        sm::OUTPUT_DERIVATIVES,
        CS,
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
    call(instance, sm::DO_STEP, CS, "fmi3DoStep", |inst, _| {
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
