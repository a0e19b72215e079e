//! Logging through the importer's callback. Messages always go out as `("%s", message)`
//! so a `%` in a message can never be read as a format directive by the C side.

use std::cell::Cell;
use std::ffi::CString;

use model_description::LOG_CATEGORIES;

use crate::ffi::{fmi2CallbackLogger, fmi2ComponentEnvironment, fmi2Status};

const PERCENT_S: &[u8] = b"%s\0";

/// One bit per entry of [`LOG_CATEGORIES`].
fn category_bit(name: &str) -> Option<u32> {
    LOG_CATEGORIES.iter().position(|(n, _)| *n == name).map(|i| 1 << i)
}

/// The importer's logger callback with the instance's debug-logging settings. The
/// settings are `Cell`s: the logger is shared by a running call and a call that arrives
/// from inside one of its callbacks (which the layer refuses, with a message through it).
pub struct Logger {
    callback: fmi2CallbackLogger,
    environment: fmi2ComponentEnvironment,
    instance_name: CString,
    debug_logging: Cell<bool>,
    enabled_categories: Cell<u32>,
}

// SAFETY: the environment pointer belongs to the importer; we only hand it back to its own
// callback, from whichever thread the importer calls us on.
unsafe impl Send for Logger {}

fn sanitize(text: &str) -> CString {
    CString::new(text.replace('\0', "\\0")).expect("interior NULs were replaced")
}

impl Logger {
    pub fn new(
        callback: fmi2CallbackLogger,
        environment: fmi2ComponentEnvironment,
        instance_name: &str,
        debug_logging: bool,
    ) -> Self {
        Logger {
            callback,
            environment,
            instance_name: sanitize(instance_name),
            debug_logging: Cell::new(debug_logging),
            enabled_categories: Cell::new(u32::MAX),
        }
    }

    pub fn instance_name(&self) -> &str {
        self.instance_name.to_str().unwrap_or("?")
    }

    /// `fmi2SetDebugLogging`: an empty category list means all categories (FMI 2.0
    /// section 2.1.5). Unknown names are returned so the caller can report them.
    pub fn set_debug_logging(&self, on: bool, categories: &[String]) -> Result<(), String> {
        let mut mask = 0;
        for c in categories {
            mask |= category_bit(c).ok_or_else(|| {
                let known: Vec<_> = LOG_CATEGORIES.iter().map(|(n, _)| *n).collect();
                format!("unknown log category \"{c}\" (declared: {})", known.join(", "))
            })?;
        }
        self.debug_logging.set(on);
        if categories.is_empty() {
            self.enabled_categories.set(u32::MAX);
        } else if on {
            self.enabled_categories.set(mask);
        } else {
            self.enabled_categories.set(self.enabled_categories.get() & !mask);
        }
        Ok(())
    }

    /// Errors and fatal errors always reach the importer: a master that left debug
    /// logging off still needs to learn why a call failed. Everything else only when
    /// debug logging is on and its category (or `logAll`) is enabled.
    fn passes(&self, status: fmi2Status, category: &str) -> bool {
        if status >= fmi2Status::fmi2Error {
            return true;
        }
        let all = category_bit("logAll").unwrap_or(0);
        self.debug_logging.get()
            && category_bit(category).is_some_and(|bit| self.enabled_categories.get() & (bit | all) != 0)
    }

    pub fn log(&self, status: fmi2Status, category: &str, message: &str) {
        if self.callback.is_some() && self.passes(status, category) {
            self.send(status, category, message);
        }
    }

    /// As [`Logger::log`], formatting the message only if it goes out: a model that logs
    /// from `fmi2DoStep` then costs nothing (and allocates nothing) while logging is off.
    pub fn log_args(&self, status: fmi2Status, category: &str, message: std::fmt::Arguments<'_>) {
        if self.callback.is_some() && self.passes(status, category) {
            self.send(status, category, &message.to_string());
        }
    }

    fn send(&self, status: fmi2Status, category: &str, message: &str) {
        let Some(callback) = self.callback else { return };
        let category = sanitize(category);
        let message = sanitize(message);
        // SAFETY: the importer gave us this callback for exactly this use; every string
        // is NUL-terminated and lives until the call returns.
        unsafe {
            callback(
                self.environment,
                self.instance_name.as_ptr(),
                status,
                category.as_ptr(),
                PERCENT_S.as_ptr().cast(),
                message.as_ptr(),
            );
        }
    }

    pub fn error(&self, message: &str) {
        self.log(fmi2Status::fmi2Error, "logStatusError", message);
    }

    pub fn warning(&self, message: &str) {
        self.log(fmi2Status::fmi2Warning, "logStatusWarning", message);
    }

    pub fn event(&self, message: &str) {
        self.log(fmi2Status::fmi2OK, "logEvents", message);
    }
}

/// What a model may say while it runs; it never sees the FMI types.
pub struct Log<'a> {
    logger: &'a Logger,
    /// A warning reached the importer's logger during this call: the function then
    /// returns fmi2Warning (FMI 2.0 section 2.1.3: "things are not quite right, but the
    /// computation can continue; the logger was called").
    warned: std::cell::Cell<bool>,
}

impl<'a> Log<'a> {
    pub(crate) fn new(logger: &'a Logger) -> Self {
        Log { logger, warned: std::cell::Cell::new(false) }
    }
    /// Whether a warning of this call went out to the importer.
    pub(crate) fn warned(&self) -> bool {
        self.warned.get()
    }
    fn note_warning(&self) {
        if self.logger.callback.is_some() && self.logger.passes(fmi2Status::fmi2Warning, "logStatusWarning") {
            self.warned.set(true);
        }
    }
    pub fn event(&self, message: &str) {
        self.logger.event(message);
    }
    pub fn warning(&self, message: &str) {
        self.note_warning();
        self.logger.warning(message);
    }
    /// As [`Log::event`], but the message is formatted only if it reaches the importer
    /// (debug logging on, `logEvents` enabled): `log.event_args(format_args!(...))`
    /// allocates nothing while logging is off, so it is fit for `do_step`.
    pub fn event_args(&self, message: std::fmt::Arguments<'_>) {
        self.logger.log_args(fmi2Status::fmi2OK, "logEvents", message);
    }
    /// As [`Log::warning`], formatted only if it reaches the importer.
    pub fn warning_args(&self, message: std::fmt::Arguments<'_>) {
        self.note_warning();
        self.logger.log_args(fmi2Status::fmi2Warning, "logStatusWarning", message);
    }
}
