//! What every exported function of both standards does at the C boundary: reading the
//! importer's strings and arrays (checking every pointer and length), the call frame that
//! checks the call sequence, catches panics and renders errors (`"<function>: <why>"`), and the
//! buffered copy into the importer's output arrays.
//!
//! # Safety
//! The importer's pointers must be what the standards say they are (an instance returned by
//! an instantiate function and not yet freed, used by one thread at a time; arrays of the
//! announced length; NUL-terminated strings); NULL pointers are checked and refused with a
//! message. The importer's arrays are never borrowed as `&mut [T]`: C lets an output array
//! overlap an input array (the value references, say), which Rust references must not. Input
//! arrays are read as shared slices (shared references may alias each other, and every bit
//! pattern is a valid `u32`, `i32` or `f64`); results are copied out element by element with
//! raw writes.

use super::instance::FmuInstance;
use super::logging::{Category, Status};
use super::state_machine::{CallRule, FmiState};
use libc::c_char;
use std::ffi::CStr;
use std::panic::{catch_unwind, AssertUnwindSafe};

/// The instance behind its object-safe interface, as each standard's own instance type holds
/// it (`fmi2::Fmi2Instance`, `fmi3::Fmi3Instance`: an instance pointer of one standard leads to
/// that standard's type, and only that boundary turns its pointer back into it).
pub type InstanceBox = Box<dyn FmuInstance>;

/// Reads a C string argument; NULL and invalid UTF-8 are errors naming the argument.
///
/// # Safety
/// `p` is NULL or a NUL-terminated string that outlives the returned borrow.
pub unsafe fn c_str<'a>(p: *const c_char, what: &str) -> Result<&'a str, String> {
    if p.is_null() {
        return Err(format!("{what} is NULL"));
    }
    CStr::from_ptr(p)
        .to_str()
        .map_err(|_| format!("{what} is not valid UTF-8"))
}

/// The answer to a get or set of a variable type these models do not have (`type_name`):
/// nothing to do for no value references, an unknown value reference otherwise.
pub fn absent_type(vrs: &[u32], type_name: &str) -> Result<(), String> {
    match vrs.first() {
        Some(v) => Err(format!(
            "unknown value reference {v} (this model has no {type_name} variables)"
        )),
        None => Ok(()),
    }
}

/// The instance name of an instantiate call: both standards require at least one character
/// that is not white space.
///
/// # Safety
/// `p` is NULL or a NUL-terminated string.
pub unsafe fn instance_name<'a>(p: *const c_char) -> Result<&'a str, String> {
    let name = c_str(p, "instanceName")?;
    if name.trim().is_empty() {
        return Err("instanceName is empty".into());
    }
    Ok(name)
}

/// `SetDebugLogging` of both standards: the importer's `n` category names read, then applied
/// to the instance's logger (no names: all categories).
///
/// # Safety
/// `categories` is NULL (for `n = 0`) or points to `n` C strings.
pub unsafe fn set_debug_logging(
    inst: &mut dyn FmuInstance,
    on: bool,
    categories: *const *const c_char,
    n: usize,
) -> Result<(), String> {
    let names = slice(categories, n, "categories")?
        .iter()
        .map(|&p| c_str(p, "category name").map(str::to_string))
        .collect::<Result<Vec<_>, _>>()?;
    inst.logger_mut().set_debug_logging(on, &names)
}

/// Checks an importer's array of `n` elements: NULL is allowed only for zero length, and the
/// length must be possible for `T`.
pub fn check_array<T>(p: *const T, n: usize, what: &str) -> Result<(), String> {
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
///
/// # Safety
/// `p` is NULL (for `n = 0`) or points to `n` readable elements that outlive the borrow.
pub unsafe fn slice<'a, T>(p: *const T, n: usize, what: &str) -> Result<&'a [T], String> {
    check_array(p, n, what)?;
    Ok(if n == 0 { &[] } else { std::slice::from_raw_parts(p, n) })
}

pub fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".into())
}

/// The panic of the test hooks in each boundary's `testing` module.
pub fn injected_panic(name: &str) -> ! {
    panic!("{name}: panic injected by a test hook (pneumatic_robot::fmi2::testing or fmi3::testing)")
}

/// `FreeInstance` of both standards: the instance behind `p` (a `Box::into_raw` of a `T`, or
/// NULL: nothing to do) dropped. A panic on the way, in a drop or injected by a test hook
/// (`take_injected_panic` of the instance), goes no further than this frame.
///
/// # Safety
/// `p` is NULL or what an instantiate function returned, not freed yet; freed once.
pub unsafe fn free_instance<T>(p: *mut T, name: &str, take_injected_panic: impl FnOnce(&mut T) -> bool) {
    if p.is_null() {
        return;
    }
    let _ = catch_unwind(AssertUnwindSafe(|| {
        let mut instance = Box::from_raw(p);
        if take_injected_panic(&mut instance) {
            injected_panic(name); // unwinding drops (frees) the instance
        }
        drop(instance);
    }));
}

/// How a guarded call ended (see [`guarded`]).
pub enum Outcome<T> {
    Done(T),
    /// Refused or failed: the message is logged and the instance is in the error state.
    Failed,
    /// A panic was caught: logged as fatal, the instance is fatal.
    Panicked,
}

/// The frame of every function that takes an instance, FMI 2 and FMI 3 alike: the call trace,
/// the call sequence (the function's [`CallRule`]), and the rendering of
/// errors (`"<function>: <why>"`) and panics.
// Inlined into each exported function: out of line, the frame and what it changed in the
// inlining below cost about 155 instructions of every plant step (callgrind,
// docs/performance.md).
#[inline]
pub fn guarded<T>(
    instance: &mut dyn FmuInstance,
    name: &str,
    rule: CallRule,
    body: impl FnOnce(&mut dyn FmuInstance) -> Result<T, String>,
) -> Outcome<T> {
    let result = catch_unwind(AssertUnwindSafe(|| {
        if instance.logger().is_enabled(Category::Calls) {
            instance.logger().log(Status::Ok, Category::Calls, name);
        }
        if instance.take_injected_panic() {
            injected_panic(name);
        }
        instance.check_allowed(rule)?;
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
                instance.logger().log(Status::Fatal, Category::Error, &message)
            }));
            Outcome::Panicked
        }
    }
}

/// Largest number of continuous states or event indicators of any model here (the arrays go
/// through a buffer of this size, so nothing is allocated and the importer's array is never
/// borrowed mutably).
const ME_BUFFER: usize = 32;

/// Checks that the importer's array length `n` is the model's count `expected`.
pub fn check_count(n: usize, expected: usize, what: &str) -> Result<(), String> {
    if n != expected {
        Err(format!("{what} = {n}, but this model has {expected}"))
    } else if expected > ME_BUFFER {
        Err(format!("{what} = {n} exceeds the supported {ME_BUFFER}"))
    } else {
        Ok(())
    }
}

/// The arrays of Model Exchange that the model fills for the importer.
#[derive(Clone, Copy, Debug)]
pub enum ModelArray {
    ContinuousStates,
    Derivatives,
    EventIndicators,
    Nominals,
}

impl ModelArray {
    /// The model's length of the array: its number of states or of event indicators.
    fn len(self, inst: &dyn FmuInstance) -> usize {
        let (states, indicators) = inst.me_counts();
        match self {
            Self::EventIndicators => indicators,
            _ => states,
        }
    }

    fn read(self, inst: &mut dyn FmuInstance, out: &mut [f64]) -> Result<(), String> {
        match self {
            Self::ContinuousStates => inst.get_continuous_states(out),
            Self::Derivatives => inst.get_derivatives(out),
            Self::EventIndicators => inst.get_event_indicators(out),
            Self::Nominals => inst.get_nominals(out),
        }
    }
}

/// Fills the importer's array `out` of `n` elements (the standard's name of `n`: `count_name`)
/// with `array`, after checking `n` against the model's length, through a buffer (FMI 2 and
/// FMI 3 alike).
///
/// # Safety
/// `out` is NULL (for `n = 0`) or points to `n` writable elements.
pub unsafe fn fill_array(
    inst: &mut dyn FmuInstance,
    array: ModelArray,
    out: *mut f64,
    n: usize,
    count_name: &str,
) -> Result<(), String> {
    check_count(n, array.len(inst), count_name)?;
    check_array(out.cast_const(), n, "the array")?;
    let mut buffer = [0.0; ME_BUFFER];
    array.read(inst, &mut buffer[..n])?;
    for (k, x) in buffer[..n].iter().enumerate() {
        // SAFETY: the importer's array holds n elements (checked non-NULL for n > 0).
        out.add(k).write(*x);
    }
    Ok(())
}
