//! What FMI 3.0 offers and these models do not use, refused with a message: the variable
//! types no variable has (Float32, (U)Int8/16/64, UInt32, String, Binary, Clock), variable
//! dependencies (they are in the model description), adjoint derivatives, configuration mode,
//! clocks and scheduled execution.
#![allow(non_snake_case, clippy::missing_safety_doc, clippy::too_many_arguments)]

use super::call::{call, not_provided, value_function, OK};
use super::state_table as rules;
use super::types::*;
use crate::fmi::c_boundary::{check_array, slice};

/// The getters and setters of the types no variable of these models has: nothing to do for
/// no value references, an unknown value reference otherwise. `$settable` is where the setter
/// is allowed: in Continuous-Time Mode only continuous-time variables may be set, which only
/// the floating-point types can be.
macro_rules! absent_type {
    ($get:ident, $set:ident, $c_type:ty, $type_name:literal, $settable:expr) => {
        value_function!($get, *mut $c_type, rules::GET_VALUES, |_, vr, nvr, values, n| {
            absent(vr, nvr, values.cast_const(), n, $type_name)
        });
        value_function!($set, *const $c_type, $settable, |_, vr, nvr, values, n| {
            absent(vr, nvr, values, n, $type_name)
        });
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

absent_type!(fmi3GetFloat32, fmi3SetFloat32, fmi3Float32, "Float32", rules::SET_FLOAT);
absent_type!(fmi3GetInt8, fmi3SetInt8, fmi3Int8, "Int8", rules::SET_DISCRETE);
absent_type!(fmi3GetUInt8, fmi3SetUInt8, fmi3UInt8, "UInt8", rules::SET_DISCRETE);
absent_type!(fmi3GetInt16, fmi3SetInt16, fmi3Int16, "Int16", rules::SET_DISCRETE);
absent_type!(fmi3GetUInt16, fmi3SetUInt16, fmi3UInt16, "UInt16", rules::SET_DISCRETE);
absent_type!(fmi3GetUInt32, fmi3SetUInt32, fmi3UInt32, "UInt32", rules::SET_DISCRETE);
absent_type!(fmi3GetInt64, fmi3SetInt64, fmi3Int64, "Int64", rules::SET_DISCRETE);
absent_type!(fmi3GetUInt64, fmi3SetUInt64, fmi3UInt64, "UInt64", rules::SET_DISCRETE);
absent_type!(fmi3GetString, fmi3SetString, fmi3String, "String", rules::SET_DISCRETE);
absent_type!(fmi3GetClock, fmi3SetClock, fmi3Clock, "Clock", rules::SET_DISCRETE);

#[no_mangle]
pub unsafe extern "C" fn fmi3GetBinary(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: size_t,
    valueSizes: *mut size_t,
    values: *mut fmi3Binary,
    nValues: size_t,
) -> fmi3Status {
    call(instance, rules::GET_VALUES, "fmi3GetBinary", |_, _| {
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
    call(instance, rules::SET_DISCRETE, "fmi3SetBinary", |_, _| {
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
