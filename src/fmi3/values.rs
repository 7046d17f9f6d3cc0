//! Getting and setting the variables of FMI 3.0, and their directional derivatives. FMI 3
//! value references name (array) variables; the values of all of them, flattened in order,
//! map to the declaration's scalars through [`super::variables`].
#![allow(non_snake_case, clippy::missing_safety_doc, clippy::too_many_arguments)]

use super::call::{call, value_function, OK};
use super::state_table as rules;
use super::types::*;
use super::variables::{view, ArrayVariable};
use crate::declaration::variables::VarType;
use crate::fmi::c_boundary::{check_array, slice};
use crate::fmi::instance::{unknown_value_reference, FmuInstance};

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
        let a = v
            .variable(vr)
            .ok_or_else(|| unknown_value_reference(vr, v.variables.len()))?;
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

/// [`checked_variables`] that must hold `n_values` values in all.
fn variables_holding<'a>(
    inst: &dyn FmuInstance,
    vrs: &'a [fmi3ValueReference],
    n_values: usize,
    ty: VarType,
    type_name: &str,
) -> Result<impl Iterator<Item = &'static ArrayVariable> + 'a, String> {
    let (variables, total) = checked_variables(inst, vrs, ty, type_name)?;
    if total != n_values {
        return Err(format!(
            "the value references hold {total} values, but nValues = {n_values}"
        ));
    }
    Ok(variables)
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
    let variables = variables_holding(inst, vrs, n_values, ty, type_name)?;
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
    let variables = variables_holding(inst, vrs, n_values, ty, type_name)?;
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

/// `fmi3Get<Type>` and `fmi3Set<Type>` of a type the declaration has: through the instance's
/// getter and setter of that type, converting to and from the FMI 3 C type; setting is allowed
/// where `$set_rule` says.
macro_rules! typed_values {
    ($get:ident, $set:ident, $c_type:ty, $var_type:expr, $type_name:literal, $set_rule:expr,
     $getter:ident, $setter:ident, $to_c:expr, $from_c:expr) => {
        value_function!($get, *mut $c_type, rules::GET_VALUES, |inst, vr, nvr, out, n| {
            get_values(
                inst,
                vr,
                nvr,
                out,
                n,
                $var_type,
                $type_name,
                |i, v, o| i.$getter(v, o),
                $to_c,
            )
        });
        value_function!($set, *const $c_type, $set_rule, |inst, vr, nvr, values, n| {
            set_values(
                inst,
                vr,
                nvr,
                values,
                n,
                $var_type,
                $type_name,
                |i, v, x| i.$setter(v, x),
                $from_c,
            )
        });
    };
}

typed_values!(
    fmi3GetFloat64,
    fmi3SetFloat64,
    fmi3Float64,
    VarType::Real,
    "Float64",
    rules::SET_FLOAT,
    get_real,
    set_real,
    |x: f64| x,
    |x: f64| x
);
typed_values!(
    fmi3GetInt32,
    fmi3SetInt32,
    fmi3Int32,
    VarType::Integer,
    "Int32",
    rules::SET_DISCRETE,
    get_integer,
    set_integer,
    |x: i32| x,
    |x: i32| x
);
typed_values!(
    fmi3GetBoolean,
    fmi3SetBoolean,
    fmi3Boolean,
    VarType::Boolean,
    "Boolean",
    rules::SET_DISCRETE,
    get_boolean,
    set_boolean,
    |x: bool| if x { fmi3True } else { fmi3False },
    |x: u8| x != 0
);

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
