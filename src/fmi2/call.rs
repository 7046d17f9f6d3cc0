//! The frame of every FMI 2.0 function that takes an instance, what an `fmi2Component` points
//! to, and the importer's logger in FMI 2.0's form.

use super::types::{fmi2CallbackLogger, fmi2Component, fmi2ComponentEnvironment, fmi2Status};
use crate::fmi::c_boundary::{guarded, InstanceBox, Outcome};
use crate::fmi::instance::FmuInstance;
use crate::fmi::logging::{LogSink, Status};
use crate::fmi::state_machine::CallRule;
use std::ffi::{CStr, CString};

pub(super) const OK: Result<fmi2Status, String> = Ok(fmi2Status::fmi2OK);

/// What an `fmi2Component` points to: the instance (FMI 2.0 adds nothing to it). Its own type,
/// like FMI 3.0's `Fmi3Instance`, so that only this boundary turns its pointers back into
/// instances.
pub struct Fmi2Instance {
    pub(super) instance: InstanceBox,
}

impl Fmi2Instance {
    /// The instance behind a non-NULL `c`.
    ///
    /// # Safety
    /// `c` is what `fmi2Instantiate` returned and not yet freed, used by one thread at a time.
    pub(super) unsafe fn behind<'a>(c: fmi2Component) -> &'a mut Self {
        &mut *(c as *mut Self)
    }
}

/// Runs `body` on the instance behind `c` if `rule` allows the call now (the core's
/// [`guarded`] frame), and answers in FMI 2.0's statuses.
///
/// # Safety
/// `c` is NULL or what `fmi2Instantiate` returned and not yet freed, used by one thread at a
/// time (FMI 2.0 §2.1.5).
pub(super) unsafe fn call(
    c: fmi2Component,
    rule: CallRule,
    name: &str,
    body: impl FnOnce(&mut dyn FmuInstance) -> Result<fmi2Status, String>,
) -> fmi2Status {
    if c.is_null() {
        return fmi2Status::fmi2Error;
    }
    match guarded(&mut *Fmi2Instance::behind(c).instance, name, rule, body) {
        Outcome::Done(status) => status,
        Outcome::Failed => fmi2Status::fmi2Error,
        Outcome::Panicked => fmi2Status::fmi2Fatal,
    }
}

/// The importer's `fmi2CallbackLogger` with its environment and the instance's name.
pub(super) struct Fmi2Log {
    callback: fmi2CallbackLogger,
    environment: fmi2ComponentEnvironment,
    instance_name: CString,
}

// The environment pointer is the importer's; it is only handed back to its own callback.
unsafe impl Send for Fmi2Log {}

impl Fmi2Log {
    /// The sink for `callback` (None when the importer gave a NULL logger).
    pub(super) fn sink(
        callback: fmi2CallbackLogger,
        environment: fmi2ComponentEnvironment,
        instance_name: &str,
    ) -> Option<Box<dyn LogSink>> {
        callback?;
        Some(Box::new(Self {
            callback,
            environment,
            instance_name: CString::new(instance_name.replace('\0', " ")).unwrap_or_default(),
        }))
    }
}

/// `%` is doubled because importers pass the message to printf as the format string.
pub fn escape_percent(message: &str) -> CString {
    let escaped = message.replace('%', "%%").replace('\0', " ");
    CString::new(escaped).unwrap_or_default()
}

impl LogSink for Fmi2Log {
    fn emit(&self, status: Status, category: &CStr, message: &str) {
        let Some(callback) = self.callback else { return };
        let status = match status {
            Status::Ok => fmi2Status::fmi2OK,
            Status::Warning => fmi2Status::fmi2Warning,
            Status::Discard => fmi2Status::fmi2Discard,
            Status::Error => fmi2Status::fmi2Error,
            Status::Fatal => fmi2Status::fmi2Fatal,
        };
        let text = escape_percent(message);
        // SAFETY: the callback and environment were given by the importer for this purpose;
        // every string passed is a valid NUL-terminated C string that outlives the call.
        unsafe {
            callback(
                self.environment,
                self.instance_name.as_ptr(),
                status,
                category.as_ptr(),
                text.as_ptr(),
            );
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percent_is_escaped() {
        assert_eq!(escape_percent("50 % of %s").to_str().unwrap(), "50 %% of %%s");
    }
}
