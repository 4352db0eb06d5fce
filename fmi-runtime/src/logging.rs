//! Logging through the master's printf-style logger callback, by category, honouring
//! fmi2SetDebugLogging.
//!
//! Rules: messages of status fmi2Discard, fmi2Error and fmi2Fatal are always passed on, whatever the debug
//! logging settings; every other message only when its category is enabled. The text always
//! travels as the single argument of the format `"%s"`, so a `%` in it is never interpreted.

use crate::c_types::*;
use std::ffi::CString;

/// Log categories the runtime itself writes to. Every one of them is declared in the model
/// description (`LogCategories`), see [`categories`].
pub const LOG_CALLS: &str = "logCalls";
pub const LOG_EVENTS: &str = "logEvents";
pub const LOG_STATUS_WARNING: &str = "logStatusWarning";
pub const LOG_STATUS_DISCARD: &str = "logStatusDiscard";
pub const LOG_STATUS_ERROR: &str = "logStatusError";
pub const LOG_STATUS_FATAL: &str = "logStatusFatal";
/// The reserved FMI category that stands for every category.
pub const LOG_ALL: &str = "logAll";

/// The categories an FMU declares (name, description): the list the model description
/// generator writes, and the only names fmi2SetDebugLogging accepts.
pub fn categories() -> &'static [(&'static str, &'static str)] {
    crate::describe::LOG_CATEGORIES
}

/// The category under which a message of this status is logged.
#[allow(non_upper_case_globals)]
pub fn category_of(status: fmi2Status) -> &'static str {
    match status {
        fmi2Warning => LOG_STATUS_WARNING,
        fmi2Discard => LOG_STATUS_DISCARD,
        fmi2Error => LOG_STATUS_ERROR,
        fmi2Fatal => LOG_STATUS_FATAL,
        _ => LOG_EVENTS,
    }
}

/// Converts text to a C string, showing an interior NUL as `\0` instead of cutting the text.
pub(crate) fn c_string(s: &str) -> CString {
    match CString::new(s) {
        Ok(c) => c,
        Err(_) => CString::new(s.replace('\0', "\\0")).unwrap_or_default(),
    }
}

/// The copied callbacks, the instance name and which categories are on.
pub struct Logger {
    callbacks: fmi2CallbackFunctions,
    instance_name: CString,
    /// Parallel to [`categories`].
    enabled: Vec<bool>,
    /// Whether [`LOG_CALLS`] is on: kept with `enabled`, read on every call (no name search).
    calls: bool,
}

impl Logger {
    pub fn new(callbacks: fmi2CallbackFunctions, instance_name: &str, logging_on: bool) -> Self {
        let mut logger = Self {
            callbacks,
            instance_name: c_string(instance_name),
            enabled: vec![logging_on; categories().len()],
            calls: false,
        };
        logger.calls = logger.search_enabled(LOG_CALLS);
        logger
    }

    pub fn callbacks(&self) -> &fmi2CallbackFunctions {
        &self.callbacks
    }

    /// fmi2SetDebugLogging: `names` empty → every category on or off; otherwise the named ones.
    /// An unknown name is refused and nothing changes.
    pub fn set_debug_logging(&mut self, on: bool, names: &[&str]) -> Result<(), String> {
        let cats = categories();
        if names.is_empty() {
            self.enabled.iter_mut().for_each(|e| *e = on);
            self.calls = self.search_enabled(LOG_CALLS);
            return Ok(());
        }
        let mut idx = Vec::with_capacity(names.len());
        for name in names {
            if *name == LOG_ALL {
                idx.extend(0..cats.len());
                continue;
            }
            match cats.iter().position(|(c, _)| c == name) {
                Some(i) => idx.push(i),
                None => {
                    let known: Vec<&str> = cats.iter().map(|(c, _)| *c).collect();
                    return Err(format!(
                        "unknown log category {name:?} (declared: {})",
                        known.join(", ")
                    ));
                }
            }
        }
        for i in idx {
            self.enabled[i] = on;
        }
        self.calls = self.search_enabled(LOG_CALLS);
        Ok(())
    }

    pub fn is_enabled(&self, category: &str) -> bool {
        self.search_enabled(category)
    }

    /// Whether logCalls is on (the check every FMI call makes): one load.
    #[inline]
    pub fn calls_enabled(&self) -> bool {
        self.calls
    }

    fn search_enabled(&self, category: &str) -> bool {
        categories()
            .iter()
            .position(|(c, _)| *c == category)
            .is_some_and(|i| self.enabled[i])
    }

    /// Whether a message of this status and category reaches the master.
    pub fn passes(&self, status: fmi2Status, category: &str) -> bool {
        // A discarded step is reported like an error: the master has to act on it.
        status == fmi2Discard
            || status == fmi2Error
            || status == fmi2Fatal
            || self.is_enabled(category)
    }

    pub fn log(&self, status: fmi2Status, category: &str, message: &str) {
        if self.passes(status, category) {
            self.emit(status, category, message);
        }
    }

    /// Calls the logger unconditionally.
    pub fn emit(&self, status: fmi2Status, category: &str, message: &str) {
        let Some(logger) = self.callbacks.logger else {
            return;
        };
        let category = c_string(category);
        let message = c_string(message);
        // SAFETY: `logger` is the master's fmi2CallbackLogger, checked non-NULL at
        // instantiation; every string argument is a live NUL-terminated C string for the
        // duration of the call, and the format "%s" consumes exactly the one `char*` argument
        // passed after it.
        unsafe {
            logger(
                self.callbacks.componentEnvironment,
                self.instance_name.as_ptr(),
                status,
                category.as_ptr(),
                c"%s".as_ptr(),
                message.as_ptr(),
            );
        }
    }
}
