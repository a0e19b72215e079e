//! One FMU's exports with a host, and call helpers on its instances, for either standard
//! ([`Api`]): the helpers return the standard's own status type.

use std::ffi::{CStr, CString};
use std::os::raw::{c_char, c_int, c_void};
use std::ptr;

use model_description::{Causality, ModelInfo, Value, ValueType};

use fmu::ffi::*;
use fmu::{Function, State};

use crate::api::{Api, StatusCode};
use crate::host::{install_panic_recorder, Host};
use crate::Exports;

/// One FMU's exports (FMI 2.0's [`Exports`] unless said otherwise) and a host.
pub struct Harness<A: Api = Exports> {
    pub x: A,
    pub host: Host,
}

/// Asserts that a call returned its standard's OK.
pub fn ok<S: StatusCode>(s: S) {
    assert_eq!(s.code(), fmu::Status::Ok, "status {s:?}");
}

impl<A: Api> Harness<A> {
    pub fn new(x: A) -> Self {
        install_panic_recorder();
        Harness { x, host: Host::new() }
    }

    pub fn info(&self) -> &'static ModelInfo {
        &self.x.description().info
    }

    /// The GUID (FMI 2.0) or instantiationToken (FMI 3.0) this FMU expects.
    pub fn guid(&self) -> &'static str {
        self.x.token()
    }

    /// Value reference of a variable by name (panics if there is none).
    pub fn vr(&self, name: &str) -> u32 {
        self.info()
            .variable_by_name(name)
            .unwrap_or_else(|| panic!("{} has no variable {name}", self.info().model_name))
            .value_reference
    }

    /// A Co-Simulation instance with the given name and token (the host's logger, debug
    /// logging `logging_on`); NULL on refusal.
    ///
    /// # Safety
    /// Calls into the FMU (the returned instance must be freed once).
    pub unsafe fn instantiate_token(&self, name: &str, token: &str, logging_on: bool) -> *mut c_void {
        let name = CString::new(name).unwrap();
        let token = CString::new(token).unwrap();
        // SAFETY: valid strings and callbacks that outlive the call (the host lives as long
        // as the harness).
        unsafe { self.x.instantiate(&self.host, name.as_ptr(), token.as_ptr(), true, logging_on) }
    }

    /// A new Co-Simulation instance with logging on (panics on refusal).
    pub fn instantiate(&self, name: &str) -> Instance<'_, A> {
        // SAFETY: the instance is owned by the returned wrapper, which frees it once.
        let c = unsafe { self.instantiate_token(name, self.guid(), true) };
        assert!(!c.is_null(), "instantiation refused: {:?}", self.host.take());
        Instance { h: self, c, freed: false }
    }

    /// A new instance, set up, initialized with the start values and ready to step at `start`.
    pub fn initialized(&self, name: &str, start: f64) -> Instance<'_, A> {
        let i = self.instantiate(name);
        i.init(start, &[]);
        i
    }

    /// Calls `f` with well-formed arguments (see [`Api::call_well_formed`]).
    ///
    /// # Safety
    /// `c` must be NULL or an instance of this FMU (live or freed).
    pub unsafe fn call_well_formed(&self, c: *mut c_void, f: A::Function) -> A::Status {
        // SAFETY: the caller's contract.
        unsafe { self.x.call_well_formed(&self.host, c, f) }
    }
}

impl Harness<Exports> {
    /// fmi2Instantiate with the given strings; NULL on refusal.
    ///
    /// # Safety
    /// Calls into the FMU (the returned instance must be freed once).
    pub unsafe fn instantiate_raw(&self, name: &str, fmu_type: c_int, guid: &str, logging_on: bool) -> fmi2Component {
        let name = CString::new(name).unwrap();
        let guid = CString::new(guid).unwrap();
        // SAFETY: valid strings and callbacks that outlive the call (the host lives as long
        // as the harness).
        unsafe {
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
    }
}

/// fmi2 functions called with well-formed arguments (one readable variable of each type, a
/// settable input at its start value, `n = 0` where nothing fits, a step at t = 0); returns
/// the status (FreeInstance returns OK). Used to probe the state machine.
///
/// # Safety
/// `c` must be NULL or an instance of this FMU (live or freed).
pub(crate) unsafe fn call_well_formed2(x: &Exports, host: &Host, c: fmi2Component, f: Function) -> fmi2Status {
    let _ = host;
    let info = &x.description.info;
    let readable = |ty| info.variables.iter().find(|v| v.value_type == ty).map(|v| v.value_reference);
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
    let real_input = info.variables.iter().find(|v| v.value_type == ValueType::Real && v.causality == Causality::Input);
    // SAFETY: `c` is NULL or an instance of this FMU (the caller's contract); every
    // array argument points to a local of the announced length or is NULL with n = 0.
    unsafe {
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
            Function::SetReal => match real_input.map(|v| (v.value_reference, v.start.clone())) {
                Some((vr, Some(Value::Real(s)))) => (x.set_real)(c, &vr, 1, &s),
                _ => (x.set_real)(c, ptr::null(), 0, ptr::null()),
            },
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
pub struct Instance<'h, A: Api = Exports> {
    pub h: &'h Harness<A>,
    pub c: *mut c_void,
    freed: bool,
}

// SAFETY: an instance may be moved to another thread (both standards allow calls from any
// thread as long as calls on one instance do not overlap, and `&Instance` is not Sync).
unsafe impl<A: Api> Send for Instance<'_, A> {}

impl<A: Api> Drop for Instance<'_, A> {
    fn drop(&mut self) {
        if !self.freed {
            // SAFETY: `self.c` is a live instance of this FMU, freed only here or by `free`.
            unsafe { self.h.x.free_instance(self.c) };
        }
    }
}

// Every helper below calls into a live instance of this FMU (`self.c`, freed only by
// `free` or on drop) with pointer arguments to locals of the announced length.
impl<'h, A: Api> Instance<'h, A> {
    /// Wraps a component returned by an instantiate function (takes ownership).
    ///
    /// # Safety
    /// `c` must be a live instance of the harness's FMU that nothing else frees.
    pub unsafe fn from_raw(h: &'h Harness<A>, c: *mut c_void) -> Self {
        Instance { h, c, freed: false }
    }

    pub fn free(mut self) {
        // SAFETY: see above.
        unsafe { self.h.x.free_instance(self.c) };
        self.freed = true;
    }

    pub fn state(&self) -> Option<State> {
        // SAFETY: see above.
        unsafe { self.h.x.state_of(self.c) }
    }

    /// Into Initialization Mode at `start` (FMI 2.0: fmi2SetupExperiment and
    /// fmi2EnterInitializationMode; FMI 3.0: fmi3EnterInitializationMode).
    pub fn enter_at(&self, start: f64, stop: Option<f64>) -> A::Status {
        // SAFETY: see above.
        unsafe { self.h.x.enter_initialization(self.c, false, 0.0, start, stop.is_some(), stop.unwrap_or(0.0)) }
    }

    pub fn exit(&self) -> A::Status {
        // SAFETY: see above.
        unsafe { self.h.x.exit_initialization_mode(self.c) }
    }

    /// Sets `parameters` (in Instantiated), enters initialization mode at `start` and
    /// exits it; panics with the log if any call fails.
    pub fn init(&self, start: f64, parameters: &[(u32, Value)]) {
        for (vr, v) in parameters {
            let s = self.set_value(*vr, v);
            assert_eq!(s, A::OK, "setting {} = {v:?}: {:?}", self.name_of(*vr), self.h.host.take());
        }
        ok(self.enter_at(start, None));
        let s = self.exit();
        assert_eq!(s, A::OK, "exiting initialization mode: {:?}", self.h.host.take());
    }

    pub fn terminate(&self) -> A::Status {
        // SAFETY: see above.
        unsafe { self.h.x.terminate(self.c) }
    }

    pub fn reset(&self) -> A::Status {
        // SAFETY: see above.
        unsafe { self.h.x.reset(self.c) }
    }

    pub fn do_step(&self, t: f64, h: f64) -> A::Status {
        // SAFETY: see above.
        unsafe { self.h.x.do_step(self.c, t, h, true) }
    }

    pub(crate) fn name_of(&self, vr: u32) -> &'static str {
        self.h.info().variable(vr).map(|v| v.name.as_str()).unwrap_or("?")
    }

    pub fn get_real(&self, vr: u32) -> (A::Status, f64) {
        let mut v = 0.0;
        // SAFETY: see above.
        let s = unsafe { self.h.x.get_real(self.c, &vr, 1, &mut v) };
        (s, v)
    }

    pub fn real(&self, vr: u32) -> f64 {
        let (s, v) = self.get_real(vr);
        assert_eq!(s, A::OK, "getting {}: {:?}", self.name_of(vr), self.h.host.take());
        v
    }

    pub fn integer(&self, vr: u32) -> i32 {
        let mut v = 0;
        // SAFETY: see above.
        ok(unsafe { self.h.x.get_integer(self.c, &vr, 1, &mut v) });
        v
    }

    pub fn boolean(&self, vr: u32) -> bool {
        let mut v: c_int = 0;
        // SAFETY: see above.
        ok(unsafe { self.h.x.get_boolean(self.c, &vr, 1, &mut v) });
        v != 0
    }

    pub fn set_real(&self, vr: u32, v: f64) -> A::Status {
        // SAFETY: see above.
        unsafe { self.h.x.set_real(self.c, &vr, 1, &v) }
    }

    pub fn set_integer(&self, vr: u32, v: i32) -> A::Status {
        // SAFETY: see above.
        unsafe { self.h.x.set_integer(self.c, &vr, 1, &v) }
    }

    pub fn set_boolean(&self, vr: u32, v: bool) -> A::Status {
        let b = v as c_int;
        // SAFETY: see above.
        unsafe { self.h.x.set_boolean(self.c, &vr, 1, &b) }
    }

    pub fn set_value(&self, vr: u32, v: &Value) -> A::Status {
        match v {
            Value::Real(x) => self.set_real(vr, *x),
            Value::Integer(i) => self.set_integer(vr, *i),
            Value::Boolean(b) => self.set_boolean(vr, *b),
            Value::String(s) => {
                let s = CString::new(s.as_str()).unwrap();
                let p = s.as_ptr();
                // SAFETY: see above.
                unsafe { self.h.x.set_string(self.c, &vr, 1, &p) }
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
                    let mut p: *const c_char = ptr::null();
                    // SAFETY: see above.
                    ok(unsafe { self.h.x.get_string(self.c, &vr, 1, &mut p) });
                    // SAFETY: the get returned OK, so `p` is a string the FMU keeps until the next call.
                    let bytes = unsafe { CStr::from_ptr(p) }.to_bytes();
                    bytes.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, b| (h ^ *b as u64).wrapping_mul(0x100_0000_01b3))
                }
            });
        }
        out
    }

    pub fn get_fmu_state(&self) -> *mut c_void {
        let mut s: *mut c_void = ptr::null_mut();
        // SAFETY: see above.
        ok(unsafe { self.h.x.get_fmu_state(self.c, &mut s) });
        assert!(!s.is_null());
        s
    }

    // An FMU state is an opaque handle: the layer only compares it with the states it
    // handed out and never dereferences one it does not own.
    #[allow(clippy::not_unsafe_ptr_arg_deref)]
    pub fn set_fmu_state(&self, s: *mut c_void) -> A::Status {
        // SAFETY: see above.
        unsafe { self.h.x.set_fmu_state(self.c, s) }
    }

    pub fn free_fmu_state(&self, s: &mut *mut c_void) -> A::Status {
        // SAFETY: see above.
        unsafe { self.h.x.free_fmu_state(self.c, s) }
    }

    #[allow(clippy::not_unsafe_ptr_arg_deref)]
    pub fn serialize(&self, s: *mut c_void) -> Vec<u8> {
        let mut size = 0usize;
        // SAFETY: see above.
        ok(unsafe { self.h.x.serialized_fmu_state_size(self.c, s, &mut size) });
        let mut buffer = vec![0u8; size];
        // SAFETY: see above.
        ok(unsafe { self.h.x.serialize_fmu_state(self.c, s, buffer.as_mut_ptr(), size) });
        buffer
    }

    /// Deserializes into a new state of this instance.
    pub fn deserialize(&self, bytes: &[u8]) -> Result<*mut c_void, A::Status> {
        let mut s: *mut c_void = ptr::null_mut();
        // SAFETY: see above.
        let status = unsafe { self.h.x.deserialize_fmu_state(self.c, bytes.as_ptr(), bytes.len(), &mut s) };
        if status == A::OK {
            assert!(!s.is_null());
            Ok(s)
        } else {
            assert!(s.is_null(), "a refused buffer must not produce a state");
            Err(status)
        }
    }

    /// The instance's time: what fmi2GetRealStatus(fmi2LastSuccessfulTime) reports, or
    /// FMI 3.0's independent variable.
    pub fn last_successful_time(&self) -> f64 {
        // SAFETY: see above.
        let (s, t) = unsafe { self.h.x.time(self.c) };
        ok(s);
        t
    }
}

impl Instance<'_, Exports> {
    pub fn setup(&self, start: f64, stop: Option<f64>) -> fmi2Status {
        // SAFETY: a live instance of this FMU.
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
        // SAFETY: a live instance of this FMU.
        unsafe { (self.h.x.enter_initialization_mode)(self.c) }
    }
}
