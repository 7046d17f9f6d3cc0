//! The variadic C logger for the Rust tests and benchmarks (`tests/c/test_logger.c`), linked
//! into whatever depends on this crate. The main crate takes it as a dev-dependency only, so
//! none of it reaches the FMU binary.
//!
//! The C function is `fmi_test_logger`, with exactly the signature of `fmi2CallbackLogger`.
//! Its users declare it with their own FMI types (`tests/common/mod.rs`): this crate knows no
//! FMI types, so it needs no dependency on the FMU crate.
//!
//! `fmi_test_logger` formats the message like an importer (printf with no arguments, so `%%`
//! becomes `%`) and passes the result to the sink stored at the start of the
//! componentEnvironment.

use std::ffi::{c_char, c_int, c_void};

/// Receives every message: the componentEnvironment it came with, the instance name, the
/// status (an `fmi2Status` as int), the category, the message as the FMU passed it (a printf
/// format) and as formatted. All strings are valid NUL-terminated C strings for the call only.
pub type LogSinkFn = unsafe extern "C" fn(
    environment: *mut c_void,
    instance_name: *const c_char,
    status: c_int,
    category: *const c_char,
    format: *const c_char,
    formatted: *const c_char,
);

/// `fmi_test_log_target` of test_logger.c. A componentEnvironment given together with
/// `fmi_test_logger` must point to a `#[repr(C)]` struct that starts with this.
#[repr(C)]
pub struct LogTarget {
    pub sink: LogSinkFn,
}
