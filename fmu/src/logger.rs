//! Logging through the importer's callback, in either standard's form: FMI 2.0's logger is
//! variadic and its messages always go out as `("%s", message)`, so a `%` in a message can
//! never be read as a format directive by the C side; FMI 3.0's takes the message itself,
//! in which `#` is escaped as `##` (a `#vr#` would name a variable, section 2.3.1).

use std::cell::Cell;
use std::ffi::CString;

use model_description::LOG_CATEGORIES;

use crate::ffi::{fmi2CallbackLogger, fmi2ComponentEnvironment, fmi2Status};
use crate::fmi3::ffi::{fmi3InstanceEnvironment, fmi3LogMessageCallback, fmi3Status};
use crate::standard::Status;

const PERCENT_S: &[u8] = b"%s\0";

/// One bit per entry of [`LOG_CATEGORIES`].
fn category_bit(name: &str) -> Option<u32> {
    LOG_CATEGORIES.iter().position(|(n, _)| *n == name).map(|i| 1 << i)
}

/// The importer's callback, of the standard the instance was created through.
enum Callback {
    Fmi2 { logger: fmi2CallbackLogger, environment: fmi2ComponentEnvironment },
    Fmi3 { log_message: fmi3LogMessageCallback, environment: fmi3InstanceEnvironment },
}

/// The importer's logger callback with the instance's debug-logging settings. The
/// settings are `Cell`s: the logger is shared by a running call and a call that arrives
/// from inside one of its callbacks (which the layer refuses, with a message through it).
pub struct Logger {
    callback: Callback,
    instance_name: CString,
    /// One bit per entry of [`LOG_CATEGORIES`]: the categories debug logging is on for.
    enabled_categories: Cell<u32>,
}

// SAFETY: the environment pointer belongs to the importer; we only hand it back to its own
// callback, from whichever thread the importer calls us on.
unsafe impl Send for Logger {}

fn sanitize(text: &str) -> CString {
    CString::new(text.replace('\0', "\\0")).expect("interior NULs were replaced")
}

impl Logger {
    fn new(callback: Callback, instance_name: &str, debug_logging: bool) -> Self {
        Logger {
            callback,
            instance_name: sanitize(instance_name),
            enabled_categories: Cell::new(if debug_logging { u32::MAX } else { 0 }),
        }
    }

    /// FMI 2.0's logger (fmi2CallbackFunctions.logger, componentEnvironment).
    pub fn fmi2(
        logger: fmi2CallbackLogger,
        environment: fmi2ComponentEnvironment,
        instance_name: &str,
        debug_logging: bool,
    ) -> Self {
        Self::new(Callback::Fmi2 { logger, environment }, instance_name, debug_logging)
    }

    /// FMI 3.0's logMessage and instanceEnvironment. FMI 3.0 passes no instance name to
    /// the callback (the environment identifies the instance).
    pub fn fmi3(
        log_message: fmi3LogMessageCallback,
        environment: fmi3InstanceEnvironment,
        instance_name: &str,
        debug_logging: bool,
    ) -> Self {
        Self::new(Callback::Fmi3 { log_message, environment }, instance_name, debug_logging)
    }

    fn has_callback(&self) -> bool {
        match self.callback {
            Callback::Fmi2 { logger, .. } => logger.is_some(),
            Callback::Fmi3 { log_message, .. } => log_message.is_some(),
        }
    }

    pub fn instance_name(&self) -> &str {
        self.instance_name.to_str().unwrap_or("?")
    }

    /// `fmi2SetDebugLogging`, `fmi3SetDebugLogging`: turns debug logging on or off for the
    /// categories given, the others keeping their setting; an empty list means all
    /// categories (FMI 2.0 section 2.1.5, FMI 3.0 section 2.3.1). Unknown names are
    /// returned so the caller can report them.
    pub fn set_debug_logging(&self, on: bool, categories: &[String]) -> Result<(), String> {
        let mut mask = 0;
        for c in categories {
            mask |= category_bit(c).ok_or_else(|| {
                let known: Vec<_> = LOG_CATEGORIES.iter().map(|(n, _)| *n).collect();
                format!("unknown log category \"{c}\" (declared: {})", known.join(", "))
            })?;
        }
        if categories.is_empty() {
            mask = u32::MAX;
        }
        let enabled = self.enabled_categories.get();
        self.enabled_categories.set(if on { enabled | mask } else { enabled & !mask });
        Ok(())
    }

    /// FMI 2.0: errors and fatal errors always reach the importer, since a master that
    /// left debug logging off still needs to learn why a call failed; everything else only
    /// when debug logging is on and its category (or `logAll`) is enabled. FMI 3.0 forbids
    /// any call of logMessage while logging is off (loggingOn = false, section 2.3.1), and
    /// for categories not enabled: there errors follow the same rule as the rest.
    fn passes(&self, status: Status, category: &str) -> bool {
        if status >= Status::Error && matches!(self.callback, Callback::Fmi2 { .. }) {
            return true;
        }
        let all = category_bit("logAll").unwrap_or(0);
        category_bit(category).is_some_and(|bit| self.enabled_categories.get() & (bit | all) != 0)
    }

    pub fn log(&self, status: Status, category: &str, message: &str) {
        if self.has_callback() && self.passes(status, category) {
            self.send(status, category, message);
        }
    }

    /// As [`Logger::log`], formatting the message only if it goes out: a model that logs
    /// from `fmi2DoStep` then costs nothing (and allocates nothing) while logging is off.
    pub fn log_args(&self, status: Status, category: &str, message: std::fmt::Arguments<'_>) {
        if self.has_callback() && self.passes(status, category) {
            self.send(status, category, &message.to_string());
        }
    }

    fn send(&self, status: Status, category: &str, message: &str) {
        let category = sanitize(category);
        match self.callback {
            Callback::Fmi2 { logger: Some(logger), environment } => {
                let message = sanitize(message);
                // SAFETY: the importer gave us this callback for exactly this use; every
                // string is NUL-terminated and lives until the call returns.
                unsafe {
                    logger(
                        environment,
                        self.instance_name.as_ptr(),
                        fmi2Status::from(status),
                        category.as_ptr(),
                        PERCENT_S.as_ptr().cast(),
                        message.as_ptr(),
                    );
                }
            }
            Callback::Fmi3 { log_message: Some(log_message), environment } => {
                let message = sanitize(&message.replace('#', "##"));
                // SAFETY: as above.
                unsafe { log_message(environment, fmi3Status::from(status), category.as_ptr(), message.as_ptr()) };
            }
            _ => {}
        }
    }

    pub fn error(&self, message: &str) {
        self.log(Status::Error, "logStatusError", message);
    }

    pub fn warning(&self, message: &str) {
        self.log(Status::Warning, "logStatusWarning", message);
    }

    pub fn event(&self, message: &str) {
        self.log(Status::Ok, "logEvents", message);
    }
}

/// What a model may say while it runs; it never sees the FMI types.
pub struct Log<'a> {
    logger: &'a Logger,
    /// A warning reached the importer's logger during this call: the function then
    /// returns a warning status (FMI 2.0 section 2.1.3: "things are not quite right, but
    /// the computation can continue; the logger was called"; FMI 3.0 section 2.2.4).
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
        if self.logger.has_callback() && self.logger.passes(Status::Warning, "logStatusWarning") {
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
        self.logger.log_args(Status::Ok, "logEvents", message);
    }
    /// As [`Log::warning`], formatted only if it reaches the importer.
    pub fn warning_args(&self, message: std::fmt::Arguments<'_>) {
        self.note_warning();
        self.logger.log_args(Status::Warning, "logStatusWarning", message);
    }
}
