//! Getting and setting the variables of FMI 2.0, and their directional derivatives.
#![allow(non_snake_case, clippy::missing_safety_doc)]

use super::call::{call, OK};
use super::state_table as rules;
use super::types::*;
use crate::fmi::c_boundary::{absent_type, check_array, slice};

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
            call(c, rules::GET_VALUES, stringify!($fn_name), |inst| {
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

// Reals and integers go to the instance as the importer passed them, so their set allocates
// nothing. Both arrays are only read (shared slices may overlap).
macro_rules! setter {
    ($fn_name:ident, $c_type:ty, $method:ident) => {
        #[no_mangle]
        pub unsafe extern "C" fn $fn_name(
            c: fmi2Component,
            vr: *const fmi2ValueReference,
            nvr: size_t,
            value: *const $c_type,
        ) -> fmi2Status {
            call(c, rules::SET_VALUES, stringify!($fn_name), |inst| {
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

/// fmi2Boolean is an `int` (0 false, anything else true): converted to `bool` for the instance.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetBoolean(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: size_t,
    value: *const fmi2Boolean,
) -> fmi2Status {
    call(c, rules::SET_VALUES, "fmi2SetBoolean", |inst| {
        let vrs = slice(vr, nvr, "vr")?;
        let values: Vec<bool> = slice(value, nvr, "value")?.iter().map(|&b| b != fmi2False).collect();
        inst.set_boolean(vrs, &values)?;
        OK
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetString(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: size_t,
    value: *mut fmi2String,
) -> fmi2Status {
    call(c, rules::GET_VALUES, "fmi2GetString", |_| {
        let vrs = slice(vr, nvr, "vr")?;
        check_array(value.cast_const(), nvr, "value")?;
        absent_type(vrs, "String")?;
        OK
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetString(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: size_t,
    value: *const fmi2String,
) -> fmi2Status {
    call(c, rules::SET_VALUES, "fmi2SetString", |_| {
        let vrs = slice(vr, nvr, "vr")?;
        slice(value, nvr, "value")?;
        absent_type(vrs, "String")?;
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
        rules::GET_DIRECTIONAL_DERIVATIVE,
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
