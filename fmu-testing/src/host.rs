//! The importer side: callback structs with a logger that records every message (FMI 2.0's
//! variadic logger, FMI 3.0's logMessage), and a process-wide recorder of panics (also
//! those the layer catches).

use std::ffi::CStr;
use std::os::raw::{c_char, c_int, c_void};
use std::sync::{Mutex, OnceLock};

use fmu::ffi::*;

// ---------------------------------------------------------------------------------------
// Panics

static PANICS: Mutex<Vec<String>> = Mutex::new(Vec::new());

/// Installs (once per process) a panic hook that records every panic, including those
/// the layer catches and turns into fmi2Error, then calls the previous hook.
pub fn install_panic_recorder() {
    static ONCE: OnceLock<()> = OnceLock::new();
    ONCE.get_or_init(|| {
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            let thread = std::thread::current().name().unwrap_or("?").to_string();
            let payload = if let Some(s) = info.payload().downcast_ref::<&str>() {
                (*s).to_string()
            } else if let Some(s) = info.payload().downcast_ref::<String>() {
                s.clone()
            } else {
                "non-string payload".to_string()
            };
            let location = info.location().map(|l| format!("{}:{}", l.file(), l.line())).unwrap_or_default();
            PANICS.lock().unwrap_or_else(|p| p.into_inner()).push(format!("[{thread}] {payload} at {location}"));
            previous(info);
        }));
    });
}

/// Number of panics recorded so far (see [`install_panic_recorder`]).
pub fn panic_count() -> usize {
    PANICS.lock().unwrap_or_else(|p| p.into_inner()).len()
}

/// The recorded panics from index `from` on.
pub fn panics_since(from: usize) -> Vec<String> {
    PANICS.lock().unwrap_or_else(|p| p.into_inner()).iter().skip(from).cloned().collect()
}

// ---------------------------------------------------------------------------------------
// The recording logger

/// One message the FMU sent to the logger callback.
#[derive(Clone, Debug, PartialEq)]
pub struct LogRecord {
    /// FMI 2.0: the name the FMU passed; FMI 3.0 passes none, so it is the name of the
    /// instance whose environment the message came with.
    pub instance: String,
    /// The status value as received (0 OK ... 4 Fatal, in either standard).
    pub status: c_int,
    pub category: String,
    /// FMI 2.0's format argument (always "%s"); FMI 3.0 has none: empty.
    pub format: String,
    /// As received (FMI 3.0: with `#` escaped as `##`).
    pub message: String,
}

impl LogRecord {
    pub fn is_error(&self) -> bool {
        self.status >= fmi2Status::fmi2Error as c_int
    }
}

/// A function the recording logger calls after recording a message, while the FMU's call
/// that logged it is still running: how a test makes an importer that calls back into the
/// FMU from its logger (see [`Host::set_hook`]).
pub type LogHook = Box<dyn FnMut(&LogRecord) + Send>;

/// What the logger's environment pointer points at.
struct Recorder {
    messages: Mutex<Vec<LogRecord>>,
    hook: Mutex<Option<LogHook>>,
}

impl Recorder {
    fn record(&self, record: LogRecord) {
        self.messages.lock().unwrap_or_else(|p| p.into_inner()).push(record.clone());
        // The hook is taken out while it runs: a call it makes into the FMU may log again,
        // and that message is only recorded.
        let hook = self.hook.lock().unwrap_or_else(|p| p.into_inner()).take();
        if let Some(mut hook) = hook {
            hook(&record);
            let mut slot = self.hook.lock().unwrap_or_else(|p| p.into_inner());
            if slot.is_none() {
                *slot = Some(hook);
            }
        }
    }
}

/// What an FMI 3.0 instance's environment pointer points at: the recorder and the name
/// the instance was created with.
struct Environment3 {
    recorder: *const Recorder,
    instance: String,
}

/// # Safety
/// `s` must be NULL or a NUL-terminated string.
pub(crate) unsafe fn lossy(s: *const c_char) -> String {
    if s.is_null() {
        "<NULL>".to_string()
    } else {
        // SAFETY: the caller's contract.
        unsafe { CStr::from_ptr(s) }.to_string_lossy().into_owned()
    }
}

// Rust cannot define a C-variadic function on stable. The layer always passes exactly one
// variadic argument, a pointer (the message for its "%s" format). On the calling
// conventions below a variadic pointer argument travels exactly where a sixth fixed
// pointer argument would, so this non-variadic function receives it:
// - x86_64 System V (Linux, macOS): the sixth integer-class argument in %r9; the caller's
//   %al (vector registers used) is ignored by a non-variadic callee;
// - x86_64 Windows: arguments five and on go to the stack slots a fixed argument would use;
// - AArch64 AAPCS64 as Linux and Windows use it: variadic arguments are passed like fixed
//   ones (x5 here). Apple's AArch64 ABI puts them on the stack instead, so it is excluded.
// Elsewhere the harness does not build: a recorder that silently read garbage would make
// every log assertion meaningless. The format is recorded and checked by the tests; it
// must always be "%s".
#[cfg(not(any(
    target_arch = "x86_64",
    all(target_arch = "aarch64", any(target_os = "linux", target_os = "windows"))
)))]
compile_error!("the recording logger needs a calling convention where a variadic pointer argument is passed like a fixed one (x86_64, AArch64 Linux or Windows)");

/// # Safety
/// Called by the FMU as its logger with `env` pointing at a [`Recorder`] (or NULL) and
/// NUL-terminated strings or NULL.
unsafe extern "C" fn record(
    env: fmi2ComponentEnvironment,
    name: fmi2String,
    status: c_int,
    category: fmi2String,
    format: fmi2String,
    message: *const c_char,
) {
    if env.is_null() {
        return;
    }
    // SAFETY: the environment pointer is the `Recorder` of the Host that made the callbacks
    // (it outlives every instance the tests create with them), the strings come from the
    // layer, which always passes valid NUL-terminated strings.
    let record = unsafe {
        LogRecord {
            instance: lossy(name),
            status,
            category: lossy(category),
            format: lossy(format),
            message: lossy(message),
        }
    };
    // SAFETY: see above.
    let recorder = unsafe { &*(env as *const Recorder) };
    recorder.record(record);
}

/// FMI 3.0's logMessage, recording into the environment's recorder.
///
/// # Safety
/// Called by the FMU with `env` pointing at an [`Environment3`] of a live [`Host`] (or
/// NULL) and NUL-terminated strings or NULL.
unsafe extern "C" fn record3(
    env: fmu::fmi3::ffi::fmi3InstanceEnvironment,
    status: fmu::fmi3::ffi::fmi3Status,
    category: *const c_char,
    message: *const c_char,
) {
    if env.is_null() {
        return;
    }
    // SAFETY: the environment is one the host made for the instance, alive as long as the host.
    let env = unsafe { &*(env as *const Environment3) };
    // SAFETY: as above; the strings come from the layer.
    let record = unsafe {
        LogRecord {
            instance: env.instance.clone(),
            status: status as c_int,
            category: lossy(category),
            format: String::new(),
            message: lossy(message),
        }
    };
    // SAFETY: the recorder of the host that made the environment.
    unsafe { &*env.recorder }.record(record);
}

/// The recording logMessage callback of FMI 3.0 instances.
pub fn recording_log_message() -> fmu::fmi3::ffi::fmi3LogMessageCallback {
    Some(record3)
}

/// The recording logger as the variadic callback type the FMU expects.
fn recording_logger() -> fmi2CallbackLogger {
    type Fixed =
        unsafe extern "C" fn(fmi2ComponentEnvironment, fmi2String, c_int, fmi2String, fmi2String, *const c_char);
    type Variadic = unsafe extern "C" fn(fmi2ComponentEnvironment, fmi2String, fmi2Status, fmi2String, fmi2String, ...);
    // SAFETY: sound on the calling conventions admitted above, for callers that pass one
    // pointer as the variadic argument, as the layer does ("%s", message); fmi2Status is a
    // C enum of int size, received as c_int.
    Some(unsafe { std::mem::transmute::<Fixed, Variadic>(record) })
}

/// The importer side: callback structs (with and without a logger) and the recorded log.
pub struct Host {
    recorder: Box<Recorder>,
    functions: Box<fmi2CallbackFunctions>,
    silent: Box<fmi2CallbackFunctions>,
    environments: Mutex<Vec<Box<Environment3>>>,
}

// SAFETY: the callback structs only point at the recorder, whose fields are Mutexes.
unsafe impl Send for Host {}
// SAFETY: as above.
unsafe impl Sync for Host {}

impl Default for Host {
    fn default() -> Self {
        Self::new()
    }
}

impl Host {
    pub fn new() -> Self {
        let recorder = Box::new(Recorder { messages: Mutex::new(Vec::new()), hook: Mutex::new(None) });
        let env = &*recorder as *const Recorder as *mut c_void;
        let callbacks = |logger| {
            Box::new(fmi2CallbackFunctions {
                logger,
                allocateMemory: None,
                freeMemory: None,
                stepFinished: None,
                componentEnvironment: env,
            })
        };
        let functions = callbacks(recording_logger());
        let silent = callbacks(None);
        Host { recorder, functions, silent, environments: Mutex::new(Vec::new()) }
    }

    /// A new instanceEnvironment for an FMI 3.0 instance called `instance`: its messages
    /// are recorded under that name. It lives as long as the host.
    pub fn environment3(&self, instance: &str) -> *mut c_void {
        let env = Box::new(Environment3 { recorder: &*self.recorder, instance: instance.to_string() });
        let p = &*env as *const Environment3 as *mut c_void;
        self.environments.lock().unwrap_or_else(|p| p.into_inner()).push(env);
        p
    }

    /// Callbacks with the recording logger.
    pub fn functions(&self) -> *const fmi2CallbackFunctions {
        &*self.functions
    }

    /// Callbacks without a logger (logger = NULL).
    pub fn functions_without_logger(&self) -> *const fmi2CallbackFunctions {
        &*self.silent
    }

    /// Removes and returns every message recorded so far.
    pub fn take(&self) -> Vec<LogRecord> {
        std::mem::take(&mut *self.recorder.messages.lock().unwrap_or_else(|p| p.into_inner()))
    }

    /// Makes the logger call `hook` after recording each message (None removes it). The
    /// hook runs inside the FMU's call that logged, so it can call back into the FMU.
    pub fn set_hook(&self, hook: Option<LogHook>) {
        *self.recorder.hook.lock().unwrap_or_else(|p| p.into_inner()) = hook;
    }

    /// Takes the messages; true if any contains `needle`.
    pub fn logged(&self, needle: &str) -> bool {
        self.take().iter().any(|r| r.message.contains(needle))
    }
}
