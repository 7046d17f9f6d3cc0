//! Hooks for the crate's own tests, reachable from Rust only (no C symbol): an `fmi3Instance`
//! points to an FMI 3 wrapper around the core's instance (the FMI 2.0 boundary has hooks of its
//! own for `fmi2Component`s).
#![doc(hidden)]

use super::call::Fmi3Instance;
use super::types::fmi3Instance;
use crate::fmi::FmiState;

/// Makes the next FMI 3 call on `c` panic inside its panic frame. Returns false for NULL.
///
/// # Safety
/// `c` must be NULL or a live instance returned by an `fmi3Instantiate*`, not in use elsewhere.
pub unsafe fn panic_on_next_call(c: fmi3Instance) -> bool {
    match (c as *mut Fmi3Instance).as_mut() {
        Some(instance) => {
            instance.instance.inject_panic_on_next_call();
            true
        }
        None => false,
    }
}

/// The state-machine state of `c` (None for NULL); FMI 3's Step Mode is
/// [`FmiState::StepMode`].
///
/// # Safety
/// As for [`panic_on_next_call`].
pub unsafe fn state(c: fmi3Instance) -> Option<FmiState> {
    (c as *const Fmi3Instance).as_ref().map(|i| i.instance.fmi_state())
}
