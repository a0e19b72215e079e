//! A host for driving an FMU built with this crate through its C entry points, shared by
//! the layer's own tests and the integration tests of every FMU crate (feature `testing`).
//!
//! * [`Exports`]: the FMU's `fmi2*` functions as plain function pointers, built with
//!   [`crate::testing_exports!`] from the symbols [`crate::export_fmu!`] defines, so one
//!   harness drives any FMU of this project linked into the test binary.
//! * [`Host`]: the importer side: callback functions with a logger that records every
//!   message (instance, status, category, format, text).
//! * [`Harness`] and [`Instance`]: call helpers (typed get/set, init, step, FMU state,
//!   serialize) and [`Script`] runs that return a bitwise [`Trace`].
//! * [`install_panic_recorder`]: counts every panic in the process, also those the layer
//!   catches, so a test can assert that no call ever took the panic path.
//! * [`random`]: random call sequences (proptest) and their checker.
//! * [`standard_table`]: the FMI 2.0 Co-Simulation state table transcribed from the
//!   standard, independently of [`crate::state_machine`].

pub mod alloc;
pub mod random;

use std::ffi::{CStr, CString};
use std::os::raw::{c_char, c_int, c_void};
use std::ptr;
use std::sync::{Mutex, OnceLock};

use model_description::{ModelInfo, Value, ValueType};

use crate::ffi::*;
use crate::{Description, Function, State};

/// Every exported function of one FMU, plus its description and a state probe.
#[allow(clippy::type_complexity)]
#[derive(Clone, Copy)]
pub struct Exports {
    pub description: &'static Description,
    pub state_of: unsafe fn(fmi2Component) -> Option<State>,
    pub get_types_platform: unsafe extern "C" fn() -> *const c_char,
    pub get_version: unsafe extern "C" fn() -> *const c_char,
    pub set_debug_logging: unsafe extern "C" fn(fmi2Component, fmi2Boolean, usize, *const fmi2String) -> fmi2Status,
    pub instantiate: unsafe extern "C" fn(
        fmi2String,
        c_int,
        fmi2String,
        fmi2String,
        *const fmi2CallbackFunctions,
        fmi2Boolean,
        fmi2Boolean,
    ) -> fmi2Component,
    pub free_instance: unsafe extern "C" fn(fmi2Component),
    pub setup_experiment:
        unsafe extern "C" fn(fmi2Component, fmi2Boolean, fmi2Real, fmi2Real, fmi2Boolean, fmi2Real) -> fmi2Status,
    pub enter_initialization_mode: unsafe extern "C" fn(fmi2Component) -> fmi2Status,
    pub exit_initialization_mode: unsafe extern "C" fn(fmi2Component) -> fmi2Status,
    pub terminate: unsafe extern "C" fn(fmi2Component) -> fmi2Status,
    pub reset: unsafe extern "C" fn(fmi2Component) -> fmi2Status,
    pub get_real: unsafe extern "C" fn(fmi2Component, *const fmi2ValueReference, usize, *mut fmi2Real) -> fmi2Status,
    pub get_integer:
        unsafe extern "C" fn(fmi2Component, *const fmi2ValueReference, usize, *mut fmi2Integer) -> fmi2Status,
    pub get_boolean:
        unsafe extern "C" fn(fmi2Component, *const fmi2ValueReference, usize, *mut fmi2Boolean) -> fmi2Status,
    pub get_string:
        unsafe extern "C" fn(fmi2Component, *const fmi2ValueReference, usize, *mut fmi2String) -> fmi2Status,
    pub set_real: unsafe extern "C" fn(fmi2Component, *const fmi2ValueReference, usize, *const fmi2Real) -> fmi2Status,
    pub set_integer:
        unsafe extern "C" fn(fmi2Component, *const fmi2ValueReference, usize, *const fmi2Integer) -> fmi2Status,
    pub set_boolean:
        unsafe extern "C" fn(fmi2Component, *const fmi2ValueReference, usize, *const fmi2Boolean) -> fmi2Status,
    pub set_string:
        unsafe extern "C" fn(fmi2Component, *const fmi2ValueReference, usize, *const fmi2String) -> fmi2Status,
    pub get_fmu_state: unsafe extern "C" fn(fmi2Component, *mut fmi2FMUstate) -> fmi2Status,
    pub set_fmu_state: unsafe extern "C" fn(fmi2Component, fmi2FMUstate) -> fmi2Status,
    pub free_fmu_state: unsafe extern "C" fn(fmi2Component, *mut fmi2FMUstate) -> fmi2Status,
    pub serialized_fmu_state_size: unsafe extern "C" fn(fmi2Component, fmi2FMUstate, *mut usize) -> fmi2Status,
    pub serialize_fmu_state: unsafe extern "C" fn(fmi2Component, fmi2FMUstate, *mut fmi2Byte, usize) -> fmi2Status,
    pub deserialize_fmu_state:
        unsafe extern "C" fn(fmi2Component, *const fmi2Byte, usize, *mut fmi2FMUstate) -> fmi2Status,
    pub get_directional_derivative: unsafe extern "C" fn(
        fmi2Component,
        *const fmi2ValueReference,
        usize,
        *const fmi2ValueReference,
        usize,
        *const fmi2Real,
        *mut fmi2Real,
    ) -> fmi2Status,
    pub set_real_input_derivatives: unsafe extern "C" fn(
        fmi2Component,
        *const fmi2ValueReference,
        usize,
        *const fmi2Integer,
        *const fmi2Real,
    ) -> fmi2Status,
    pub get_real_output_derivatives: unsafe extern "C" fn(
        fmi2Component,
        *const fmi2ValueReference,
        usize,
        *const fmi2Integer,
        *mut fmi2Real,
    ) -> fmi2Status,
    pub do_step: unsafe extern "C" fn(fmi2Component, fmi2Real, fmi2Real, fmi2Boolean) -> fmi2Status,
    pub cancel_step: unsafe extern "C" fn(fmi2Component) -> fmi2Status,
    pub get_status: unsafe extern "C" fn(fmi2Component, c_int, *mut c_int) -> fmi2Status,
    pub get_real_status: unsafe extern "C" fn(fmi2Component, c_int, *mut fmi2Real) -> fmi2Status,
    pub get_integer_status: unsafe extern "C" fn(fmi2Component, c_int, *mut fmi2Integer) -> fmi2Status,
    pub get_boolean_status: unsafe extern "C" fn(fmi2Component, c_int, *mut fmi2Boolean) -> fmi2Status,
    pub get_string_status: unsafe extern "C" fn(fmi2Component, c_int, *mut fmi2String) -> fmi2Status,
}

/// Builds [`Exports`] from the symbols of [`crate::export_fmu!`]: with no argument from
/// the names in scope (`fmi2Instantiate`, ..., `fmu_description`, `fmu_state_of`), or
/// from a module path such as `testing_exports!(plant_fmu)`.
#[macro_export]
macro_rules! testing_exports {
    () => {
        $crate::testing::Exports {
            description: fmu_description(),
            state_of: fmu_state_of,
            get_types_platform: fmi2GetTypesPlatform,
            get_version: fmi2GetVersion,
            set_debug_logging: fmi2SetDebugLogging,
            instantiate: fmi2Instantiate,
            free_instance: fmi2FreeInstance,
            setup_experiment: fmi2SetupExperiment,
            enter_initialization_mode: fmi2EnterInitializationMode,
            exit_initialization_mode: fmi2ExitInitializationMode,
            terminate: fmi2Terminate,
            reset: fmi2Reset,
            get_real: fmi2GetReal,
            get_integer: fmi2GetInteger,
            get_boolean: fmi2GetBoolean,
            get_string: fmi2GetString,
            set_real: fmi2SetReal,
            set_integer: fmi2SetInteger,
            set_boolean: fmi2SetBoolean,
            set_string: fmi2SetString,
            get_fmu_state: fmi2GetFMUstate,
            set_fmu_state: fmi2SetFMUstate,
            free_fmu_state: fmi2FreeFMUstate,
            serialized_fmu_state_size: fmi2SerializedFMUstateSize,
            serialize_fmu_state: fmi2SerializeFMUstate,
            deserialize_fmu_state: fmi2DeSerializeFMUstate,
            get_directional_derivative: fmi2GetDirectionalDerivative,
            set_real_input_derivatives: fmi2SetRealInputDerivatives,
            get_real_output_derivatives: fmi2GetRealOutputDerivatives,
            do_step: fmi2DoStep,
            cancel_step: fmi2CancelStep,
            get_status: fmi2GetStatus,
            get_real_status: fmi2GetRealStatus,
            get_integer_status: fmi2GetIntegerStatus,
            get_boolean_status: fmi2GetBooleanStatus,
            get_string_status: fmi2GetStringStatus,
        }
    };
    ($($path:ident)::+) => {{
        #[allow(unused_imports)]
        use $($path)::+::*;
        $crate::testing_exports!()
    }};
}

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
// Host: callbacks and the message log

/// One message the FMU sent to the logger callback.
#[derive(Clone, Debug, PartialEq)]
pub struct LogRecord {
    pub instance: String,
    /// The fmi2Status value as received (0 OK ... 4 Fatal).
    pub status: c_int,
    pub category: String,
    pub format: String,
    pub message: String,
}

impl LogRecord {
    pub fn is_error(&self) -> bool {
        self.status >= fmi2Status::fmi2Error as c_int
    }
}

type Messages = Mutex<Vec<LogRecord>>;

unsafe fn lossy(s: *const c_char) -> String {
    if s.is_null() {
        "<NULL>".to_string()
    } else {
        CStr::from_ptr(s).to_string_lossy().into_owned()
    }
}

// Rust cannot define a C-variadic function on stable. The layer always passes exactly one
// variadic argument (the message for its "%s" format), which the x86_64 SysV ABI passes
// like a sixth fixed pointer argument, so this non-variadic signature receives it. The
// format is recorded and checked by the tests; it must always be "%s".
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
    let log = &*(env as *const Messages);
    let record = LogRecord {
        instance: lossy(name),
        status,
        category: lossy(category),
        format: lossy(format),
        message: lossy(message),
    };
    log.lock().unwrap_or_else(|p| p.into_inner()).push(record);
}

/// The importer side: callback structs (with and without a logger) and the recorded log.
pub struct Host {
    messages: Box<Messages>,
    functions: Box<fmi2CallbackFunctions>,
    silent: Box<fmi2CallbackFunctions>,
}

// The callback structs only point at `messages`, which is a Mutex.
unsafe impl Send for Host {}
unsafe impl Sync for Host {}

impl Default for Host {
    fn default() -> Self {
        Self::new()
    }
}

impl Host {
    pub fn new() -> Self {
        let messages: Box<Messages> = Box::new(Mutex::new(Vec::new()));
        let logger: fmi2CallbackLogger = Some(unsafe {
            std::mem::transmute::<
                unsafe extern "C" fn(
                    fmi2ComponentEnvironment,
                    fmi2String,
                    c_int,
                    fmi2String,
                    fmi2String,
                    *const c_char,
                ),
                unsafe extern "C" fn(fmi2ComponentEnvironment, fmi2String, fmi2Status, fmi2String, fmi2String, ...),
            >(record)
        });
        let env = &*messages as *const Messages as *mut c_void;
        let functions = Box::new(fmi2CallbackFunctions {
            logger,
            allocateMemory: None,
            freeMemory: None,
            stepFinished: None,
            componentEnvironment: env,
        });
        let silent = Box::new(fmi2CallbackFunctions {
            logger: None,
            allocateMemory: None,
            freeMemory: None,
            stepFinished: None,
            componentEnvironment: env,
        });
        Host { messages, functions, silent }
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
        std::mem::take(&mut *self.messages.lock().unwrap_or_else(|p| p.into_inner()))
    }

    /// Takes the messages; true if any contains `needle`.
    pub fn logged(&self, needle: &str) -> bool {
        self.take().iter().any(|r| r.message.contains(needle))
    }
}

// ---------------------------------------------------------------------------------------
// Harness and instances

/// One FMU's exports and a host.
pub struct Harness {
    pub x: Exports,
    pub host: Host,
}

pub fn ok(s: fmi2Status) {
    assert_eq!(s, fmi2Status::fmi2OK);
}

impl Harness {
    pub fn new(x: Exports) -> Self {
        install_panic_recorder();
        Harness { x, host: Host::new() }
    }

    pub fn info(&self) -> &'static ModelInfo {
        &self.x.description.info
    }

    pub fn guid(&self) -> &'static str {
        &self.x.description.guid
    }

    /// Value reference of a variable by name (panics if there is none).
    pub fn vr(&self, name: &str) -> u32 {
        self.info()
            .variable_by_name(name)
            .unwrap_or_else(|| panic!("{} has no variable {name}", self.info().model_name))
            .value_reference
    }

    /// fmi2Instantiate with the given strings; NULL on refusal.
    ///
    /// # Safety
    /// Calls into the FMU.
    pub unsafe fn instantiate_raw(&self, name: &str, fmu_type: c_int, guid: &str, logging_on: bool) -> fmi2Component {
        let name = CString::new(name).unwrap();
        let guid = CString::new(guid).unwrap();
        (self.x.instantiate)(
            name.as_ptr(),
            fmu_type,
            guid.as_ptr(),
            ptr::null(),
            self.host.functions(),
            fmi2False,
            logging_on as fmi2Boolean,
        )
    }

    /// A new Co-Simulation instance with logging on (panics on refusal).
    pub fn instantiate(&self, name: &str) -> Instance<'_> {
        let c = unsafe { self.instantiate_raw(name, fmi2CoSimulation, self.guid(), true) };
        assert!(!c.is_null(), "fmi2Instantiate refused: {:?}", self.host.take());
        Instance { h: self, c, freed: false }
    }

    /// A new instance, set up, initialized with the start values and ready to step at `start`.
    pub fn initialized(&self, name: &str, start: f64) -> Instance<'_> {
        let i = self.instantiate(name);
        i.init(start, &[]);
        i
    }

    fn first_of(&self, ty: ValueType, pred: impl Fn(&model_description::Variable) -> bool) -> Option<u32> {
        self.info().variables.iter().find(|v| v.value_type == ty && pred(v)).map(|v| v.value_reference)
    }

    /// Calls `f` with well-formed arguments (one readable variable of each type, a settable
    /// input at its start value, `n = 0` where nothing fits, a step at t = 0); returns the
    /// status (FreeInstance returns OK). Used to probe the state machine.
    ///
    /// # Safety
    /// `c` must be NULL or an instance of this FMU (live or freed).
    pub unsafe fn call_well_formed(&self, c: fmi2Component, f: Function) -> fmi2Status {
        let x = &self.x;
        let readable = |ty| self.first_of(ty, |_| true);
        let one = |v: Option<u32>| -> (Vec<u32>, usize) {
            match v {
                Some(vr) => (vec![vr], 1),
                None => (vec![0], 0),
            }
        };
        let mut real = [0.0];
        let mut int = [0];
        let mut boolean = [0];
        let mut string: [fmi2String; 1] = [ptr::null()];
        let mut state: fmi2FMUstate = ptr::null_mut();
        let mut size = 0usize;
        match f {
            Function::SetDebugLogging => (x.set_debug_logging)(c, fmi2True, 0, ptr::null()),
            Function::FreeInstance => {
                (x.free_instance)(c);
                fmi2Status::fmi2OK
            }
            Function::SetupExperiment => (x.setup_experiment)(c, fmi2False, 0.0, 0.0, fmi2False, 0.0),
            Function::EnterInitializationMode => (x.enter_initialization_mode)(c),
            Function::ExitInitializationMode => (x.exit_initialization_mode)(c),
            Function::Terminate => (x.terminate)(c),
            Function::Reset => (x.reset)(c),
            Function::GetReal => {
                let (v, n) = one(readable(ValueType::Real));
                (x.get_real)(c, v.as_ptr(), n, real.as_mut_ptr())
            }
            Function::GetInteger => {
                let (v, n) = one(readable(ValueType::Integer));
                (x.get_integer)(c, v.as_ptr(), n, int.as_mut_ptr())
            }
            Function::GetBoolean => {
                let (v, n) = one(readable(ValueType::Boolean));
                (x.get_boolean)(c, v.as_ptr(), n, boolean.as_mut_ptr())
            }
            Function::GetString => {
                let (v, n) = one(readable(ValueType::String));
                (x.get_string)(c, v.as_ptr(), n, string.as_mut_ptr())
            }
            Function::SetReal => {
                let input =
                    self.info().variables.iter().find(|v| v.value_type == ValueType::Real && v.settable_in_step_mode());
                match input.and_then(|v| v.start.clone()) {
                    Some(Value::Real(s)) => (x.set_real)(c, &input.unwrap().value_reference, 1, &s),
                    _ => (x.set_real)(c, ptr::null(), 0, ptr::null()),
                }
            }
            Function::SetInteger => (x.set_integer)(c, ptr::null(), 0, ptr::null()),
            Function::SetBoolean => (x.set_boolean)(c, ptr::null(), 0, ptr::null()),
            Function::SetString => (x.set_string)(c, ptr::null(), 0, ptr::null()),
            Function::GetFMUstate => {
                let s = (x.get_fmu_state)(c, &mut state);
                if s == fmi2Status::fmi2OK {
                    ok((x.free_fmu_state)(c, &mut state));
                }
                s
            }
            Function::SetFMUstate => (x.set_fmu_state)(c, ptr::null_mut()),
            Function::FreeFMUstate => (x.free_fmu_state)(c, &mut state),
            Function::SerializedFMUstateSize => (x.serialized_fmu_state_size)(c, ptr::null_mut(), &mut size),
            Function::SerializeFMUstate => (x.serialize_fmu_state)(c, ptr::null_mut(), ptr::null_mut(), 0),
            Function::DeSerializeFMUstate => (x.deserialize_fmu_state)(c, ptr::null(), 0, &mut state),
            Function::GetDirectionalDerivative => {
                (x.get_directional_derivative)(c, ptr::null(), 0, ptr::null(), 0, ptr::null(), ptr::null_mut())
            }
            Function::SetRealInputDerivatives => {
                (x.set_real_input_derivatives)(c, ptr::null(), 0, ptr::null(), ptr::null())
            }
            Function::GetRealOutputDerivatives => {
                (x.get_real_output_derivatives)(c, ptr::null(), 0, ptr::null(), ptr::null_mut())
            }
            Function::DoStep => (x.do_step)(c, 0.0, 1e-3, fmi2True),
            Function::CancelStep => (x.cancel_step)(c),
            Function::GetStatus => (x.get_status)(c, fmi2DoStepStatus, int.as_mut_ptr()),
            Function::GetRealStatus => (x.get_real_status)(c, fmi2LastSuccessfulTime, real.as_mut_ptr()),
            Function::GetIntegerStatus => (x.get_integer_status)(c, fmi2DoStepStatus, int.as_mut_ptr()),
            Function::GetBooleanStatus => (x.get_boolean_status)(c, fmi2Terminated, boolean.as_mut_ptr()),
            Function::GetStringStatus => (x.get_string_status)(c, fmi2PendingStatus, string.as_mut_ptr()),
        }
    }
}

/// A live instance; freed on drop unless [`Instance::free`] was called.
pub struct Instance<'h> {
    pub h: &'h Harness,
    pub c: fmi2Component,
    freed: bool,
}

// An instance may be moved to another thread (FMI 2.0 allows calls from any thread as long
// as calls on one instance do not overlap).
unsafe impl Send for Instance<'_> {}

impl Drop for Instance<'_> {
    fn drop(&mut self) {
        if !self.freed {
            unsafe { (self.h.x.free_instance)(self.c) };
        }
    }
}

impl<'h> Instance<'h> {
    /// Wraps a component returned by fmi2Instantiate (takes ownership).
    pub fn from_raw(h: &'h Harness, c: fmi2Component) -> Self {
        Instance { h, c, freed: false }
    }

    pub fn free(mut self) {
        unsafe { (self.h.x.free_instance)(self.c) };
        self.freed = true;
    }

    pub fn state(&self) -> Option<State> {
        unsafe { (self.h.x.state_of)(self.c) }
    }

    pub fn setup(&self, start: f64, stop: Option<f64>) -> fmi2Status {
        unsafe {
            (self.h.x.setup_experiment)(
                self.c,
                fmi2False,
                0.0,
                start,
                stop.is_some() as fmi2Boolean,
                stop.unwrap_or(0.0),
            )
        }
    }

    pub fn enter(&self) -> fmi2Status {
        unsafe { (self.h.x.enter_initialization_mode)(self.c) }
    }

    pub fn exit(&self) -> fmi2Status {
        unsafe { (self.h.x.exit_initialization_mode)(self.c) }
    }

    /// Sets `parameters` (in Instantiated), sets up at `start`, enters and exits
    /// initialization mode; panics with the log if any call fails.
    pub fn init(&self, start: f64, parameters: &[(u32, Value)]) {
        for (vr, v) in parameters {
            let s = self.set_value(*vr, v);
            assert_eq!(s, fmi2Status::fmi2OK, "setting {} = {v:?}: {:?}", self.name_of(*vr), self.h.host.take());
        }
        ok(self.setup(start, None));
        ok(self.enter());
        let s = self.exit();
        assert_eq!(s, fmi2Status::fmi2OK, "fmi2ExitInitializationMode: {:?}", self.h.host.take());
    }

    pub fn terminate(&self) -> fmi2Status {
        unsafe { (self.h.x.terminate)(self.c) }
    }

    pub fn reset(&self) -> fmi2Status {
        unsafe { (self.h.x.reset)(self.c) }
    }

    pub fn do_step(&self, t: f64, h: f64) -> fmi2Status {
        unsafe { (self.h.x.do_step)(self.c, t, h, fmi2True) }
    }

    fn name_of(&self, vr: u32) -> &'static str {
        self.h.info().variable(vr).map(|v| v.name.as_str()).unwrap_or("?")
    }

    pub fn get_real(&self, vr: u32) -> (fmi2Status, f64) {
        let mut v = 0.0;
        let s = unsafe { (self.h.x.get_real)(self.c, &vr, 1, &mut v) };
        (s, v)
    }

    pub fn real(&self, vr: u32) -> f64 {
        let (s, v) = self.get_real(vr);
        assert_eq!(s, fmi2Status::fmi2OK, "fmi2GetReal({}): {:?}", self.name_of(vr), self.h.host.take());
        v
    }

    pub fn integer(&self, vr: u32) -> i32 {
        let mut v = 0;
        ok(unsafe { (self.h.x.get_integer)(self.c, &vr, 1, &mut v) });
        v
    }

    pub fn boolean(&self, vr: u32) -> bool {
        let mut v = 0;
        ok(unsafe { (self.h.x.get_boolean)(self.c, &vr, 1, &mut v) });
        v != fmi2False
    }

    pub fn set_real(&self, vr: u32, v: f64) -> fmi2Status {
        unsafe { (self.h.x.set_real)(self.c, &vr, 1, &v) }
    }

    pub fn set_integer(&self, vr: u32, v: i32) -> fmi2Status {
        unsafe { (self.h.x.set_integer)(self.c, &vr, 1, &v) }
    }

    pub fn set_boolean(&self, vr: u32, v: bool) -> fmi2Status {
        let b = v as fmi2Boolean;
        unsafe { (self.h.x.set_boolean)(self.c, &vr, 1, &b) }
    }

    pub fn set_value(&self, vr: u32, v: &Value) -> fmi2Status {
        match v {
            Value::Real(x) => self.set_real(vr, *x),
            Value::Integer(i) => self.set_integer(vr, *i),
            Value::Boolean(b) => self.set_boolean(vr, *b),
            Value::String(s) => {
                let s = CString::new(s.as_str()).unwrap();
                let p = s.as_ptr();
                unsafe { (self.h.x.set_string)(self.c, &vr, 1, &p) }
            }
        }
    }

    /// Every variable's current value as bits (reals by `to_bits`, strings hashed by
    /// their bytes), in value-reference order; panics if a get fails.
    pub fn bits(&self) -> Vec<u64> {
        let vars = &self.h.info().variables;
        let mut out = Vec::with_capacity(vars.len());
        for v in vars {
            let vr = v.value_reference;
            out.push(match v.value_type {
                ValueType::Real => self.real(vr).to_bits(),
                ValueType::Integer => self.integer(vr) as u32 as u64,
                ValueType::Boolean => self.boolean(vr) as u64,
                ValueType::String => {
                    let mut p: fmi2String = ptr::null();
                    ok(unsafe { (self.h.x.get_string)(self.c, &vr, 1, &mut p) });
                    let bytes = unsafe { CStr::from_ptr(p) }.to_bytes();
                    bytes.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, b| (h ^ *b as u64).wrapping_mul(0x100_0000_01b3))
                }
            });
        }
        out
    }

    pub fn get_fmu_state(&self) -> fmi2FMUstate {
        let mut s: fmi2FMUstate = ptr::null_mut();
        ok(unsafe { (self.h.x.get_fmu_state)(self.c, &mut s) });
        assert!(!s.is_null());
        s
    }

    // An FMU state is an opaque handle: the layer only compares it with the states it
    // handed out and never dereferences one it does not own.
    #[allow(clippy::not_unsafe_ptr_arg_deref)]
    pub fn set_fmu_state(&self, s: fmi2FMUstate) -> fmi2Status {
        unsafe { (self.h.x.set_fmu_state)(self.c, s) }
    }

    pub fn free_fmu_state(&self, s: &mut fmi2FMUstate) -> fmi2Status {
        unsafe { (self.h.x.free_fmu_state)(self.c, s) }
    }

    // An FMU state is an opaque handle: the layer only compares it with the states it
    // handed out and never dereferences one it does not own.
    #[allow(clippy::not_unsafe_ptr_arg_deref)]
    pub fn serialize(&self, s: fmi2FMUstate) -> Vec<u8> {
        let mut size = 0usize;
        ok(unsafe { (self.h.x.serialized_fmu_state_size)(self.c, s, &mut size) });
        let mut buffer = vec![0u8; size];
        ok(unsafe { (self.h.x.serialize_fmu_state)(self.c, s, buffer.as_mut_ptr().cast(), size) });
        buffer
    }

    /// fmi2DeSerializeFMUstate into a new state of this instance.
    pub fn deserialize(&self, bytes: &[u8]) -> Result<fmi2FMUstate, fmi2Status> {
        let mut s: fmi2FMUstate = ptr::null_mut();
        let status = unsafe { (self.h.x.deserialize_fmu_state)(self.c, bytes.as_ptr().cast(), bytes.len(), &mut s) };
        if status == fmi2Status::fmi2OK {
            assert!(!s.is_null());
            Ok(s)
        } else {
            assert!(s.is_null(), "a refused buffer must not produce a state");
            Err(status)
        }
    }

    /// The time fmi2GetRealStatus(fmi2LastSuccessfulTime) reports.
    pub fn last_successful_time(&self) -> f64 {
        let mut t = f64::NAN;
        ok(unsafe { (self.h.x.get_real_status)(self.c, fmi2LastSuccessfulTime, &mut t) });
        t
    }
}

// ---------------------------------------------------------------------------------------
// Scripted runs

/// A fixed legal run: parameters set before initialization, then `steps` communication
/// steps of `step` from `start`, with `inputs(k)` set before step k.
pub struct Script<'a> {
    pub start: f64,
    pub step: f64,
    pub steps: usize,
    pub parameters: Vec<(u32, Value)>,
    pub inputs: &'a (dyn Fn(usize) -> Vec<(u32, Value)> + Sync),
}

/// All variables' bits after each step (index 0: after initialization).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Trace(pub Vec<Vec<u64>>);

impl Script<'_> {
    /// Communication point k, computed from k (not accumulated).
    pub fn time(&self, k: usize) -> f64 {
        self.start + k as f64 * self.step
    }
}

impl Instance<'_> {
    /// Initializes (from Instantiated) and runs the whole script.
    pub fn run(&self, script: &Script) -> Trace {
        self.init(script.start, &script.parameters);
        let mut trace = vec![self.bits()];
        trace.extend(self.continue_run(script, 0, script.steps).0);
        Trace(trace)
    }

    /// Steps `from..to` of an initialized instance whose time is `script.time(from)`;
    /// returns the bits after each step.
    pub fn continue_run(&self, script: &Script, from: usize, to: usize) -> Trace {
        let mut trace = Vec::with_capacity(to.saturating_sub(from));
        for k in from..to {
            for (vr, v) in (script.inputs)(k) {
                let s = self.set_value(vr, &v);
                assert_eq!(
                    s,
                    fmi2Status::fmi2OK,
                    "step {k}: setting {} = {v:?}: {:?}",
                    self.name_of(vr),
                    self.h.host.take()
                );
            }
            let s = self.do_step(script.time(k), script.step);
            assert_eq!(s, fmi2Status::fmi2OK, "step {k} at t = {}: {:?}", script.time(k), self.h.host.take());
            trace.push(self.bits());
        }
        Trace(trace)
    }
}

/// Panics naming the first step and variable at which two traces differ.
pub fn assert_same_trace(info: &ModelInfo, expected: &Trace, actual: &Trace, what: &str) {
    assert_eq!(expected.0.len(), actual.0.len(), "{what}: trace lengths differ");
    for (k, (e, a)) in expected.0.iter().zip(&actual.0).enumerate() {
        if e != a {
            let i = e.iter().zip(a).position(|(x, y)| x != y).unwrap_or(0);
            let v = &info.variables[i];
            let show = |b: u64| {
                if v.value_type == ValueType::Real {
                    format!("{:e}", f64::from_bits(b))
                } else {
                    b.to_string()
                }
            };
            panic!("{what}: first difference at entry {k}, {} expected {} got {}", v.name, show(e[i]), show(a[i]));
        }
    }
}

// ---------------------------------------------------------------------------------------
// The standard's state table

/// The FMI 2.0 Co-Simulation state table (section 4.2.4), transcribed from the standard
/// independently of the layer: columns in the order of [`State::ALL`] (Instantiated,
/// InitializationMode, StepComplete, StepInProgress, StepFailed, StepCanceled, Terminated,
/// Error, Fatal).
pub fn standard_table(f: Function) -> [u8; 9] {
    use Function::*;
    match f {
        SetDebugLogging => [1, 1, 1, 1, 1, 1, 1, 1, 0],
        FreeInstance | Reset => [1, 1, 1, 0, 1, 1, 1, 1, 0],
        SetupExperiment | EnterInitializationMode => [1, 0, 0, 0, 0, 0, 0, 0, 0],
        ExitInitializationMode => [0, 1, 0, 0, 0, 0, 0, 0, 0],
        Terminate => [0, 0, 1, 0, 1, 0, 0, 0, 0],
        GetReal | GetInteger | GetBoolean | GetString | GetDirectionalDerivative => [0, 1, 1, 0, 1, 1, 1, 1, 0],
        SetReal | SetInteger | SetBoolean | SetString | SetRealInputDerivatives => [1, 1, 1, 0, 0, 0, 0, 0, 0],
        GetFMUstate | SetFMUstate | FreeFMUstate | SerializedFMUstateSize | SerializeFMUstate | DeSerializeFMUstate => {
            [1, 1, 1, 0, 1, 1, 1, 1, 0]
        }
        GetRealOutputDerivatives => [0, 0, 1, 0, 1, 1, 1, 1, 0],
        DoStep => [0, 0, 1, 0, 0, 0, 0, 0, 0],
        CancelStep => [0, 0, 0, 1, 0, 0, 0, 0, 0],
        GetStatus | GetRealStatus | GetIntegerStatus | GetBooleanStatus | GetStringStatus => {
            [0, 0, 1, 1, 1, 0, 1, 0, 0]
        }
    }
}

/// Whether the standard allows `f` in `state`.
pub fn standard_allows(f: Function, state: State) -> bool {
    let i = State::ALL.iter().position(|s| *s == state).unwrap();
    standard_table(f)[i] == 1
}

// ---------------------------------------------------------------------------------------
// Concurrency

/// Runs `work(i)` for i in 0..n one after another, then all at once on n threads, and
/// asserts that every result is bitwise the same both ways.
pub fn assert_threads_match_sequential<T, F>(n: usize, work: F)
where
    T: PartialEq + std::fmt::Debug + Send,
    F: Fn(usize) -> T + Sync,
{
    let sequential: Vec<T> = (0..n).map(&work).collect();
    assert!(n < 2 || sequential.windows(2).all(|w| w[0] != w[1]), "the workloads must differ from each other");
    let barrier = std::sync::Barrier::new(n);
    let concurrent: Vec<T> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..n)
            .map(|i| {
                let work = &work;
                let barrier = &barrier;
                std::thread::Builder::new()
                    .name(format!("instance-{i}"))
                    .spawn_scoped(s, move || {
                        barrier.wait();
                        work(i)
                    })
                    .unwrap()
            })
            .collect();
        handles.into_iter().map(|h| h.join().expect("a worker thread panicked")).collect()
    });
    for (i, (a, b)) in sequential.iter().zip(&concurrent).enumerate() {
        assert!(a == b, "instance {i}: concurrent result differs from the sequential one");
    }
}

// ---------------------------------------------------------------------------------------
// FMU state with a real model

/// Checks fmi2GetFMUstate / fmi2SetFMUstate / serialization at step `at` of `script`:
/// - `probe` is called on the instance at that point (to assert the hybrid condition the
///   state is meant to capture, e.g. a pending valve change);
/// - the instance then runs `perturb_steps` steps with `perturbation` inputs (which must
///   change the trajectory), the state is set back, and the rest of the script must give
///   the fresh reference run's trace bitwise; twice from the same state;
/// - the serialized state, deserialized into a fresh initialized instance and into a fresh
///   instance that was only instantiated, continues bitwise the same, and serializes back
///   to the same bytes.
///
/// Returns the serialized state.
pub fn check_fmu_state(
    h: &Harness,
    script: &Script,
    at: usize,
    perturbation: &(dyn Fn(usize) -> Vec<(u32, Value)> + Sync),
    perturb_steps: usize,
    probe: &dyn Fn(&Instance),
) -> Vec<u8> {
    let info = h.info();
    let reference = h.instantiate("reference").run(script);
    let tail = Trace(reference.0[at + 1..].to_vec());

    let a = h.instantiate("a");
    a.init(script.start, &script.parameters);
    a.continue_run(script, 0, at);
    assert_eq!(a.bits(), reference.0[at], "before the snapshot the run equals the reference");
    probe(&a);
    let t_at = a.last_successful_time();
    let state = a.get_fmu_state();
    let bytes = a.serialize(state);

    let other = Script { start: script.start, step: script.step, steps: 0, parameters: vec![], inputs: perturbation };
    let perturbed = a.continue_run(&other, at, at + perturb_steps);
    assert_ne!(
        perturbed.0,
        reference.0[at + 1..at + 1 + perturb_steps].to_vec(),
        "the perturbation must change the trajectory"
    );

    for round in 0..2 {
        ok(a.set_fmu_state(state));
        assert_eq!(a.last_successful_time().to_bits(), t_at.to_bits(), "time restored");
        let again = a.continue_run(script, at, script.steps);
        assert_same_trace(info, &tail, &again, &format!("set FMU state (round {round}) and continue"));
    }

    let b = h.instantiate("b");
    b.init(script.start, &script.parameters);
    let restored = b.deserialize(&bytes).expect("deserialize into a fresh initialized instance");
    ok(b.set_fmu_state(restored));
    assert_eq!(b.serialize(restored), bytes, "serialize(deserialize(bytes)) == bytes");
    let continued = b.continue_run(script, at, script.steps);
    assert_same_trace(info, &tail, &continued, "deserialized into a fresh initialized instance");

    let c = h.instantiate("c");
    let restored = c.deserialize(&bytes).expect("deserialize into a fresh instantiated instance");
    ok(c.set_fmu_state(restored));
    assert_eq!(c.state(), Some(State::StepComplete));
    let continued = c.continue_run(script, at, script.steps);
    assert_same_trace(info, &tail, &continued, "deserialized into a fresh instance (not initialized)");

    let mut state = state;
    ok(a.free_fmu_state(&mut state));
    assert!(state.is_null());
    h.host.take();
    bytes
}

/// Every truncation of `bytes`, every byte flipped (two ways), one byte appended and the
/// same state under another GUID: each refused with fmi2Error, a log line and no state.
/// Returns the number of buffers tried.
pub fn check_buffer_refusals(h: &Harness, bytes: &[u8]) -> usize {
    let i = h.initialized("refusals", 0.0);
    h.host.take();
    let mut tried = 0;
    let mut refuse = |buffer: &[u8], what: &str| {
        let result = i.deserialize(buffer);
        assert_eq!(result, Err(fmi2Status::fmi2Error), "{what} accepted");
        let log = h.host.take();
        assert!(
            log.iter().any(|r| r.is_error() && r.message.starts_with("fmi2DeSerializeFMUstate")),
            "{what}: no log line: {log:?}"
        );
        assert_eq!(i.state(), Some(State::StepComplete), "{what}: state changed");
        tried += 1;
    };
    for n in 0..bytes.len() {
        refuse(&bytes[..n], &format!("truncated to {n} bytes"));
    }
    for k in 0..bytes.len() {
        for x in [0x01u8, 0xff] {
            let mut bad = bytes.to_vec();
            bad[k] ^= x;
            refuse(&bad, &format!("byte {k} ^ {x:#x}"));
        }
    }
    let mut longer = bytes.to_vec();
    longer.push(0);
    refuse(&longer, "one byte appended");
    refuse(&random::foreign_guid(bytes), "same state under another GUID");
    // the intact buffer is still accepted
    let mut s = i.deserialize(bytes).expect("intact buffer");
    ok(i.free_fmu_state(&mut s));
    tried
}

// ---------------------------------------------------------------------------------------
// Quiet instances for benchmarks

/// An instance without a logger, set up and initialized at t = 0 with the given Real
/// parameters: what a benchmark needs before it calls the exported functions directly.
/// Terminated and freed on drop.
pub struct QuietInstance {
    pub c: fmi2Component,
    x: Exports,
    _callbacks: Box<fmi2CallbackFunctions>,
}

impl QuietInstance {
    pub fn new(x: Exports, name: &str, reals: &[(u32, f64)]) -> Self {
        let callbacks = Box::new(fmi2CallbackFunctions {
            logger: None,
            allocateMemory: None,
            freeMemory: None,
            stepFinished: None,
            componentEnvironment: ptr::null_mut(),
        });
        let name = CString::new(name).unwrap();
        let guid = CString::new(x.description.guid.as_str()).unwrap();
        unsafe {
            let c = (x.instantiate)(
                name.as_ptr(),
                fmi2CoSimulation,
                guid.as_ptr(),
                ptr::null(),
                &*callbacks,
                fmi2False,
                fmi2False,
            );
            assert!(!c.is_null(), "fmi2Instantiate refused");
            for &(vr, value) in reals {
                ok((x.set_real)(c, &vr, 1, &value));
            }
            ok((x.setup_experiment)(c, fmi2False, 0.0, 0.0, fmi2False, 0.0));
            ok((x.enter_initialization_mode)(c));
            ok((x.exit_initialization_mode)(c));
            QuietInstance { c, x, _callbacks: callbacks }
        }
    }
}

impl Drop for QuietInstance {
    fn drop(&mut self) {
        unsafe {
            (self.x.terminate)(self.c);
            (self.x.free_instance)(self.c);
        }
    }
}
