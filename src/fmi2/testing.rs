//! Hooks for the crate's own tests, reachable from Rust only: nothing here has a C symbol
//! (`#[no_mangle]`), so no importer of the FMU can reach it, and nothing is global: the panic
//! hook is a flag of one instance, the instantiation hook a closure passed down one call.
//!
//! They exist to prove that an internal panic (a bug) is answered with `fmi2Fatal`, or NULL from
//! `fmi2Instantiate`, instead of unwinding into the importer or aborting the process.
#![doc(hidden)]

use super::call::Fmi2Instance;
use super::lifecycle;
use super::types::*;
use crate::fmi::c_boundary::injected_panic;
use crate::fmi::FmiState;

/// Makes the next FMI call on `c` panic inside its panic frame (for `fmi2FreeInstance`, after
/// taking ownership, so the instance is still freed). Returns false for NULL.
///
/// # Safety
/// `c` must be NULL or a live instance returned by `fmi2Instantiate`, not in use elsewhere.
pub unsafe fn panic_on_next_call(c: fmi2Component) -> bool {
    match (c as *mut Fmi2Instance).as_mut() {
        Some(instance) => {
            instance.instance.inject_panic_on_next_call();
            true
        }
        None => false,
    }
}

/// The state-machine state of `c` (None for NULL).
///
/// # Safety
/// As for [`panic_on_next_call`].
pub unsafe fn state(c: fmi2Component) -> Option<FmiState> {
    (c as *const Fmi2Instance).as_ref().map(|i| i.instance.fmi_state())
}

/// `fmi2Instantiate` with a panic inside its panic frame, after the instance was built (so the
/// unwinding also has to free it). Must return NULL.
///
/// # Safety
/// As for `fmi2Instantiate`: the pointers are NULL or what the standard says they are.
pub unsafe fn instantiate_with_panic(
    instance_name: fmi2String,
    fmu_type: fmi2TypeRaw,
    guid: fmi2String,
    resource_location: fmi2String,
    functions: *const fmi2CallbackFunctions,
    logging_on: fmi2Boolean,
) -> fmi2Component {
    lifecycle::instantiate(
        instance_name,
        fmu_type,
        guid,
        resource_location,
        functions,
        logging_on,
        || injected_panic("fmi2Instantiate"),
    )
}
