//! The FMI 3.0 functions of the export layer driven through their C entry points with the
//! small model of `common` (the one layer.rs drives through FMI 2.0): the state machine
//! (every function in every state, against the table transcribed from FMI 3.0 in
//! `fmu_testing::standard`), instantiation's refusals, an error leaving Terminated, the
//! logging rules of FMI 3.0, the independent variable, value counts, types without
//! variables, FMU states, and instances of one standard refused by the other's functions.

use std::ffi::CString;
use std::os::raw::c_void;
use std::ptr;

use fmu::fmi3::ffi::*;
use fmu::fmi3::Function;
use fmu::State;
use fmu_testing::standard::{after_refusal, standard3_allows, standard3_table};
use fmu_testing::{Exports3, Harness, Instance};
use model_description::FmiVersion;

mod common;
use common::*;

fn harness() -> Harness<Exports3> {
    Harness::new(fmu_testing::exports3!(common))
}

fn token() -> CString {
    CString::new(fmu_description().instantiation_token.as_str()).unwrap()
}

/// A fresh instance driven into `state`; None for the states FMI 3.0 never enters here.
fn instance_in(h: &Harness<Exports3>, state: State) -> Option<Instance<'_, Exports3>> {
    let i = h.instantiate("toy");
    match state {
        State::Instantiated => {}
        State::InitializationMode => ok(i.enter_at(0.0, None)),
        State::StepComplete => i.init(0.0, &[]),
        State::Terminated => {
            i.init(0.0, &[]);
            ok(i.terminate());
        }
        _ => return None,
    }
    assert_eq!(i.state(), Some(state));
    h.host.take();
    Some(i)
}

fn ok(s: fmi3Status) {
    assert_eq!(s, fmi3Status::fmi3OK);
}

#[test]
fn state_table_matches_the_standard() {
    for &f in Function::ALL {
        let expected = standard3_table(f);
        for (k, state) in State::ALL.iter().enumerate() {
            assert_eq!(fmu::standard::Call::allowed_in(f, *state), expected[k] == 1, "{} in {state:?}", f.name());
        }
    }
}

#[test]
fn every_function_in_every_state_of_fmi3() {
    let h = harness();
    let mut checked = 0;
    for state in State::ALL {
        for &f in Function::ALL {
            let Some(i) = instance_in(&h, state) else { continue };
            // SAFETY: a live instance of the Toy FMU.
            let status = unsafe { h.call_well_formed(i.c, f) };
            let log = h.host.take();
            let illegal =
                log.iter().any(|r| r.message.starts_with(f.name()) && r.message.contains("illegal call sequence"));
            if standard3_allows(f, state) {
                assert!(!illegal, "{} refused in {state:?}: {log:?}", f.name());
                if status == fmi3Status::fmi3Error {
                    // refused with its reason (a function this FMU does not provide), and
                    // then Terminated, as FMI 3.0 prescribes after fmi3Error
                    assert!(log.iter().any(|r| r.is_error() && r.message.starts_with(f.name())), "{log:?}");
                    assert_eq!(i.state(), Some(State::Terminated), "{} in {state:?}", f.name());
                }
            } else {
                assert_eq!(status, fmi3Status::fmi3Error, "{} in {state:?}", f.name());
                assert!(illegal, "{} in {state:?} logged {log:?}", f.name());
                assert_eq!(i.state(), Some(after_refusal(FmiVersion::Fmi3, state)), "{}", f.name());
            }
            if f == Function::FreeInstance {
                std::mem::forget(i);
            }
            checked += 1;
        }
    }
    assert_eq!(checked, 4 * Function::ALL.len(), "FMI 3.0 has four states here");
}

#[test]
fn the_functions_this_fmu_does_not_offer_say_why() {
    let h = harness();
    let i = instance_in(&h, State::StepComplete).unwrap();
    // SAFETY: a live instance of the Toy FMU.
    assert_eq!(unsafe { h.call_well_formed(i.c, Function::EnterEventMode) }, fmi3Status::fmi3Error);
    assert!(h.host.logged(
        "fmi3EnterEventMode: illegal call sequence: not allowed in state Step Mode (Event Mode is not offered"
    ));
    ok(i.reset());
    ok(i.enter_at(0.0, None));
    // SAFETY: as above.
    assert_eq!(unsafe { h.call_well_formed(i.c, Function::SetTime) }, fmi3Status::fmi3Error);
    assert!(h.host.logged("a Model Exchange function; this FMU is Co-Simulation only"));
    ok(i.reset());
    i.init(0.0, &[]);
    // SAFETY: as above.
    assert_eq!(unsafe { h.call_well_formed(i.c, Function::GetDirectionalDerivative) }, fmi3Status::fmi3Error);
    assert!(h.host.logged("fmi3GetDirectionalDerivative: directional derivatives are not provided"));
}

#[test]
fn instantiation_refuses_what_is_not_offered_with_the_reason() {
    let h = harness();
    let x = h.x;
    let env = h.host.environment3("toy");
    let log = fmu_testing::host::recording_log_message();
    let t = token();
    let name = c"toy";
    let cases: [(u8, u8, usize, &str); 3] = [
        (1, 0, 0, "eventModeUsed = true, but Toy has no Event Mode"),
        (0, 1, 0, "earlyReturnAllowed = true, but Toy does not return early"),
        (0, 0, 2, "2 required intermediate variables, but Toy provides no intermediate update"),
    ];
    let vrs = [Y, STEPS];
    for (event_mode, early_return, n, message) in cases {
        // SAFETY: valid strings, an environment of the host, the host's logger.
        let c = unsafe {
            (x.instantiate_co_simulation)(
                name.as_ptr(),
                t.as_ptr(),
                ptr::null(),
                0,
                1,
                event_mode,
                early_return,
                vrs.as_ptr(),
                n,
                env,
                log,
                None,
            )
        };
        assert!(c.is_null(), "{message}");
        assert!(h.host.logged(message), "{message}");
    }
    // SAFETY: as above.
    let c = unsafe { (x.instantiate_model_exchange)(name.as_ptr(), t.as_ptr(), ptr::null(), 0, 1, env, log) };
    assert!(c.is_null());
    assert!(h.host.logged("Toy is a Co-Simulation FMU only; instantiate it with fmi3InstantiateCoSimulation"));
    // the GUID of FMI 2.0 is not the instantiationToken
    // SAFETY: as above.
    let c = unsafe { h.instantiate_token("toy", &fmu_description().guid, true) };
    assert!(c.is_null());
    assert!(h.host.logged("does not match this FMU's instantiationToken"));
}

#[test]
fn an_error_leaves_terminated_and_reset_or_a_saved_state_recovers() {
    let h = harness();
    let i = h.initialized("toy", 0.0);
    ok(i.do_step(0.0, 0.1));
    let mut saved = i.get_fmu_state();
    assert_eq!(i.set_real(U, f64::NAN), fmi3Status::fmi3Error);
    assert!(h.host.logged("fmi3SetFloat64: u = NaN is not a finite number"));
    assert_eq!(i.state(), Some(State::Terminated));
    assert_eq!(i.do_step(0.1, 0.1), fmi3Status::fmi3Error);
    assert!(h.host.logged("fmi3DoStep: illegal call sequence: not allowed in state Terminated"));
    // the values are still readable, and the saved state brings the run back
    assert!(i.real(Y).is_finite());
    ok(i.set_fmu_state(saved));
    assert_eq!(i.state(), Some(State::StepComplete));
    ok(i.do_step(0.1, 0.1));
    assert_eq!(i.last_successful_time(), 0.2);
    ok(i.free_fmu_state(&mut saved));
    assert!(saved.is_null(), "fmi3FreeFMUState sets the state to NULL");
    // a failure inside the model and a panic end in Terminated too
    ok(i.reset());
    ok(i.set_real(FAIL_AT, 0.0));
    i.init(0.0, &[]);
    assert_eq!(i.do_step(0.0, 0.1), fmi3Status::fmi3Error);
    assert_eq!(i.state(), Some(State::Terminated));
    ok(i.reset());
    ok(i.set_real(PANIC_AT, 0.0));
    i.init(0.0, &[]);
    assert_eq!(i.do_step(0.0, 0.1), fmi3Status::fmi3Error);
    assert!(h.host.logged(
        "fmi3DoStep: internal error (panic: deliberate panic at t = 0); the instance is now in the Terminated state"
    ));
    assert_eq!(i.state(), Some(State::Terminated));
    ok(i.reset());
    i.init(0.0, &[]);
    ok(i.do_step(0.0, 0.1));
}

#[test]
fn logging_follows_fmi3_no_message_while_logging_is_off() {
    let h = harness();
    // SAFETY: valid strings; the instance is wrapped and freed.
    let c = unsafe { h.instantiate_token("quiet", h.guid(), false) };
    // SAFETY: as above.
    let quiet = unsafe { Instance::from_raw(&h, c) };
    assert_eq!(quiet.set_real(U, f64::NAN), fmi3Status::fmi3Error);
    assert!(h.host.take().is_empty(), "loggingOn = false: logMessage must not be called, errors included");
    // only the categories switched on
    ok(quiet.reset());
    let errors = [c"logStatusError".as_ptr()];
    // SAFETY: a live instance; one category.
    ok(unsafe { (h.x.set_debug_logging)(quiet.c, 1, 1, errors.as_ptr()) });
    quiet.init(0.0, &[]);
    ok(quiet.do_step(0.0, 0.1));
    assert!(h.host.take().is_empty(), "no event message: logEvents is off");
    assert_eq!(quiet.set_real(U, f64::INFINITY), fmi3Status::fmi3Error);
    let log = h.host.take();
    assert!(log.len() == 1 && log[0].category == "logStatusError" && log[0].instance == "quiet", "{log:?}");
    assert!(log.iter().all(|r| r.format.is_empty()), "FMI 3.0 passes the message itself");
    // a '#' in a message goes out escaped as "##" ("#vr#" would name a variable): an
    // unknown category is echoed in its refusal
    let i = h.instantiate("toy");
    let evil = [c"log#3#Evil".as_ptr()];
    // SAFETY: a live instance; one category.
    assert_eq!(unsafe { (h.x.set_debug_logging)(i.c, 1, 1, evil.as_ptr()) }, fmi3Status::fmi3Error);
    let refused = h.host.take();
    assert!(refused.iter().any(|r| r.message.contains("unknown log category \"log##3##Evil\"")), "{refused:?}");
    assert!(refused.iter().all(|r| !r.message.replace("##", "").contains('#')), "{refused:?}");
}

#[test]
fn time_is_the_independent_variable() {
    let h = harness();
    let time = fmu_description().time.value_reference;
    assert_eq!(time as usize, fmu_description().info.variables.len());
    let i = h.instantiate("toy");
    ok(i.enter_at(1.5, None));
    assert_eq!(i.real(time), 1.5);
    ok(i.exit());
    ok(i.do_step(1.5, 0.25));
    assert_eq!(i.real(time), 1.75);
    assert_eq!(i.set_real(time, 2.0), fmi3Status::fmi3Error);
    assert!(h.host.logged("time (Continuous Independent) cannot be set"));
}

#[test]
fn outputs_are_computed_when_read_in_instantiated() {
    let h = harness();
    let i = h.instantiate("toy");
    assert_eq!(i.integer(STEPS), 0);
    assert!(!i.boolean(POSITIVE));
    assert_eq!(i.state(), Some(State::Instantiated));
}

#[test]
fn value_counts_and_types_without_variables_are_checked() {
    let h = harness();
    let i = h.initialized("toy", 0.0);
    let (vr, mut y) = ([Y], [0.0; 2]);
    // SAFETY: a live instance; one value reference, two value slots.
    let s = unsafe { (h.x.get_float64)(i.c, vr.as_ptr(), 1, y.as_mut_ptr(), 2) };
    assert_eq!(s, fmi3Status::fmi3Error);
    assert!(h.host.logged("nValues = 2 but 1 value references were given"));
    ok(i.reset());
    i.init(0.0, &[]);
    let mut f = [0f32];
    // SAFETY: as above; one value reference, one value.
    let s = unsafe { (h.x.get_float32)(i.c, vr.as_ptr(), 1, f.as_mut_ptr(), 1) };
    assert_eq!(s, fmi3Status::fmi3Error);
    assert!(h.host.logged("value reference 1 is y of type Float64, not Float32 (this FMU has no Float32 variables)"));
    ok(i.reset());
    // an empty call of such a type is fine
    // SAFETY: as above; nothing is read.
    ok(unsafe { (h.x.get_uint64)(i.c, ptr::null(), 0, ptr::null_mut(), 0) });
}

#[test]
fn fmu_states_round_trip_and_belong_to_their_standard() {
    let h = harness();
    let i = h.initialized("toy", 0.0);
    ok(i.do_step(0.0, 0.1));
    let s = i.get_fmu_state();
    let bytes = i.serialize(s);
    ok(i.do_step(0.1, 0.1));
    let after = i.bits();
    let other = h.instantiate("other");
    let restored = other.deserialize(&bytes).expect("its own serialized state");
    ok(other.set_fmu_state(restored));
    ok(other.do_step(0.1, 0.1));
    assert_eq!(other.bits(), after, "deserialized and continued bitwise");
    // a state serialized through FMI 2.0 carries the GUID: refused here
    let h2 = Harness::new(fmu_testing::exports!(common));
    let i2 = h2.initialized("toy2", 0.0);
    let s2 = i2.get_fmu_state();
    let bytes2 = i2.serialize(s2);
    assert!(other.deserialize(&bytes2).is_err());
    assert!(h.host.logged("belongs to another FMU"));
}

#[test]
fn an_instance_of_one_standard_is_refused_by_the_other() {
    let h3 = harness();
    let h2 = Harness::new(fmu_testing::exports!(common));
    let i3 = h3.initialized("three", 0.0);
    let i2 = h2.initialized("two", 0.0);
    let (mut y, vr) = (0.0, Y);
    // SAFETY: each pointer is an instance of the other standard's functions: refused after
    // reading its tag.
    unsafe {
        assert_eq!(fmi2DoStep(i3.c as *mut c_void, 0.0, 0.1, 1), fmu::ffi::fmi2Status::fmi2Error);
        assert_eq!(fmi3GetFloat64(i2.c as *mut c_void, &vr, 1, &mut y, 1), fmi3Status::fmi3Error);
    }
    assert_eq!(i3.state(), Some(State::StepComplete));
    assert_eq!(i2.state(), Some(State::StepComplete));
}
