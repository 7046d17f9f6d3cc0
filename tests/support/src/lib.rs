//! The variadic C logger for the Rust tests and benchmarks (`tests/c/test_logger.c`), linked
//! into whatever depends on this crate, and the [`LogSink`] it writes into. The main crate
//! takes it as a dev-dependency only, so none of it reaches the FMU binary.
//!
//! The C function is `fmi_test_logger`, with exactly the signature of `fmi2CallbackLogger`.
//! Its users declare it with their own FMI types (`tests/fmi2_common/mod.rs`): this crate knows no
//! FMI types, so it needs no dependency on the FMU crate.
//!
//! `fmi_test_logger` formats the message like an importer (printf with no arguments, so `%%`
//! becomes `%`) and passes the result to the sink function stored at the start of the
//! componentEnvironment: a pointer to a [`LogSink`].

use std::ffi::{c_char, c_int, c_void, CStr};
use std::sync::{Mutex, PoisonError};

/// Messages the logger received. `#[repr(C)]` with the sink function first: that is the
/// `fmi_test_log_target` of test_logger.c, which the C logger reads from the
/// componentEnvironment (a pointer to this struct) and calls with that pointer.
#[repr(C)]
pub struct LogSink {
    /// The non-variadic function the C logger hands each message to: [`record`].
    sink: unsafe extern "C" fn(*mut c_void, *const c_char, c_int, *const c_char, *const c_char, *const c_char),
    /// (status, category, message as formatted by the logger, i.e. what a user reads); the
    /// status is an `fmi2Status` as int.
    pub messages: Mutex<Vec<(i32, String, String)>>,
    /// The message of each entry of `messages` as the FMU passed it: a printf format.
    pub formats: Mutex<Vec<String>>,
    /// The instance name passed with each message.
    pub names: Mutex<Vec<String>>,
}

impl Default for LogSink {
    fn default() -> Self {
        LogSink {
            sink: record,
            messages: Mutex::default(),
            formats: Mutex::default(),
            names: Mutex::default(),
        }
    }
}

/// The sink `fmi_test_logger` calls (non-variadic, so Rust can define it): the
/// componentEnvironment it came with, the instance name, the status, the category, the message
/// as the FMU passed it (a printf format) and as formatted.
///
/// # Safety
/// `environment` must point to a live [`LogSink`]; the strings must be NUL-terminated and valid
/// during the call (NULL is tolerated and recorded as empty).
unsafe extern "C" fn record(
    environment: *mut c_void,
    instance_name: *const c_char,
    status: c_int,
    category: *const c_char,
    format: *const c_char,
    formatted: *const c_char,
) {
    // SAFETY: the environment is a LogSink given to the FMU with the logger, which outlives its
    // instances (its users keep the sink alive while the instance logs).
    let sink = unsafe { &*(environment as *const LogSink) };
    let text = |p: *const c_char| {
        if p.is_null() {
            String::new()
        } else {
            // SAFETY: a non-NULL string from the logger is NUL-terminated and valid during
            // this call (the FMU's own strings, or the logger's formatted buffer).
            unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
        }
    };
    // Called from C: a mutex poisoned by a failed assertion elsewhere must not panic here
    // (that would abort the process instead of reporting the first failure).
    let push = |list: &Mutex<Vec<String>>, x: String| list.lock().unwrap_or_else(PoisonError::into_inner).push(x);
    sink.messages
        .lock()
        .unwrap_or_else(PoisonError::into_inner)
        .push((status, text(category), text(formatted)));
    push(&sink.formats, text(format));
    push(&sink.names, text(instance_name));
}
