//! The frame of every FMI 3.0 function that takes an instance, what an `fmi3Instance` points
//! to, and the importer's logger in FMI 3.0's form.

use super::types::*;
use crate::fmi::c_boundary::{guarded, InstanceBox, Outcome};
use crate::fmi::instance::FmuInstance;
use crate::fmi::logging::{LogSink, Status};
use crate::fmi::state_machine::CallRule;
use std::ffi::{CStr, CString};

pub(super) const OK: Result<fmi3Status, String> = Ok(fmi3Status::fmi3OK);

/// What an `fmi3Instance` points to: the instance and what FMI 3 adds to it.
pub struct Fmi3Instance {
    pub(super) instance: InstanceBox,
    /// Co-Simulation: the importer handles Event Mode (`eventModeUsed`); after initialisation
    /// the instance is then in Event Mode and enters Step Mode with `fmi3EnterStepMode`. The
    /// models have no events in Co-Simulation, so nothing else changes.
    pub(super) event_mode_used: bool,
}

impl Fmi3Instance {
    /// The instance behind a non-NULL `c`.
    ///
    /// # Safety
    /// `c` is what an `fmi3Instantiate*` returned and not yet freed, used by one thread at a
    /// time.
    pub(super) unsafe fn behind<'a>(c: fmi3Instance) -> &'a mut Self {
        &mut *(c as *mut Self)
    }
}

/// Runs `body` on the instance behind `c` (with its `eventModeUsed` flag) if `rule` allows
/// the call now (the core's [`guarded`] frame), and answers in FMI 3.0's statuses.
///
/// # Safety
/// `c` is NULL or what an `fmi3Instantiate*` returned and not yet freed, used by one thread at
/// a time.
pub(super) unsafe fn call(
    c: fmi3Instance,
    rule: CallRule,
    name: &str,
    body: impl FnOnce(&mut dyn FmuInstance, &mut bool) -> Result<fmi3Status, String>,
) -> fmi3Status {
    if c.is_null() {
        return fmi3Status::fmi3Error;
    }
    let instance = Fmi3Instance::behind(c);
    let event_mode_used = &mut instance.event_mode_used;
    match guarded(&mut *instance.instance, name, rule, |inst| body(inst, event_mode_used)) {
        Outcome::Done(status) => status,
        Outcome::Failed => fmi3Status::fmi3Error,
        Outcome::Panicked => fmi3Status::fmi3Fatal,
    }
}

/// An exported `fmi3Get<Type>` or `fmi3Set<Type>` (`$values` is `*mut` or `*const` of the C
/// type): the standard's signature, the frame of [`call`] under `$rule`, and `$body` with the
/// instance and the arguments under the names the caller gives them.
macro_rules! value_function {
    ($name:ident, $values:ty, $rule:expr,
     |$inst:pat_param, $vr:ident, $nvr:ident, $vals:ident, $n:ident| $body:expr) => {
        #[no_mangle]
        pub unsafe extern "C" fn $name(
            instance: fmi3Instance,
            valueReferences: *const fmi3ValueReference,
            nValueReferences: size_t,
            values: $values,
            nValues: size_t,
        ) -> fmi3Status {
            call(instance, $rule, stringify!($name), |$inst, _| {
                let ($vr, $nvr, $vals, $n) = (valueReferences, nValueReferences, values, nValues);
                $body
            })
        }
    };
}
pub(super) use value_function;

/// A function this FMU does not provide: refused with `why` in every state but the fatal one.
pub(super) unsafe fn not_provided(c: fmi3Instance, name: &str, why: &str) -> fmi3Status {
    call(c, super::state_table::NOT_PROVIDED, name, |_, _| {
        Err(format!("not provided: {why}"))
    })
}

/// Writes `value` through the importer's pointer `p`; NULL is an error naming it.
pub(super) unsafe fn put<T>(p: *mut T, value: T, what: &str) -> Result<(), String> {
    if p.is_null() {
        return Err(format!("{what} is NULL"));
    }
    p.write(value);
    Ok(())
}

/// The importer's `fmi3LogMessageCallback` with its instance environment.
pub(super) struct Fmi3Log {
    callback: fmi3LogMessageCallback,
    environment: fmi3InstanceEnvironment,
}

// The environment pointer is the importer's; it is only handed back to its own callback.
unsafe impl Send for Fmi3Log {}

impl Fmi3Log {
    /// The sink for `callback` (None when the importer gave a NULL logger).
    pub(super) fn sink(
        callback: fmi3LogMessageCallback,
        environment: fmi3InstanceEnvironment,
    ) -> Option<Box<dyn LogSink>> {
        callback?;
        Some(Box::new(Self { callback, environment }))
    }
}

impl LogSink for Fmi3Log {
    fn emit(&self, status: Status, category: &CStr, message: &str) {
        let Some(callback) = self.callback else { return };
        let status = match status {
            Status::Ok => fmi3Status::fmi3OK,
            Status::Warning => fmi3Status::fmi3Warning,
            Status::Discard => fmi3Status::fmi3Discard,
            Status::Error => fmi3Status::fmi3Error,
            Status::Fatal => fmi3Status::fmi3Fatal,
        };
        // FMI 3 passes the message as text, not as a format: nothing to escape.
        let text = CString::new(message.replace('\0', " ")).unwrap_or_default();
        // SAFETY: the callback and environment were given by the importer for this purpose;
        // both strings are valid NUL-terminated C strings that outlive the call.
        unsafe { callback(self.environment, status, category.as_ptr(), text.as_ptr()) }
    }
}
