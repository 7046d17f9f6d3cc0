//! Logging through the importer's callback, filtered by the declared categories.

use super::types::{fmi2CallbackLogger, fmi2ComponentEnvironment, fmi2Status};
use crate::fmi3::types::{fmi3LogMessageCallback, fmi3Status};
use crate::models::ModelLog;
use std::ffi::CString;

/// The log categories every FMU declares (`LogCategories` in the model description); messages
/// are filtered by them.
pub const LOG_CATEGORIES: [(&str, &str); 4] = [
    (
        "logStatusError",
        "Errors: calls the FMU refused, and why (logged whatever loggingOn says)",
    ),
    (
        "logStatusWarning",
        "Warnings: saturations, clamped references, solver trouble",
    ),
    (
        "logEvents",
        "Events: initialisation, floors becoming active, parameter changes",
    ),
    ("logCalls", "Every FMI function call (verbose)"),
];

/// Index into [`LOG_CATEGORIES`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Category {
    Error = 0,
    Warning = 1,
    Events = 2,
    Calls = 3,
}

/// Categories switched on by `loggingOn = fmi2True` at instantiation: all but the verbose call
/// trace, which stays off until asked for by name or by "all" (`fmi2SetDebugLogging` with
/// `nCategories = 0`).
const ENABLED_WITH_LOGGING_ON: [bool; LOG_CATEGORIES.len()] = [true, true, true, false];

/// With `loggingOn = fmi2False` errors still reach the logger (SPEC §7, as the FMI reference
/// FMUs and the FMU SDK do): a user whose call failed must be able to read why without knowing
/// about debug logging. Only `fmi2SetDebugLogging` switching `logStatusError` off silences them.
const ENABLED_WITH_LOGGING_OFF: [bool; LOG_CATEGORIES.len()] = [true, false, false, false];

/// The importer's callback: FMI 2's printf-style logger with the instance name, or FMI 3's
/// plain-message logger.
#[derive(Clone, Copy)]
pub enum Callback {
    Fmi2(fmi2CallbackLogger),
    Fmi3(fmi3LogMessageCallback),
}

/// The importer's logger and what is switched on. A NULL logger callback is accepted (as by the
/// FMI reference FMUs): such an instance works but reports nothing.
pub struct Logger {
    callback: Callback,
    environment: fmi2ComponentEnvironment,
    instance_name: CString,
    enabled: [bool; LOG_CATEGORIES.len()],
    category_names: [CString; LOG_CATEGORIES.len()],
}

// The environment pointer is the importer's; we only hand it back to its own callback.
unsafe impl Send for Logger {}

/// `%` is doubled because importers pass the message to printf as the format string.
pub fn escape_percent(message: &str) -> CString {
    let escaped = message.replace('%', "%%").replace('\0', " ");
    CString::new(escaped).unwrap_or_default()
}

impl Logger {
    pub fn new(
        callback: fmi2CallbackLogger,
        environment: fmi2ComponentEnvironment,
        instance_name: &str,
        logging_on: bool,
    ) -> Self {
        Self::with_callback(Callback::Fmi2(callback), environment, instance_name, logging_on)
    }

    /// A logger for an FMI 3 instance (`fmi3LogMessageCallback`, the instance environment).
    pub fn fmi3(
        callback: fmi3LogMessageCallback,
        environment: fmi2ComponentEnvironment,
        instance_name: &str,
        logging_on: bool,
    ) -> Self {
        Self::with_callback(Callback::Fmi3(callback), environment, instance_name, logging_on)
    }

    fn with_callback(
        callback: Callback,
        environment: fmi2ComponentEnvironment,
        instance_name: &str,
        logging_on: bool,
    ) -> Self {
        Self {
            callback,
            environment,
            instance_name: CString::new(instance_name.replace('\0', " ")).unwrap_or_default(),
            enabled: if logging_on {
                ENABLED_WITH_LOGGING_ON
            } else {
                ENABLED_WITH_LOGGING_OFF
            },
            category_names: LOG_CATEGORIES.map(|(name, _)| CString::new(name).unwrap_or_default()),
        }
    }

    /// `fmi2SetDebugLogging`: with no categories, every category follows `on` (so
    /// `fmi2SetDebugLogging(c, fmi2False, 0, NULL)` is the explicit way to silence errors too);
    /// otherwise only the named ones (the others keep their setting). An unknown name is an
    /// error and changes nothing.
    pub fn set_debug_logging(&mut self, on: bool, categories: &[String]) -> Result<(), String> {
        let mut enabled = self.enabled;
        if categories.is_empty() {
            enabled = [on; LOG_CATEGORIES.len()];
        } else {
            for name in categories {
                let k = LOG_CATEGORIES
                    .iter()
                    .position(|(n, _)| n == name)
                    .ok_or_else(|| format!("unknown log category \"{name}\" (declared: {})", category_list()))?;
                enabled[k] = on;
            }
        }
        self.enabled = enabled;
        Ok(())
    }

    pub fn is_enabled(&self, category: Category) -> bool {
        self.enabled[category as usize]
    }

    pub fn log(&self, status: fmi2Status, category: Category, message: &str) {
        if !self.is_enabled(category) {
            return;
        }
        let category_name = self.category_names[category as usize].as_ptr();
        match self.callback {
            Callback::Fmi2(Some(callback)) => {
                let text = escape_percent(message);
                // SAFETY: the callback and environment were given by the importer for this
                // purpose; every string passed is a valid NUL-terminated C string that outlives
                // the call.
                unsafe {
                    callback(
                        self.environment,
                        self.instance_name.as_ptr(),
                        status,
                        category_name,
                        text.as_ptr(),
                    );
                }
            }
            Callback::Fmi3(Some(callback)) => {
                // FMI 3 passes the message as text, not as a format: nothing to escape.
                let text = CString::new(message.replace('\0', " ")).unwrap_or_default();
                // The status codes 0..4 are the same in both standards.
                let status = match status {
                    fmi2Status::fmi2OK => fmi3Status::fmi3OK,
                    fmi2Status::fmi2Warning => fmi3Status::fmi3Warning,
                    fmi2Status::fmi2Discard => fmi3Status::fmi3Discard,
                    fmi2Status::fmi2Error | fmi2Status::fmi2Pending => fmi3Status::fmi3Error,
                    fmi2Status::fmi2Fatal => fmi3Status::fmi3Fatal,
                };
                // SAFETY: as above.
                unsafe { callback(self.environment, status, category_name, text.as_ptr()) }
            }
            Callback::Fmi2(None) | Callback::Fmi3(None) => {}
        }
    }

    pub fn error(&self, message: &str) {
        self.log(fmi2Status::fmi2Error, Category::Error, message);
    }

    pub fn warning(&self, message: &str) {
        self.log(fmi2Status::fmi2Warning, Category::Warning, message);
    }

    pub fn event(&self, message: &str) {
        self.log(fmi2Status::fmi2OK, Category::Events, message);
    }
}

fn category_list() -> String {
    LOG_CATEGORIES.iter().map(|(n, _)| *n).collect::<Vec<_>>().join(", ")
}

/// Adapts the logger for the models, which only know [`ModelLog`].
pub struct ModelLogAdapter<'a>(pub &'a Logger);

impl ModelLog for ModelLogAdapter<'_> {
    fn warning(&mut self, message: &str) {
        self.0.warning(message);
    }
    fn event(&mut self, message: &str) {
        self.0.event(message);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percent_is_escaped() {
        assert_eq!(escape_percent("50 % of %s").to_str().unwrap(), "50 %% of %%s");
    }

    #[test]
    fn set_debug_logging_rejects_unknown_categories_without_change() {
        let mut l = Logger::new(None, std::ptr::null_mut(), "x", true);
        assert!(l.set_debug_logging(true, &["nope".into()]).is_err());
        assert!(!l.is_enabled(Category::Calls));
        l.set_debug_logging(true, &["logCalls".into()]).unwrap();
        assert!(l.is_enabled(Category::Calls));
        l.set_debug_logging(false, &[]).unwrap();
        assert!(!l.is_enabled(Category::Error));
    }

    #[test]
    fn logging_off_at_instantiation_keeps_errors_and_enables_what_is_named_later() {
        let mut l = Logger::new(None, std::ptr::null_mut(), "x", false);
        assert!(l.is_enabled(Category::Error));
        assert!(!l.is_enabled(Category::Warning) && !l.is_enabled(Category::Events) && !l.is_enabled(Category::Calls));
        l.set_debug_logging(true, &["logEvents".into()]).unwrap();
        assert!(l.is_enabled(Category::Events));
        assert!(!l.is_enabled(Category::Warning) && !l.is_enabled(Category::Calls));
        // Only switching logStatusError off silences errors.
        l.set_debug_logging(false, &["logStatusError".into()]).unwrap();
        assert!(!l.is_enabled(Category::Error) && l.is_enabled(Category::Events));
    }
}
