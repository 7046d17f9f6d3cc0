//! Logging through the importer's callback, filtered by the declared categories. The core
//! knows the statuses and categories; each standard's boundary brings its callback as a
//! [`LogSink`] (FMI 2.0: printf-style with the instance name, FMI 3.0: plain text).

use crate::fmi::model::ModelLog;
use std::ffi::{CStr, CString};

/// The status of a message (both standards use the same five).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Status {
    Ok,
    Warning,
    Discard,
    Error,
    Fatal,
}

/// Where an instance's messages go: the importer's callback in one standard's form.
pub trait LogSink: Send {
    /// Passes one message under the category named `category`.
    fn emit(&self, status: Status, category: &CStr, message: &str);
}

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

/// Categories switched on by `loggingOn = true` at instantiation: all but the verbose call
/// trace, which stays off until asked for by name or by "all" (`SetDebugLogging` with
/// `nCategories = 0`).
const ENABLED_WITH_LOGGING_ON: [bool; LOG_CATEGORIES.len()] = [true, true, true, false];

/// With `loggingOn = false` errors still reach the logger (docs/model.md §7, as the FMI reference
/// FMUs and the FMU SDK do): a user whose call failed must be able to read why without knowing
/// about debug logging. Only `SetDebugLogging` switching `logStatusError` off silences them.
const ENABLED_WITH_LOGGING_OFF: [bool; LOG_CATEGORIES.len()] = [true, false, false, false];

/// The importer's logger and what is switched on. An instance without a callback (a NULL
/// logger, accepted as by the FMI reference FMUs) works but reports nothing.
pub struct Logger {
    sink: Option<Box<dyn LogSink>>,
    enabled: [bool; LOG_CATEGORIES.len()],
    category_names: [CString; LOG_CATEGORIES.len()],
}

impl Logger {
    /// A logger passing messages to `sink` (None: nowhere); `logging_on` as given to the
    /// instantiate function.
    pub fn new(sink: Option<Box<dyn LogSink>>, logging_on: bool) -> Self {
        Self {
            sink,
            enabled: if logging_on {
                ENABLED_WITH_LOGGING_ON
            } else {
                ENABLED_WITH_LOGGING_OFF
            },
            category_names: LOG_CATEGORIES.map(|(name, _)| CString::new(name).unwrap_or_default()),
        }
    }

    /// `SetDebugLogging`: with no categories, every category follows `on` (so
    /// `SetDebugLogging(instance, false, 0, NULL)` is the explicit way to silence errors too);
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

    pub fn log(&self, status: Status, category: Category, message: &str) {
        if !self.is_enabled(category) {
            return;
        }
        if let Some(sink) = &self.sink {
            sink.emit(status, &self.category_names[category as usize], message);
        }
    }

    pub fn error(&self, message: &str) {
        self.log(Status::Error, Category::Error, message);
    }

    pub fn warning(&self, message: &str) {
        self.log(Status::Warning, Category::Warning, message);
    }

    pub fn event(&self, message: &str) {
        self.log(Status::Ok, Category::Events, message);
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
    fn set_debug_logging_rejects_unknown_categories_without_change() {
        let mut l = Logger::new(None, true);
        assert!(l.set_debug_logging(true, &["nope".into()]).is_err());
        assert!(!l.is_enabled(Category::Calls));
        l.set_debug_logging(true, &["logCalls".into()]).unwrap();
        assert!(l.is_enabled(Category::Calls));
        l.set_debug_logging(false, &[]).unwrap();
        assert!(!l.is_enabled(Category::Error));
    }

    #[test]
    fn logging_off_at_instantiation_keeps_errors_and_enables_what_is_named_later() {
        let mut l = Logger::new(None, false);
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
