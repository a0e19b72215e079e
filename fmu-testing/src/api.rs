//! One FMU's exported functions under either standard, as the harness drives them:
//! [`Exports`] (FMI 2.0, from `fmu::fmi2_functions!`) and [`Exports3`] (FMI 3.0, from
//! `fmu::fmi3_functions!`) both implement [`Api`], the calls a well-behaved importer makes
//! (instantiate, initialise, step, get, set, FMU states), each through the standard's own
//! C function. [`crate::harness`], [`crate::script`], [`crate::checks`] and
//! [`crate::random`] are written against [`Api`], so every check runs against both.
//!
//! Arguments stay raw pointers and lengths, so a caller can pass NULL or a wrong length
//! where it wants to; Booleans travel as C ints (FMI 3.0's one-byte `bool`s are written
//! as `i as u8`, so 2 or -1 reach the FMU as such).

use std::ffi::CString;
use std::fmt::Debug;
use std::os::raw::{c_char, c_int, c_void};
use std::ptr;

use fmu::ffi::*;
use fmu::fmi3::ffi::*;
use fmu::{Description, State};
use model_description::FmiVersion;

use crate::host::Host;

/// A status as a standard's C enum.
pub trait StatusCode: Copy + Eq + Debug + Send + Sync + 'static {
    fn code(self) -> fmu::Status;
}

impl StatusCode for fmi2Status {
    fn code(self) -> fmu::Status {
        match self {
            fmi2Status::fmi2OK => fmu::Status::Ok,
            fmi2Status::fmi2Warning => fmu::Status::Warning,
            fmi2Status::fmi2Discard => fmu::Status::Discard,
            fmi2Status::fmi2Error => fmu::Status::Error,
            // the layer never returns Pending (no asynchronous stepping)
            fmi2Status::fmi2Fatal | fmi2Status::fmi2Pending => fmu::Status::Fatal,
        }
    }
}

impl StatusCode for fmi3Status {
    fn code(self) -> fmu::Status {
        match self {
            fmi3Status::fmi3OK => fmu::Status::Ok,
            fmi3Status::fmi3Warning => fmu::Status::Warning,
            fmi3Status::fmi3Discard => fmu::Status::Discard,
            fmi3Status::fmi3Error => fmu::Status::Error,
            fmi3Status::fmi3Fatal => fmu::Status::Fatal,
        }
    }
}

/// The functions of one standard, through which the harness drives an FMU.
///
/// # Safety
/// Every `unsafe fn` takes an instance pointer that is NULL, live, or another FMU's
/// (which the FMU refuses), and raw arrays that hold the announced number of elements or
/// are NULL.
#[allow(clippy::missing_safety_doc)]
pub trait Api: Copy + Send + Sync + 'static {
    /// The standard's functions with an instance (`fmu::Function`, `fmu::fmi3::Function`).
    type Function: Copy + Eq + Debug + Send + Sync + 'static;
    /// The standard's status type (`fmi2Status`, `fmi3Status`).
    type Status: StatusCode;
    const VERSION: FmiVersion;
    const OK: Self::Status;
    const ERROR: Self::Status;
    /// The C name of the deserialize function, which its error messages start with.
    const DESERIALIZE_NAME: &'static str;
    /// What the instantiate function calls the token ("GUID", "instantiationToken").
    const TOKEN_NAME: &'static str;
    /// The standard's fmi*FreeInstance.
    const FREE_INSTANCE: Self::Function;

    fn description(&self) -> &'static Description;
    /// The GUID (FMI 2.0) or instantiationToken (FMI 3.0) an importer passes.
    fn token(&self) -> &'static str {
        let d = self.description();
        match Self::VERSION {
            FmiVersion::Fmi2 => &d.guid,
            FmiVersion::Fmi3 => &d.instantiation_token,
        }
    }
    /// Every function with an instance, and its C name.
    fn functions(&self) -> &'static [Self::Function];
    fn name(f: Self::Function) -> &'static str;

    unsafe fn state_of(&self, c: *mut c_void) -> Option<State>;
    /// A Co-Simulation instance with well-formed arguments: the host's recording logger
    /// (`logger`) or none.
    unsafe fn instantiate(
        &self,
        host: &Host,
        name: *const c_char,
        token: *const c_char,
        logger: bool,
        logging_on: bool,
    ) -> *mut c_void;
    unsafe fn free_instance(&self, c: *mut c_void);
    unsafe fn set_debug_logging(
        &self,
        c: *mut c_void,
        on: bool,
        n: usize,
        categories: *const *const c_char,
    ) -> Self::Status;
    /// Into Initialization Mode with the experiment: fmi2SetupExperiment and
    /// fmi2EnterInitializationMode, or fmi3EnterInitializationMode. The FMI 2.0 one stops
    /// after a failed set-up.
    #[allow(clippy::too_many_arguments)]
    unsafe fn enter_initialization(
        &self,
        c: *mut c_void,
        tolerance_defined: bool,
        tolerance: f64,
        start: f64,
        stop_defined: bool,
        stop: f64,
    ) -> Self::Status;
    unsafe fn exit_initialization_mode(&self, c: *mut c_void) -> Self::Status;
    unsafe fn terminate(&self, c: *mut c_void) -> Self::Status;
    unsafe fn reset(&self, c: *mut c_void) -> Self::Status;
    unsafe fn do_step(&self, c: *mut c_void, t: f64, h: f64, no_set_prior: bool) -> Self::Status;
    /// The instance's time: fmi2GetRealStatus(fmi2LastSuccessfulTime), or the
    /// independent variable `time` of FMI 3.0.
    unsafe fn time(&self, c: *mut c_void) -> (Self::Status, f64);

    unsafe fn get_real(&self, c: *mut c_void, vr: *const u32, n: usize, value: *mut f64) -> Self::Status;
    unsafe fn get_integer(&self, c: *mut c_void, vr: *const u32, n: usize, value: *mut i32) -> Self::Status;
    unsafe fn get_boolean(&self, c: *mut c_void, vr: *const u32, n: usize, value: *mut c_int) -> Self::Status;
    unsafe fn get_string(&self, c: *mut c_void, vr: *const u32, n: usize, value: *mut *const c_char) -> Self::Status;
    unsafe fn set_real(&self, c: *mut c_void, vr: *const u32, n: usize, value: *const f64) -> Self::Status;
    unsafe fn set_integer(&self, c: *mut c_void, vr: *const u32, n: usize, value: *const i32) -> Self::Status;
    unsafe fn set_boolean(&self, c: *mut c_void, vr: *const u32, n: usize, value: *const c_int) -> Self::Status;
    unsafe fn set_string(&self, c: *mut c_void, vr: *const u32, n: usize, value: *const *const c_char) -> Self::Status;

    unsafe fn get_fmu_state(&self, c: *mut c_void, state: *mut *mut c_void) -> Self::Status;
    unsafe fn set_fmu_state(&self, c: *mut c_void, state: *mut c_void) -> Self::Status;
    unsafe fn free_fmu_state(&self, c: *mut c_void, state: *mut *mut c_void) -> Self::Status;
    unsafe fn serialized_fmu_state_size(&self, c: *mut c_void, state: *mut c_void, size: *mut usize) -> Self::Status;
    unsafe fn serialize_fmu_state(
        &self,
        c: *mut c_void,
        state: *mut c_void,
        bytes: *mut u8,
        size: usize,
    ) -> Self::Status;
    unsafe fn deserialize_fmu_state(
        &self,
        c: *mut c_void,
        bytes: *const u8,
        size: usize,
        state: *mut *mut c_void,
    ) -> Self::Status;

    /// Calls `f` with well-formed arguments (for the state-machine probes).
    unsafe fn call_well_formed(&self, host: &Host, c: *mut c_void, f: Self::Function) -> Self::Status;
}

/// A C string of a Rust one, for instantiate calls.
pub fn c_string(s: &str) -> CString {
    CString::new(s).expect("no interior NUL")
}

/// Defines [`Exports`] from the list of `fmu::fmi2_functions!`.
macro_rules! define_exports {
    (
        context {}
        global { $($g_name:ident $g_api:ident ($($g_arg:ident: $g_type:ty),*) -> $g_return:ty;)* }
        instance { $($variant:ident $i_name:ident $i_api:ident ($($i_arg:ident: $i_type:ty),*) -> $i_return:ty;)* }
    ) => {
        /// Every exported FMI 2.0 function of one FMU, plus its description and a state
        /// probe. Each function is a field named as the layer's body of it (`fmi2GetReal`
        /// is `get_real`).
        #[allow(clippy::type_complexity)]
        #[derive(Clone, Copy)]
        pub struct Exports {
            pub description: &'static Description,
            pub state_of: unsafe fn(fmi2Component) -> Option<State>,
            $(pub $g_api: unsafe extern "C" fn($($g_type),*) -> $g_return,)*
            $(pub $i_api: unsafe extern "C" fn($($i_type),*) -> $i_return,)*
        }
    };
}

fmu::fmi2_functions! { callback = [define_exports] context = [] }

/// Defines [`Exports3`] from the list of `fmu::fmi3_functions!`.
macro_rules! define_exports3 {
    (
        context {}
        global { $($g_name:ident $g_api:ident ($($g_arg:ident: $g_type:ty),*) -> $g_return:ty;)* }
        instance { $($variant:ident $i_name:ident $i_api:ident ($($i_arg:ident: $i_type:ty),*) -> $i_return:ty;)* }
        refused { $($r_variant:ident $r_name:ident $r_api:ident ($($r_arg:ident: $r_type:ty),*) -> $r_return:ty;)* }
    ) => {
        /// Every exported FMI 3.0 function of one FMU, plus its description and a state
        /// probe, each a field named as the layer's body of it (`fmi3GetFloat64` is
        /// `get_float64`).
        #[allow(clippy::type_complexity)]
        #[derive(Clone, Copy)]
        pub struct Exports3 {
            pub description: &'static Description,
            pub state_of: unsafe fn(fmi3Instance) -> Option<State>,
            $(pub $g_api: unsafe extern "C" fn($($g_type),*) -> $g_return,)*
            $(pub $i_api: unsafe extern "C" fn($($i_type),*) -> $i_return,)*
            $(pub $r_api: unsafe extern "C" fn($($r_type),*) -> $r_return,)*
        }
    };
}

fmu::fmi3_functions! { callback = [define_exports3] context = [] }

fn nul_or<T>(null: bool, p: *mut T) -> *mut T {
    if null {
        ptr::null_mut()
    } else {
        p
    }
}

impl Api for Exports {
    type Function = fmu::Function;
    type Status = fmi2Status;
    const VERSION: FmiVersion = FmiVersion::Fmi2;
    const OK: fmi2Status = fmi2Status::fmi2OK;
    const ERROR: fmi2Status = fmi2Status::fmi2Error;
    const DESERIALIZE_NAME: &'static str = "fmi2DeSerializeFMUstate";
    const TOKEN_NAME: &'static str = "GUID";
    const FREE_INSTANCE: fmu::Function = fmu::Function::FreeInstance;

    fn description(&self) -> &'static Description {
        self.description
    }
    fn functions(&self) -> &'static [fmu::Function] {
        fmu::Function::ALL
    }
    fn name(f: fmu::Function) -> &'static str {
        f.name()
    }
    unsafe fn state_of(&self, c: *mut c_void) -> Option<State> {
        // SAFETY: the trait's contract.
        unsafe { (self.state_of)(c) }
    }
    unsafe fn instantiate(
        &self,
        host: &Host,
        name: *const c_char,
        token: *const c_char,
        logger: bool,
        logging_on: bool,
    ) -> *mut c_void {
        let functions = if logger { host.functions() } else { host.functions_without_logger() };
        // SAFETY: the trait's contract; the callbacks live as long as the host.
        unsafe {
            (self.instantiate)(
                name,
                fmi2CoSimulation,
                token,
                ptr::null(),
                functions,
                fmi2False,
                logging_on as fmi2Boolean,
            )
        }
    }
    unsafe fn free_instance(&self, c: *mut c_void) {
        // SAFETY: the trait's contract.
        unsafe { (self.free_instance)(c) }
    }
    unsafe fn set_debug_logging(
        &self,
        c: *mut c_void,
        on: bool,
        n: usize,
        categories: *const *const c_char,
    ) -> fmi2Status {
        // SAFETY: the trait's contract.
        unsafe { (self.set_debug_logging)(c, on as fmi2Boolean, n, categories) }
    }
    unsafe fn enter_initialization(
        &self,
        c: *mut c_void,
        tolerance_defined: bool,
        tolerance: f64,
        start: f64,
        stop_defined: bool,
        stop: f64,
    ) -> fmi2Status {
        let (tol_defined, tol, stop_time) = (tolerance_defined as fmi2Boolean, tolerance, stop);
        let stop_defined = stop_defined as fmi2Boolean;
        // SAFETY: the trait's contract.
        let s = unsafe { (self.setup_experiment)(c, tol_defined, tol, start, stop_defined, stop_time) };
        if s != fmi2Status::fmi2OK {
            return s;
        }
        // SAFETY: as above.
        unsafe { (self.enter_initialization_mode)(c) }
    }
    unsafe fn exit_initialization_mode(&self, c: *mut c_void) -> fmi2Status {
        // SAFETY: the trait's contract.
        unsafe { (self.exit_initialization_mode)(c) }
    }
    unsafe fn terminate(&self, c: *mut c_void) -> fmi2Status {
        // SAFETY: the trait's contract.
        unsafe { (self.terminate)(c) }
    }
    unsafe fn reset(&self, c: *mut c_void) -> fmi2Status {
        // SAFETY: the trait's contract.
        unsafe { (self.reset)(c) }
    }
    unsafe fn do_step(&self, c: *mut c_void, t: f64, h: f64, no_set_prior: bool) -> fmi2Status {
        // SAFETY: the trait's contract.
        unsafe { (self.do_step)(c, t, h, no_set_prior as fmi2Boolean) }
    }
    unsafe fn time(&self, c: *mut c_void) -> (fmi2Status, f64) {
        let mut t = f64::NAN;
        // SAFETY: the trait's contract; one output slot.
        let s = unsafe { (self.get_real_status)(c, fmi2LastSuccessfulTime, &mut t) };
        (s, t)
    }
    unsafe fn get_real(&self, c: *mut c_void, vr: *const u32, n: usize, value: *mut f64) -> fmi2Status {
        // SAFETY: the trait's contract.
        unsafe { (self.get_real)(c, vr, n, value) }
    }
    unsafe fn get_integer(&self, c: *mut c_void, vr: *const u32, n: usize, value: *mut i32) -> fmi2Status {
        // SAFETY: the trait's contract.
        unsafe { (self.get_integer)(c, vr, n, value) }
    }
    unsafe fn get_boolean(&self, c: *mut c_void, vr: *const u32, n: usize, value: *mut c_int) -> fmi2Status {
        // SAFETY: the trait's contract.
        unsafe { (self.get_boolean)(c, vr, n, value) }
    }
    unsafe fn get_string(&self, c: *mut c_void, vr: *const u32, n: usize, value: *mut *const c_char) -> fmi2Status {
        // SAFETY: the trait's contract.
        unsafe { (self.get_string)(c, vr, n, value) }
    }
    unsafe fn set_real(&self, c: *mut c_void, vr: *const u32, n: usize, value: *const f64) -> fmi2Status {
        // SAFETY: the trait's contract.
        unsafe { (self.set_real)(c, vr, n, value) }
    }
    unsafe fn set_integer(&self, c: *mut c_void, vr: *const u32, n: usize, value: *const i32) -> fmi2Status {
        // SAFETY: the trait's contract.
        unsafe { (self.set_integer)(c, vr, n, value) }
    }
    unsafe fn set_boolean(&self, c: *mut c_void, vr: *const u32, n: usize, value: *const c_int) -> fmi2Status {
        // SAFETY: the trait's contract.
        unsafe { (self.set_boolean)(c, vr, n, value) }
    }
    unsafe fn set_string(&self, c: *mut c_void, vr: *const u32, n: usize, value: *const *const c_char) -> fmi2Status {
        // SAFETY: the trait's contract.
        unsafe { (self.set_string)(c, vr, n, value) }
    }
    unsafe fn get_fmu_state(&self, c: *mut c_void, state: *mut *mut c_void) -> fmi2Status {
        // SAFETY: the trait's contract.
        unsafe { (self.get_fmu_state)(c, state) }
    }
    unsafe fn set_fmu_state(&self, c: *mut c_void, state: *mut c_void) -> fmi2Status {
        // SAFETY: the trait's contract.
        unsafe { (self.set_fmu_state)(c, state) }
    }
    unsafe fn free_fmu_state(&self, c: *mut c_void, state: *mut *mut c_void) -> fmi2Status {
        // SAFETY: the trait's contract.
        unsafe { (self.free_fmu_state)(c, state) }
    }
    unsafe fn serialized_fmu_state_size(&self, c: *mut c_void, state: *mut c_void, size: *mut usize) -> fmi2Status {
        // SAFETY: the trait's contract.
        unsafe { (self.serialized_fmu_state_size)(c, state, size) }
    }
    unsafe fn serialize_fmu_state(
        &self,
        c: *mut c_void,
        state: *mut c_void,
        bytes: *mut u8,
        size: usize,
    ) -> fmi2Status {
        // SAFETY: the trait's contract.
        unsafe { (self.serialize_fmu_state)(c, state, bytes.cast(), size) }
    }
    unsafe fn deserialize_fmu_state(
        &self,
        c: *mut c_void,
        bytes: *const u8,
        size: usize,
        state: *mut *mut c_void,
    ) -> fmi2Status {
        // SAFETY: the trait's contract.
        unsafe { (self.deserialize_fmu_state)(c, bytes.cast(), size, state) }
    }
    unsafe fn call_well_formed(&self, host: &Host, c: *mut c_void, f: fmu::Function) -> fmi2Status {
        // SAFETY: the trait's contract.
        unsafe { crate::harness::call_well_formed2(self, host, c, f) }
    }
}

impl Api for Exports3 {
    type Function = fmu::fmi3::Function;
    type Status = fmi3Status;
    const VERSION: FmiVersion = FmiVersion::Fmi3;
    const OK: fmi3Status = fmi3Status::fmi3OK;
    const ERROR: fmi3Status = fmi3Status::fmi3Error;
    const DESERIALIZE_NAME: &'static str = "fmi3DeserializeFMUState";
    const TOKEN_NAME: &'static str = "instantiationToken";
    const FREE_INSTANCE: fmu::fmi3::Function = fmu::fmi3::Function::FreeInstance;

    fn description(&self) -> &'static Description {
        self.description
    }
    fn functions(&self) -> &'static [fmu::fmi3::Function] {
        fmu::fmi3::Function::ALL
    }
    fn name(f: fmu::fmi3::Function) -> &'static str {
        f.name()
    }
    unsafe fn state_of(&self, c: *mut c_void) -> Option<State> {
        // SAFETY: the trait's contract.
        unsafe { (self.state_of)(c) }
    }
    unsafe fn instantiate(
        &self,
        host: &Host,
        name: *const c_char,
        token: *const c_char,
        logger: bool,
        logging_on: bool,
    ) -> *mut c_void {
        // the environment tells the recorder which instance logged (FMI 3.0 passes no name)
        // SAFETY: NULL or a C string (the trait's contract).
        let environment = host.environment3(&unsafe { crate::host::lossy(name) });
        let log_message = if logger { crate::host::recording_log_message() } else { None };
        // SAFETY: the trait's contract; the environment lives as long as the host.
        unsafe {
            (self.instantiate_co_simulation)(
                name,
                token,
                ptr::null(),
                fmi3False,
                logging_on as fmi3Boolean,
                fmi3False,
                fmi3False,
                ptr::null(),
                0,
                environment,
                log_message,
                None,
            )
        }
    }
    unsafe fn free_instance(&self, c: *mut c_void) {
        // SAFETY: the trait's contract.
        unsafe { (self.free_instance)(c) }
    }
    unsafe fn set_debug_logging(
        &self,
        c: *mut c_void,
        on: bool,
        n: usize,
        categories: *const *const c_char,
    ) -> fmi3Status {
        // SAFETY: the trait's contract.
        unsafe { (self.set_debug_logging)(c, on as fmi3Boolean, n, categories) }
    }
    unsafe fn enter_initialization(
        &self,
        c: *mut c_void,
        tolerance_defined: bool,
        tolerance: f64,
        start: f64,
        stop_defined: bool,
        stop: f64,
    ) -> fmi3Status {
        let (tol_defined, tol, stop_time) = (tolerance_defined as fmi3Boolean, tolerance, stop);
        let stop_defined = stop_defined as fmi3Boolean;
        // SAFETY: the trait's contract.
        unsafe { (self.enter_initialization_mode)(c, tol_defined, tol, start, stop_defined, stop_time) }
    }
    unsafe fn exit_initialization_mode(&self, c: *mut c_void) -> fmi3Status {
        // SAFETY: the trait's contract.
        unsafe { (self.exit_initialization_mode)(c) }
    }
    unsafe fn terminate(&self, c: *mut c_void) -> fmi3Status {
        // SAFETY: the trait's contract.
        unsafe { (self.terminate)(c) }
    }
    unsafe fn reset(&self, c: *mut c_void) -> fmi3Status {
        // SAFETY: the trait's contract.
        unsafe { (self.reset)(c) }
    }
    unsafe fn do_step(&self, c: *mut c_void, t: f64, h: f64, no_set_prior: bool) -> fmi3Status {
        let (mut event, mut terminate, mut early, mut reached) = (2u8, 2u8, 2u8, f64::NAN);
        // SAFETY: the trait's contract; the four outputs are locals.
        let s = unsafe {
            (self.do_step)(c, t, h, no_set_prior as fmi3Boolean, &mut event, &mut terminate, &mut early, &mut reached)
        };
        if matches!(s, fmi3Status::fmi3OK | fmi3Status::fmi3Warning) {
            // no Event Mode, no early return, never a request to stop, and the step's end
            assert_eq!((event, terminate, early), (0, 0, 0), "fmi3DoStep's flags");
            // SAFETY: as above.
            let (_, now) = unsafe { self.time(c) };
            assert_eq!(reached.to_bits(), now.to_bits(), "lastSuccessfulTime is the instance's time");
        }
        s
    }
    unsafe fn time(&self, c: *mut c_void) -> (fmi3Status, f64) {
        let mut t = f64::NAN;
        let vr = self.description.time.value_reference;
        // SAFETY: the trait's contract; one value reference, one value.
        let s = unsafe { (self.get_float64)(c, &vr, 1, &mut t, 1) };
        (s, t)
    }
    unsafe fn get_real(&self, c: *mut c_void, vr: *const u32, n: usize, value: *mut f64) -> fmi3Status {
        // SAFETY: the trait's contract.
        unsafe { (self.get_float64)(c, vr, n, value, n) }
    }
    unsafe fn get_integer(&self, c: *mut c_void, vr: *const u32, n: usize, value: *mut i32) -> fmi3Status {
        // SAFETY: the trait's contract.
        unsafe { (self.get_int32)(c, vr, n, value, n) }
    }
    unsafe fn get_boolean(&self, c: *mut c_void, vr: *const u32, n: usize, value: *mut c_int) -> fmi3Status {
        let mut bytes = vec![7u8; n];
        // SAFETY: the trait's contract; the bytes are NULL where `value` is.
        let s = unsafe { (self.get_boolean)(c, vr, n, nul_or(value.is_null(), bytes.as_mut_ptr()), n) };
        if !value.is_null() {
            for (k, b) in bytes.iter().enumerate() {
                // SAFETY: `value` holds `n` elements (the trait's contract).
                unsafe { *value.add(k) = *b as c_int };
            }
        }
        s
    }
    unsafe fn get_string(&self, c: *mut c_void, vr: *const u32, n: usize, value: *mut *const c_char) -> fmi3Status {
        // SAFETY: the trait's contract.
        unsafe { (self.get_string)(c, vr, n, value, n) }
    }
    unsafe fn set_real(&self, c: *mut c_void, vr: *const u32, n: usize, value: *const f64) -> fmi3Status {
        // SAFETY: the trait's contract.
        unsafe { (self.set_float64)(c, vr, n, value, n) }
    }
    unsafe fn set_integer(&self, c: *mut c_void, vr: *const u32, n: usize, value: *const i32) -> fmi3Status {
        // SAFETY: the trait's contract.
        unsafe { (self.set_int32)(c, vr, n, value, n) }
    }
    unsafe fn set_boolean(&self, c: *mut c_void, vr: *const u32, n: usize, value: *const c_int) -> fmi3Status {
        // SAFETY: the trait's contract: `value` is NULL or holds `n` elements.
        let bytes: Vec<u8> = (0..n).map(|k| if value.is_null() { 0 } else { unsafe { *value.add(k) as u8 } }).collect();
        let p = if value.is_null() { ptr::null() } else { bytes.as_ptr() };
        // SAFETY: the trait's contract.
        unsafe { (self.set_boolean)(c, vr, n, p, n) }
    }
    unsafe fn set_string(&self, c: *mut c_void, vr: *const u32, n: usize, value: *const *const c_char) -> fmi3Status {
        // SAFETY: the trait's contract.
        unsafe { (self.set_string)(c, vr, n, value, n) }
    }
    unsafe fn get_fmu_state(&self, c: *mut c_void, state: *mut *mut c_void) -> fmi3Status {
        // SAFETY: the trait's contract.
        unsafe { (self.get_fmu_state)(c, state) }
    }
    unsafe fn set_fmu_state(&self, c: *mut c_void, state: *mut c_void) -> fmi3Status {
        // SAFETY: the trait's contract.
        unsafe { (self.set_fmu_state)(c, state) }
    }
    unsafe fn free_fmu_state(&self, c: *mut c_void, state: *mut *mut c_void) -> fmi3Status {
        // SAFETY: the trait's contract.
        unsafe { (self.free_fmu_state)(c, state) }
    }
    unsafe fn serialized_fmu_state_size(&self, c: *mut c_void, state: *mut c_void, size: *mut usize) -> fmi3Status {
        // SAFETY: the trait's contract.
        unsafe { (self.serialized_fmu_state_size)(c, state, size) }
    }
    unsafe fn serialize_fmu_state(
        &self,
        c: *mut c_void,
        state: *mut c_void,
        bytes: *mut u8,
        size: usize,
    ) -> fmi3Status {
        // SAFETY: the trait's contract.
        unsafe { (self.serialize_fmu_state)(c, state, bytes, size) }
    }
    unsafe fn deserialize_fmu_state(
        &self,
        c: *mut c_void,
        bytes: *const u8,
        size: usize,
        state: *mut *mut c_void,
    ) -> fmi3Status {
        // SAFETY: the trait's contract.
        unsafe { (self.deserialize_fmu_state)(c, bytes, size, state) }
    }
    unsafe fn call_well_formed(&self, host: &Host, c: *mut c_void, f: fmu::fmi3::Function) -> fmi3Status {
        // SAFETY: the trait's contract.
        unsafe { crate::harness3::call_well_formed3(self, host, c, f) }
    }
}

/// Builds [`Exports`] from the FMI 2.0 functions `fmu::export_fmu!` defines in a module:
/// `exports!(plant_fmu)`, or `exports!(self)` where the model was exported in scope.
#[macro_export]
macro_rules! exports {
    ($($path:ident)::+) => {
        $crate::fmu::fmi2_functions! { callback = [$crate::__exports_value] context = [$($path)::+] }
    };
}

#[doc(hidden)]
#[macro_export]
macro_rules! __exports_value {
    (
        context { $($path:ident)::+ }
        global { $($g_name:ident $g_api:ident ($($g_arg:tt)*) -> $g_return:ty;)* }
        instance { $($variant:ident $i_name:ident $i_api:ident ($($i_arg:tt)*) -> $i_return:ty;)* }
    ) => {{
        #[allow(unused_imports)]
        use $($path)::+::*;
        $crate::Exports {
            description: fmu_description(),
            state_of: fmu_state_of,
            $($g_api: $g_name,)*
            $($i_api: $i_name,)*
        }
    }};
}

/// Builds [`Exports3`] from the FMI 3.0 functions `fmu::export_fmu!` defines in a module:
/// `exports3!(plant_fmu)`.
#[macro_export]
macro_rules! exports3 {
    ($($path:ident)::+) => {
        $crate::fmu::fmi3_functions! { callback = [$crate::__exports3_value] context = [$($path)::+] }
    };
}

#[doc(hidden)]
#[macro_export]
macro_rules! __exports3_value {
    (
        context { $($path:ident)::+ }
        global { $($g_name:ident $g_api:ident ($($g_arg:tt)*) -> $g_return:ty;)* }
        instance { $($variant:ident $i_name:ident $i_api:ident ($($i_arg:tt)*) -> $i_return:ty;)* }
        refused { $($r_variant:ident $r_name:ident $r_api:ident ($($r_arg:tt)*) -> $r_return:ty;)* }
    ) => {{
        #[allow(unused_imports)]
        use $($path)::+::*;
        $crate::Exports3 {
            description: fmu_description(),
            state_of: fmu3_state_of,
            $($g_api: $g_name,)*
            $($i_api: $i_name,)*
            $($r_api: $r_name,)*
        }
    }};
}
