//! Getting and setting the variables of FMI 3.0, and their directional derivatives. FMI 3
//! value references name (array) variables; the values of all of them, flattened in order,
//! map to the declaration's scalars through [`super::variables`].
#![allow(non_snake_case, clippy::missing_safety_doc, clippy::too_many_arguments)]

use super::call::{call, OK};
use super::state_table as rules;
use super::types::*;
use super::variables::{view, ArrayVariable};
use crate::fmi::c_boundary::{check_array, slice};
use crate::fmi::instance::FmuInstance;
use crate::models::variables::VarType;

// ---------------------------------------------------------------------------------------------
// Values: FMI 3 value references name (array) variables; the values of all of them, flattened
// in row-major order, fill the importer's array of nValues elements.

/// Values per chunk: the scalars go through fixed buffers, so nothing is allocated.
const CHUNK: usize = 64;

/// The FMI 3 variables behind `vrs`, checked to be of type `ty` (named `type_name` in
/// messages), and the total number of values they hold.
pub(super) fn checked_variables<'a>(
    inst: &dyn FmuInstance,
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
    inst: &mut dyn FmuInstance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    out: *mut C,
    n_values: usize,
    ty: VarType,
    type_name: &str,
    get: impl Fn(&mut dyn FmuInstance, &[u32], &mut [T]) -> Result<(), String>,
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
    inst: &mut dyn FmuInstance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    values: *const C,
    n_values: usize,
    ty: VarType,
    type_name: &str,
    set: impl Fn(&mut dyn FmuInstance, &[u32], &[T]) -> Result<(), String>,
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
    call(instance, rules::GET_VALUES, "fmi3GetFloat64", |inst, _| {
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
    call(instance, rules::GET_VALUES, "fmi3GetInt32", |inst, _| {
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
    call(instance, rules::GET_VALUES, "fmi3GetBoolean", |inst, _| {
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
    call(instance, rules::SET_FLOAT, "fmi3SetFloat64", |inst, _| {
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
    call(instance, rules::SET_DISCRETE, "fmi3SetInt32", |inst, _| {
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
    call(instance, rules::SET_DISCRETE, "fmi3SetBoolean", |inst, _| {
        set_values(
            inst,
            valueReferences,
            nValueReferences,
            values,
            nValues,
            VarType::Boolean,
            "Boolean",
            |i, v, x| i.set_boolean(v, x),
            |x: u8| x != 0,
        )
    })
}

// ---------------------------------------------------------------------------------------------
// Partial derivatives

/// The declaration scalars of the FMI 3 variables `vrs`, in order.
fn scalars_of(inst: &dyn FmuInstance, vrs: &[fmi3ValueReference], what: &str) -> Result<Vec<u32>, String> {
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
        rules::GET_DIRECTIONAL_DERIVATIVE,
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
