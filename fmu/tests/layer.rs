//! The export layer driven through its C entry points with a small model: the state
//! machine (every function in every state), argument checks, logging, panic guard,
//! FMU state and independence of instances.

use std::ffi::{CStr, CString};
use std::os::raw::c_int;
use std::ptr;

use fmu::ffi::*;
use fmu::{Function, State};
use fmu_testing::{standard_table, Harness, LogRecord};

mod common;
use common::*;

/// The shared harness of `fmu_testing`, with the helpers these tests were written with.
struct Host(Harness);

impl Host {
    fn new() -> Self {
        Host(Harness::new(fmu_testing::exports!(common)))
    }

    fn instantiate_with(&self, name: &str, fmu_type: c_int, guid: &str) -> fmi2Component {
        // SAFETY: the components are instances of the Toy FMU this test made (or NULL); every array argument points to a local of the announced length.
        unsafe { self.0.instantiate_raw(name, fmu_type, guid, true) }
    }

    fn instantiate(&self) -> fmi2Component {
        let c = self.instantiate_with("toy", fmi2CoSimulation, &fmu_description().guid);
        assert!(!c.is_null());
        c
    }

    fn functions(&self) -> *const fmi2CallbackFunctions {
        self.0.host.functions()
    }

    fn take(&self) -> Vec<LogRecord> {
        self.0.host.take()
    }

    fn logged(&self, needle: &str) -> bool {
        self.0.host.logged(needle)
    }
}

fn ok(s: fmi2Status) {
    assert_eq!(s, fmi2Status::fmi2OK);
}

unsafe fn get_real(c: fmi2Component, vr: u32) -> (fmi2Status, f64) {
    let mut v = 0.0;
    let s = fmi2GetReal(c, &vr, 1, &mut v);
    (s, v)
}

unsafe fn set_real(c: fmi2Component, vr: u32, v: f64) -> fmi2Status {
    fmi2SetReal(c, &vr, 1, &v)
}

unsafe fn initialized(host: &Host) -> fmi2Component {
    let c = host.instantiate();
    ok(fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0));
    ok(fmi2EnterInitializationMode(c));
    ok(fmi2ExitInitializationMode(c));
    c
}

/// Drives a fresh instance into `state`; `None` for states synchronous stepping never enters.
unsafe fn instance_in(host: &Host, state: State) -> Option<fmi2Component> {
    let c = host.instantiate();
    match state {
        State::Instantiated => {}
        State::InitializationMode => {
            ok(fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0));
            ok(fmi2EnterInitializationMode(c));
        }
        State::StepComplete | State::Terminated | State::Error => {
            ok(fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0));
            ok(fmi2EnterInitializationMode(c));
            if state == State::Error {
                ok(set_real(c, FAIL_AT, 0.0));
            }
            ok(fmi2ExitInitializationMode(c));
            if state == State::Terminated {
                ok(fmi2Terminate(c));
            }
            if state == State::Error {
                assert_eq!(fmi2DoStep(c, 0.0, 0.1, fmi2True), fmi2Status::fmi2Error);
            }
        }
        _ => {
            fmi2FreeInstance(c);
            return None;
        }
    }
    assert_eq!(fmu::api::state_of::<Toy>(c), Some(state));
    host.take();
    Some(c)
}

#[test]
fn state_table_matches_the_standard() {
    for &f in Function::ALL {
        let expected = standard_table(f);
        for (i, state) in State::ALL.iter().enumerate() {
            assert_eq!(f.allowed_in(*state), expected[i] == 1, "{} in {:?}", f.name(), state);
        }
    }
}

#[test]
fn every_function_in_every_reachable_state() {
    let host = Host::new();
    let mut checked = 0;
    for state in State::ALL {
        for &f in Function::ALL {
            // SAFETY: the components are instances of the Toy FMU this test made (or NULL); every array argument points to a local of the announced length.
            let Some(c) = (unsafe { instance_in(&host, state) }) else { continue };
            let status = unsafe { host.0.call_well_formed(c, f) };
            let messages = host.take();
            let illegal =
                messages.iter().any(|r| r.message.contains("illegal call sequence") && r.message.contains(f.name()));
            if f.allowed_in(state) {
                assert!(!illegal, "{} refused in {state:?}: {messages:?}", f.name());
            } else {
                assert_eq!(status, fmi2Status::fmi2Error, "{} in {state:?}", f.name());
                assert!(illegal, "{} in {state:?} logged {messages:?}", f.name());
                assert_eq!(
                    // SAFETY: the components are instances of the Toy FMU this test made (or NULL); every array argument points to a local of the announced length.
                    unsafe { fmu::api::state_of::<Toy>(c) },
                    Some(state),
                    "an illegal call must not change the state"
                );
            }
            if f != Function::FreeInstance {
                // SAFETY: the components are instances of the Toy FMU this test made (or NULL); every array argument points to a local of the announced length.
                unsafe { fmi2FreeInstance(c) };
            }
            checked += 1;
        }
    }
    assert_eq!(checked, 5 * Function::ALL.len(), "five states are reachable synchronously");
}

#[test]
fn instantiate_refuses_bad_arguments_with_a_reason() {
    let host = Host::new();
    let guid = fmu_description().guid.clone();
    assert!(host.instantiate_with("a", fmi2CoSimulation, "{00000000-0000-0000-0000-000000000000}").is_null());
    assert!(host.logged("does not match this FMU's GUID"));
    assert!(host.instantiate_with("a", fmi2ModelExchange, &guid).is_null());
    assert!(host.logged("Co-Simulation FMU only"));
    assert!(host.instantiate_with("a", 7, &guid).is_null());
    assert!(host.logged("fmuType 7"));
    assert!(host.instantiate_with("", fmi2CoSimulation, &guid).is_null());
    assert!(host.logged("instance name"));
    let g = CString::new(guid).unwrap();
    // SAFETY: the components are instances of the Toy FMU this test made (or NULL); every array argument points to a local of the announced length.
    let c = unsafe { fmi2Instantiate(ptr::null(), fmi2CoSimulation, g.as_ptr(), ptr::null(), host.functions(), 0, 0) };
    assert!(c.is_null());
    assert!(host.logged("instance name"));
    let c =
        // SAFETY: the components are instances of the Toy FMU this test made (or NULL); every array argument points to a local of the announced length.
        unsafe { fmi2Instantiate(c"n".as_ptr(), fmi2CoSimulation, ptr::null(), ptr::null(), host.functions(), 0, 0) };
    assert!(c.is_null());
    assert!(host.logged("GUID is NULL"));
    // SAFETY: the components are instances of the Toy FMU this test made (or NULL); every array argument points to a local of the announced length.
    let c = unsafe { fmi2Instantiate(c"n".as_ptr(), fmi2CoSimulation, g.as_ptr(), ptr::null(), ptr::null(), 0, 0) };
    assert!(c.is_null());
}

#[test]
fn platform_and_version() {
    // SAFETY: the components are instances of the Toy FMU this test made (or NULL); every array argument points to a local of the announced length.
    unsafe {
        assert_eq!(CStr::from_ptr(fmi2GetTypesPlatform()).to_str().unwrap(), "default");
        assert_eq!(CStr::from_ptr(fmi2GetVersion()).to_str().unwrap(), "2.0");
    }
}

#[test]
fn refused_values_name_the_variable_and_change_nothing() {
    let host = Host::new();
    // SAFETY: the components are instances of the Toy FMU this test made (or NULL); every array argument points to a local of the announced length.
    unsafe {
        let c = host.instantiate();
        assert_eq!(set_real(c, 99, 1.0), fmi2Status::fmi2Error);
        assert!(host.logged("unknown value reference 99"));
        assert_eq!(fmi2SetInteger(c, &GAIN, 1, &1), fmi2Status::fmi2Error);
        assert!(host.logged("gain of type Real, not Integer"));
        assert_eq!(set_real(c, GAIN, f64::NAN), fmi2Status::fmi2Error);
        assert!(host.logged("gain = NaN"));
        assert_eq!(set_real(c, GAIN, f64::INFINITY), fmi2Status::fmi2Error);
        assert!(host.logged("gain = inf"));
        assert_eq!(set_real(c, GAIN, 11.0), fmi2Status::fmi2Error);
        assert!(host.logged("gain = 11 is outside the allowed range [0, 10]"));
        assert_eq!(fmi2SetInteger(c, &VERSION, 1, &2), fmi2Status::fmi2Error);
        assert!(host.logged("toy.version"));
        assert_eq!(set_real(c, Y, 1.0), fmi2Status::fmi2Error, "outputs cannot be set");
        assert!(host.logged("y ("));
        // a batch with one bad element changes none of them
        assert_eq!(fmi2SetReal(c, [GAIN, U].as_ptr(), 2, [3.0, f64::NAN].as_ptr()), fmi2Status::fmi2Error);
        ok(fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0));
        ok(fmi2EnterInitializationMode(c));
        assert_eq!(get_real(c, GAIN), (fmi2Status::fmi2OK, 2.0));
        // model-level validation at exit keeps the instance in initialization mode
        ok(fmi2SetInteger(c, &COUNT, 1, &7));
        assert_eq!(fmi2ExitInitializationMode(c), fmi2Status::fmi2Error);
        assert!(host.logged("count = 7"));
        assert_eq!(fmu::api::state_of::<Toy>(c), Some(State::InitializationMode));
        ok(fmi2SetInteger(c, &COUNT, 1, &3));
        ok(fmi2ExitInitializationMode(c));
        assert_eq!(set_real(c, GAIN, 1.0), fmi2Status::fmi2Error, "fixed parameter after initialization");
        assert!(host.logged("gain (Fixed Parameter) cannot be set in state StepComplete"));
        ok(set_real(c, U, 0.5));
        assert_eq!(set_real(c, U, f64::NAN), fmi2Status::fmi2Error);
        assert!(host.logged("u = NaN"));
        // null arrays are only fine when empty
        ok(fmi2GetReal(c, ptr::null(), 0, ptr::null_mut()));
        assert_eq!(fmi2GetReal(c, ptr::null(), 1, ptr::null_mut()), fmi2Status::fmi2Error);
        assert!(host.logged("NULL"));
        fmi2FreeInstance(c);
    }
}

#[test]
fn a_tunable_parameter_takes_effect_from_the_next_step_and_a_refused_one_changes_nothing() {
    let host = Host::new();
    // SAFETY: the components are instances of the Toy FMU this test made; every array argument points to a local of the announced length.
    unsafe {
        let c = initialized(&host);
        ok(fmi2DoStep(c, 0.0, 0.5, fmi2True));
        assert_eq!(get_real(c, Y), (fmi2Status::fmi2OK, 1.0), "gain 2 * rate 1 * u 1 * 0.5");
        ok(set_real(c, RATE, 3.0));
        assert_eq!(get_real(c, Y).1, 1.0, "no output changes before the next step");
        assert_eq!(get_real(c, RATE).1, 3.0);
        ok(fmi2DoStep(c, 0.5, 0.5, fmi2True));
        assert_eq!(get_real(c, Y).1, 4.0, "the step after the set uses rate 3");
        // declared range [0, 10] passes, the rule across parameters refuses: nothing changes,
        // in a batch with an input too
        let (vrs, values) = ([U, RATE], [5.0, 7.0]);
        assert_eq!(fmi2SetReal(c, vrs.as_ptr(), 2, values.as_ptr()), fmi2Status::fmi2Error);
        assert!(host.logged("rate = 7: allowed range [0, 6.666666666666667] with count = 3"));
        assert_eq!(fmu::api::state_of::<Toy>(c), Some(State::StepComplete), "the instance stays usable");
        assert_eq!((get_real(c, RATE).1, get_real(c, U).1), (3.0, 1.0));
        ok(fmi2DoStep(c, 1.0, 0.5, fmi2True));
        assert_eq!(get_real(c, Y).1, 7.0, "still rate 3 and u 1");
        // the same parameter twice in one refused batch keeps its first value
        let (vrs, values) = ([RATE, RATE], [1.0, 9.0]);
        assert_eq!(fmi2SetReal(c, vrs.as_ptr(), 2, values.as_ptr()), fmi2Status::fmi2Error);
        assert_eq!(get_real(c, RATE).1, 3.0);
        fmi2FreeInstance(c);
    }
}

#[test]
fn a_warning_that_reaches_the_logger_makes_do_step_return_warning() {
    let host = Host::new();
    // SAFETY: as above.
    unsafe {
        let c = initialized(&host);
        ok(fmi2DoStep(c, 0.0, 0.5, fmi2True));
        assert_eq!(fmi2DoStep(c, 0.5, 1.5, fmi2True), fmi2Status::fmi2Warning);
        assert!(host.take().iter().any(|r| r.status == fmi2Status::fmi2Warning as i32
            && r.category == "logStatusWarning"
            && r.message.contains("step longer than warnStep")));
        // with debug logging off the message does not go out, and doStep says all is well
        ok(fmi2SetDebugLogging(c, fmi2False, 0, ptr::null()));
        ok(fmi2DoStep(c, 2.0, 1.5, fmi2True));
        assert!(host.take().is_empty());
        fmi2FreeInstance(c);
    }
}

#[test]
fn do_step_checks_its_arguments() {
    let host = Host::new();
    // SAFETY: the components are instances of the Toy FMU this test made (or NULL); every array argument points to a local of the announced length.
    unsafe {
        let c = initialized(&host);
        for h in [0.0, -1e-3, f64::NAN, f64::INFINITY] {
            assert_eq!(fmi2DoStep(c, 0.0, h, fmi2True), fmi2Status::fmi2Error);
            assert!(host.logged("communicationStepSize"), "h = {h}");
        }
        assert_eq!(fmi2DoStep(c, 0.5, 1e-3, fmi2True), fmi2Status::fmi2Error);
        assert!(host.logged("does not match the instance's time 0"));
        // a master's round-off drift is tolerated
        let mut t = 0.0;
        for _ in 0..1000 {
            ok(fmi2DoStep(c, t, 0.1, fmi2True));
            t += 0.1;
            t = f64::from_bits(t.to_bits() + 1);
        }
        let mut last = 0.0;
        ok(fmi2GetRealStatus(c, fmi2LastSuccessfulTime, &mut last));
        assert!((last - 100.0).abs() < 1e-9);
        let (_, y) = get_real(c, Y);
        assert!((y - 2.0 * 100.0).abs() < 1e-9, "y = {y}");
        fmi2FreeInstance(c);

        // stopTime is enforced when defined
        let c = host.instantiate();
        ok(fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2True, 1.0));
        ok(fmi2EnterInitializationMode(c));
        ok(fmi2ExitInitializationMode(c));
        ok(fmi2DoStep(c, 0.0, 1.0, fmi2True));
        assert_eq!(fmi2DoStep(c, 1.0, 0.1, fmi2True), fmi2Status::fmi2Error);
        assert!(host.logged("stopTime"));
        fmi2FreeInstance(c);
    }
}

#[test]
fn an_output_that_would_not_be_finite_fails_the_step() {
    let host = Host::new();
    // SAFETY: the components are instances of the Toy FMU this test made (or NULL); every array argument points to a local of the announced length.
    unsafe {
        let c = host.instantiate();
        ok(set_real(c, GAIN, 10.0));
        ok(fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0));
        ok(fmi2EnterInitializationMode(c));
        ok(fmi2ExitInitializationMode(c));
        ok(set_real(c, U, 1.0));
        ok(fmi2DoStep(c, 0.0, 0.5, fmi2True));
        ok(set_real(c, U, f64::MAX));
        host.take();
        // 10 * f64::MAX * 0.5 overflows: y would be inf
        assert_eq!(fmi2DoStep(c, 0.5, 0.5, fmi2True), fmi2Status::fmi2Error);
        assert!(host.logged("would make output y = inf would not be a finite number"), "no message naming y");
        assert_eq!(fmu::api::state_of::<Toy>(c), Some(State::Error));
        let (status, y) = get_real(c, Y);
        assert_eq!(status, fmi2Status::fmi2OK);
        assert_eq!(y, 5.0, "the output slot keeps the last accepted value");
        ok(fmi2Reset(c));
        fmi2FreeInstance(c);
    }
}

#[test]
fn panic_becomes_an_error_and_reset_recovers() {
    let host = Host::new();
    // SAFETY: the components are instances of the Toy FMU this test made (or NULL); every array argument points to a local of the announced length.
    unsafe {
        let c = host.instantiate();
        ok(set_real(c, PANIC_AT, 0.002));
        ok(fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0));
        ok(fmi2EnterInitializationMode(c));
        ok(fmi2ExitInitializationMode(c));
        ok(fmi2DoStep(c, 0.0, 0.001, fmi2True));
        ok(fmi2DoStep(c, 0.001, 0.001, fmi2True));
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(|_| {}));
        let status = fmi2DoStep(c, 0.002, 0.001, fmi2True);
        std::panic::set_hook(previous);
        assert_eq!(status, fmi2Status::fmi2Error);
        assert!(host.logged("fmi2DoStep: internal error (panic: deliberate panic at t = 0.002)"));
        assert_eq!(fmu::api::state_of::<Toy>(c), Some(State::Error));
        assert_eq!(fmi2DoStep(c, 0.002, 0.001, fmi2True), fmi2Status::fmi2Error);
        assert!(host.logged("illegal call sequence"));
        // values can still be read for debugging, then reset gives a clean instance
        assert_eq!(get_real(c, Y).0, fmi2Status::fmi2OK);
        ok(fmi2Reset(c));
        assert_eq!(fmu::api::state_of::<Toy>(c), Some(State::Instantiated));
        ok(fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0));
        ok(fmi2EnterInitializationMode(c));
        ok(fmi2ExitInitializationMode(c));
        for i in 0..5 {
            ok(fmi2DoStep(c, i as f64 * 0.001, 0.001, fmi2True));
        }
        let (_, y) = get_real(c, Y);
        assert!((y - 2.0 * 0.005).abs() < 1e-15, "after reset the start values apply again: y = {y}");
        fmi2FreeInstance(c);
    }
}

#[test]
fn logging_follows_set_debug_logging() {
    let host = Host::new();
    // SAFETY: the components are instances of the Toy FMU this test made (or NULL); every array argument points to a local of the announced length.
    unsafe {
        let c = initialized(&host);
        ok(fmi2DoStep(c, 0.0, 0.001, fmi2True));
        assert!(host.logged("stepped"), "loggingOn=true at instantiation logs events");
        ok(fmi2SetDebugLogging(c, fmi2False, 0, ptr::null()));
        ok(fmi2DoStep(c, 0.001, 0.001, fmi2True));
        assert!(!host.logged("stepped"));
        ok(fmi2SetDebugLogging(c, fmi2True, 1, [c"logStatusWarning".as_ptr()].as_ptr()));
        ok(fmi2DoStep(c, 0.002, 0.001, fmi2True));
        assert!(!host.logged("stepped"), "only warnings enabled");
        ok(fmi2SetDebugLogging(c, fmi2True, 1, [c"logEvents".as_ptr()].as_ptr()));
        ok(fmi2DoStep(c, 0.003, 0.001, fmi2True));
        let messages = host.take();
        assert!(messages.iter().any(|r| r.status == fmi2Status::fmi2OK as c_int
            && r.category == "logEvents"
            && r.message == "stepped"
            && r.format == "%s"));
        assert_eq!(fmi2SetDebugLogging(c, fmi2True, 1, [c"logNoSuchThing".as_ptr()].as_ptr()), fmi2Status::fmi2Error);
        assert!(host.logged("unknown log category \"logNoSuchThing\""));
        // errors always reach the logger, and a % in a message is not a format directive
        ok(fmi2SetDebugLogging(c, fmi2False, 0, ptr::null()));
        assert_eq!(fmi2SetReal(c, &U, 1, &f64::NAN), fmi2Status::fmi2Error);
        assert!(host.logged("u = NaN"));
        fmi2FreeInstance(c);
    }
}

#[test]
fn fmu_state_round_trips_and_refuses_foreign_buffers() {
    let host = Host::new();
    // SAFETY: the components are instances of the Toy FMU this test made (or NULL); every array argument points to a local of the announced length.
    unsafe {
        let c = initialized(&host);
        for i in 0..10 {
            ok(fmi2DoStep(c, i as f64 * 0.01, 0.01, fmi2True));
        }
        let mut state: fmi2FMUstate = ptr::null_mut();
        ok(fmi2GetFMUstate(c, &mut state));
        let mut size = 0;
        ok(fmi2SerializedFMUstateSize(c, state, &mut size));
        let mut buffer = vec![0 as fmi2Byte; size];
        assert_eq!(fmi2SerializeFMUstate(c, state, buffer.as_mut_ptr(), size - 1), fmi2Status::fmi2Error);
        assert!(host.logged("too small"));
        ok(fmi2SerializeFMUstate(c, state, buffer.as_mut_ptr(), size));
        for i in 10..20 {
            ok(fmi2DoStep(c, i as f64 * 0.01, 0.01, fmi2True));
        }
        let (_, y_continued) = get_real(c, Y);
        // restore in place and continue: bitwise the same
        ok(fmi2SetFMUstate(c, state));
        for i in 10..20 {
            ok(fmi2DoStep(c, i as f64 * 0.01, 0.01, fmi2True));
        }
        assert_eq!(get_real(c, Y).1.to_bits(), y_continued.to_bits());
        // deserialize into a second instance and continue there
        let other = initialized(&host);
        let mut restored: fmi2FMUstate = ptr::null_mut();
        ok(fmi2DeSerializeFMUstate(other, buffer.as_ptr(), size, &mut restored));
        ok(fmi2SetFMUstate(other, restored));
        for i in 10..20 {
            ok(fmi2DoStep(other, i as f64 * 0.01, 0.01, fmi2True));
        }
        assert_eq!(get_real(other, Y).1.to_bits(), y_continued.to_bits());
        // a state of another instance is refused without being read
        assert_eq!(fmi2SetFMUstate(c, restored), fmi2Status::fmi2Error);
        assert!(host.logged("not created by this instance"));
        // truncated and corrupted buffers are refused
        let mut junk: fmi2FMUstate = ptr::null_mut();
        assert_eq!(fmi2DeSerializeFMUstate(c, buffer.as_ptr(), size / 2, &mut junk), fmi2Status::fmi2Error);
        assert!(host.logged("truncated"));
        let mut corrupted = buffer.clone();
        corrupted[size - 10] ^= 1;
        assert_eq!(fmi2DeSerializeFMUstate(c, corrupted.as_ptr(), size, &mut junk), fmi2Status::fmi2Error);
        assert!(host.logged("checksum"));
        assert!(junk.is_null());
        ok(fmi2FreeFMUstate(c, &mut state));
        assert!(state.is_null());
        assert_eq!(fmi2SetFMUstate(c, restored), fmi2Status::fmi2Error);
        ok(fmi2FreeFMUstate(other, &mut restored));
        fmi2FreeInstance(other);
        fmi2FreeInstance(c);
    }
}

#[test]
fn instances_are_independent() {
    let host = Host::new();
    // SAFETY: the components are instances of the Toy FMU this test made (or NULL); every array argument points to a local of the announced length.
    unsafe {
        let a = initialized(&host);
        let b = host.instantiate();
        ok(set_real(b, GAIN, 5.0));
        ok(fmi2SetupExperiment(b, fmi2False, 0.0, 0.0, fmi2False, 0.0));
        ok(fmi2EnterInitializationMode(b));
        ok(fmi2ExitInitializationMode(b));
        ok(set_real(a, U, 1.0));
        ok(set_real(b, U, -1.0));
        for i in 0..100 {
            ok(fmi2DoStep(a, i as f64 * 0.01, 0.01, fmi2True));
            ok(fmi2DoStep(b, i as f64 * 0.01, 0.01, fmi2True));
        }
        assert!((get_real(a, Y).1 - 2.0).abs() < 1e-12);
        assert!((get_real(b, Y).1 + 5.0).abs() < 1e-12);
        let mut positive = [0; 2];
        ok(fmi2GetBoolean(a, &POSITIVE, 1, &mut positive[0]));
        ok(fmi2GetBoolean(b, &POSITIVE, 1, &mut positive[1]));
        assert_eq!(positive, [fmi2True, fmi2False]);
        let mut label: fmi2String = ptr::null();
        ok(fmi2GetString(a, &LABEL, 1, &mut label));
        assert_eq!(CStr::from_ptr(label).to_str().unwrap(), "toy");
        fmi2FreeInstance(a);
        fmi2FreeInstance(b);
    }
}

#[test]
fn initial_outputs_are_available_in_initialization_mode() {
    let host = Host::new();
    // SAFETY: the components are instances of the Toy FMU this test made (or NULL); every array argument points to a local of the announced length.
    unsafe {
        let c = host.instantiate();
        assert_eq!(get_real(c, Y).0, fmi2Status::fmi2Error, "no gets before initialization mode");
        ok(fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0));
        ok(fmi2EnterInitializationMode(c));
        assert_eq!(get_real(c, Y), (fmi2Status::fmi2OK, 0.0));
        let mut steps = -1;
        ok(fmi2GetInteger(c, &STEPS, 1, &mut steps));
        assert_eq!(steps, 0);
        fmi2FreeInstance(c);
    }
}
