//! Crafted input against DualModeController through its C entry points: FMU states edited
//! with a recomputed checksum (a sample clock that would hang the next step, state-machine
//! states fmi2GetFMUstate never captures, non-finite and out-of-range values), gains and
//! rates outside any meaningful range, outputs that would be non-finite, tolerance and
//! string arguments, calls from inside the logger callback, and communication points
//! behind the FMU's time. Each case is refused with a message naming what is wrong, and
//! the instance stays usable (FMI 2.0) or can be reset or restored (FMI 3.0, where an
//! error leaves Terminated). The checks that do not rest on FMI 2.0's keeping the state
//! after an error run through both standards' functions.

use controller_fmu::controller::scheme4::model::ModelParams;
use controller_fmu::controller::{ControllerParams, Scheme, Scheme4Params};
use controller_fmu::{vr, DualModeController};
use fmu::ffi::fmi2Status;
use fmu::model_description::Value;
use fmu::State;
use fmu_testing::hostile::{self, assert_states_refused, edit_state, encoded, patch_after, replace_all, serialized};
use fmu_testing::{ok, Api, Exports3, Harness, Instance};

fmu_testing::both_standards!(controller_fmu =>
    crafted_sample_clocks_are_refused,
    uncaptured_states_are_refused,
    crafted_values_and_parameters_are_refused,
    crafted_scheme4_planners_are_refused,
    gains_and_rates_have_meaningful_ranges,
    tolerance_with_tolerance_defined_is_checked,
    non_utf8_instance_name_and_token_are_refused_accurately,
    calls_from_inside_the_logger_are_refused,
    time_never_goes_backward,
);

fn harness() -> Harness {
    Harness::new(fmu_testing::exports!(controller_fmu))
}

/// An instance at 1 ms steps, `steps` steps into the EXP12 move (mode 1 until about
/// 0.2 s, then mode 2), with plausible measured inputs.
fn running<A: Api>(h: &Harness<A>, steps: usize) -> Instance<'_, A> {
    let i = h.initialized("running", 0.0);
    for k in 0..steps {
        let t = k as f64 * 1e-3;
        let s = (t / 0.3).min(1.0);
        ok(i.set_real(vr("piston.x"), 0.03 + 0.1 * (3.0 * s * s - 2.0 * s * s * s)));
        ok(i.set_real(vr("piston.v"), if s < 1.0 { 0.1 * 6.0 * s * (1.0 - s) / 0.3 } else { 0.0 }));
        ok(i.do_step(t, 1e-3));
    }
    i
}

fn f64_bytes(x: f64) -> [u8; 8] {
    x.to_le_bytes()
}

fn crafted_sample_clocks_are_refused<A: Api>(h: &Harness<A>) {
    for (steps, mode) in [(50, 1), (400, 2)] {
        let i = running(h, steps);
        assert_eq!(i.integer(vr("mode")), mode);
        let bytes = serialized(&i);
        let t = i.last_successful_time();
        let params = encoded(&ControllerParams::default());
        let mut cases = vec![];
        // The clock follows the parameters: anchor (f64), period (f64), next sample index.
        for (what, period) in [
            ("period of 1 ulp of the time", f64::EPSILON * t),
            ("period of 1e-12 s", 1e-12),
            ("period of 0", 0.0),
            ("negative period", -1e-3),
            ("NaN period", f64::NAN),
            ("period of another rate", 1.0 / 333.0),
        ] {
            let crafted = patch_after(&bytes, &params, 8, &f64_bytes(period));
            cases.push((format!("mode {mode}: {what}"), crafted, vec!["period"]));
        }
        for (what, anchor) in
            [("NaN anchor", f64::NAN), ("infinite anchor", f64::INFINITY), ("future anchor", t + 10.0)]
        {
            let crafted = patch_after(&bytes, &params, 0, &f64_bytes(anchor));
            cases.push((format!("mode {mode}: {what}"), crafted, vec!["anchor"]));
        }
        assert_states_refused(&i, &cases);
        // the intact buffer is accepted and restores a usable instance
        let mut s = i.deserialize(&bytes).unwrap();
        ok(i.set_fmu_state(s));
        ok(i.do_step(t, 1e-3));
        ok(i.free_fmu_state(&mut s));
    }
}

fn uncaptured_states_are_refused<A: Api>(h: &Harness<A>) {
    hostile::check_uncaptured_states_refused::<DualModeController, A>(&running(h, 20));
}

fn crafted_values_and_parameters_are_refused<A: Api>(h: &Harness<A>) {
    let i = running(h, 250);
    let bytes = serialized(&i);
    let cases: Vec<(&str, Vec<u8>, Vec<&str>)> = vec![
        (
            "output error = NaN in the value store",
            edit_state::<DualModeController, A>(h, &bytes, |s| s.values.set_real(vr("error"), f64::NAN)),
            vec!["error", "NaN"],
        ),
        (
            "input piston.v = inf in the value store",
            edit_state::<DualModeController, A>(h, &bytes, |s| s.values.set_real(vr("piston.v"), f64::INFINITY)),
            vec!["piston.v"],
        ),
        (
            "parameter tau_c = 1e300 in the value store",
            edit_state::<DualModeController, A>(h, &bytes, |s| s.values.set_real(vr("tau_c"), 1e300)),
            vec!["tau_c", "range"],
        ),
        (
            "the model's tau_c = NaN",
            replace_all(
                &bytes,
                &encoded(&ControllerParams::default()),
                &encoded(&ControllerParams { tau_c: f64::NAN, ..ControllerParams::default() }),
            )
            .0,
            vec!["tau_c", "range"],
        ),
        (
            "the model's mode1.rate = 1e-300 Hz",
            replace_all(
                &bytes,
                &encoded(&ControllerParams::default()),
                &encoded(&ControllerParams { mode1_rate: 1e-300, ..ControllerParams::default() }),
            )
            .0,
            vec!["mode1.rate", "range"],
        ),
        ("time = NaN", edit_state::<DualModeController, A>(h, &bytes, |s| s.time = f64::NAN), vec!["time", "NaN"]),
        (
            "start time after the time",
            edit_state::<DualModeController, A>(h, &bytes, |s| s.start_time = s.time + 1.0),
            vec!["start"],
        ),
        (
            "stop time before the start time",
            edit_state::<DualModeController, A>(h, &bytes, |s| s.stop_time = Some(-1.0)),
            vec!["stop"],
        ),
        (
            "no model after initialization",
            edit_state::<DualModeController, A>(h, &bytes, |s| s.model = None),
            vec!["model"],
        ),
    ];
    let cases: Vec<_> = cases.into_iter().map(|(what, b, n)| (what.to_string(), b, n)).collect();
    assert_states_refused(&i, &cases);
    let (_, n) = replace_all(&bytes, &encoded(&ControllerParams::default()), &encoded(&ControllerParams::default()));
    assert_eq!(n, 1, "the model's parameters occur once in the payload");
}

/// Scheme 4's planner inside a controller state: its actuator model (mass and friction;
/// the constants derived from them are not in the state), its account of the valve commands in flight and its
/// move direction, edited in place (offsets after the planner's copy of its parameters,
/// checked against the values they must hold first). Each is refused naming the field
/// and the allowed range.
fn crafted_scheme4_planners_are_refused<A: Api>(h: &Harness<A>) {
    let i = h.instantiate("scheme4");
    i.init(0.0, &[(vr("scheme"), Value::Integer(4))]);
    for k in 0..150 {
        let t = k as f64 * 1e-3;
        let s = (t / 0.12).min(1.0);
        ok(i.set_real(vr("piston.x"), 0.03 + 0.1 * (3.0 * s * s - 2.0 * s * s * s)));
        ok(i.set_real(vr("piston.v"), if s < 1.0 { 0.1 * 6.0 * s * (1.0 - s) / 0.12 } else { 0.0 }));
        ok(i.do_step(t, 1e-3));
    }
    let bytes = serialized(&i);
    let params = ControllerParams { scheme: Scheme::Precision, ..ControllerParams::default() };
    let s4 = params.scheme4;
    // the planner's copy of its parameters: after the `Some` of the controller's planner
    // (the controller's own parameters end with the same bytes, after another one)
    let prefix = [&[1u8][..], &encoded(&s4)].concat();
    let payload = hostile::payload(&bytes);
    let at = payload.windows(prefix.len()).position(|w| w == prefix).expect("the planner's parameters") + prefix.len();
    // The planner's model parameters (18 numbers, f64 each in the order of ModelParams),
    // then per valve its delay line: the effective position (1 byte), 32 changes (time,
    // position: 9 bytes), the ring's head and length (1 byte each); then the two delays and
    // the last change; phase, direction.
    let model = &s4.model;
    let field = |skip: usize| f64::from_le_bytes(payload[at + skip..at + skip + 8].try_into().unwrap());
    let (mass, coulomb, static_friction, first_delay, direction) =
        (0, 13 * 8, 17 * 8, 18 * 8 + 2 * 291, 18 * 8 + 2 * 291 + 3 * 8 + 1);
    assert_eq!(field(coulomb), model.coulomb, "layout: the model's Coulomb friction");
    assert_eq!(field(first_delay), s4.first_delay, "layout: the valve first-actuation delay");
    assert_eq!(field(direction), 1.0, "layout: the move direction");
    let names = &ModelParams::NAMES;
    let identified = field(mass);
    assert!(identified > 0.3 * model.mass && identified < 3.0 * model.mass);
    let case = |what: &str, skip: usize, x: f64, needles: Vec<&'static str>| {
        (what.to_string(), patch_after(&bytes, &prefix, skip, &f64_bytes(x)), needles)
    };
    let cases = vec![
        case(
            "mass 100 times the parameter",
            mass,
            100.0 * model.mass,
            vec![names.mass, "allowed range (11.1, 111) kg"],
        ),
        case("NaN mass", mass, f64::NAN, vec![names.mass, "allowed range"]),
        case("NaN Coulomb friction", coulomb, f64::NAN, vec![names.coulomb, "allowed range [0, 10000) N"]),
        case("negative static friction", static_friction, -1.0, vec![names.static_friction, "allowed range ["]),
        case("a delay of 0", first_delay, 0.0, vec![Scheme4Params::NAMES.first_delay, "allowed: equal"]),
        case("direction 0", direction, 0.0, vec!["direction 0", "allowed -1, +1"]),
        (
            "33 changes in flight at valve 1".to_string(),
            {
                let count = 18 * 8 + 1 + 32 * 9 + 1;
                assert!(payload[at + count] as usize <= 32, "layout: valve 1's change count");
                patch_after(&bytes, &prefix, count, &[33])
            },
            vec!["valve 1 account", "length 33) lies outside its 32 slots"],
        ),
    ];
    assert_states_refused(&i, &cases);
    // the intact buffer is accepted and restores a usable instance
    let mut s = i.deserialize(&bytes).unwrap();
    ok(i.set_fmu_state(s));
    ok(i.do_step(0.15, 1e-3));
    ok(i.free_fmu_state(&mut s));
}

fn gains_and_rates_have_meaningful_ranges<A: Api>(h: &Harness<A>) {
    let mut failures = vec![];
    for (name, value) in [
        ("tau_c", 1e300),
        ("Kp", 1e300),
        ("Ksw", 1e300),
        ("mode1.rate", 1e-300),
        ("mode2.rate", 1e-300),
        ("mode1.rate", 1.0),
        ("mode2.rate", 1e7),
        ("arrival.holdTime", 1e300),
    ] {
        let i = h.instantiate("ranges");
        h.host.take();
        let status = i.set_real(vr(name), value);
        let log = h.host.take();
        if status == A::OK {
            failures.push(format!("{name} = {value:e} accepted"));
        } else if !log.iter().any(|r| r.is_error() && r.message.contains(name) && r.message.contains("range")) {
            failures.push(format!("{name} = {value:e}: no message naming it and its range: {log:?}"));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    // the defaults and the thesis's settings (Table 5.1: K_sw up to 2.56, tau_c 1 ms to
    // 0.5 s, K_p up to 889e-9 tau_c) stay inside
    let i = h.instantiate("thesis");
    for (name, value) in [("Ksw", 2.56), ("tau_c", 0.5), ("Kp", 4.4e-7), ("mode1.rate", 200.0), ("mode2.rate", 1000.0)]
    {
        ok(i.set_real(vr(name), value));
    }
}

/// Finite inputs whose difference overflowed (dp = p1 - p2 = inf) gave error = -inf with
/// fmi2OK. The inputs have declared ranges now, and at the corners of every range (inputs
/// and gains) the switching function stays finite.
#[test]
fn inputs_that_would_overflow_the_switching_function_are_refused() {
    let h = harness();
    let i = h.initialized("overflow", 0.0);
    // inside the position band at once: mode 2, scheme 3, e = x_d - (x + tau_c v + K_p dp)
    ok(i.set_real(vr("target.x"), 0.03));
    ok(i.do_step(0.0, 1e-3));
    assert_eq!(i.integer(vr("mode")), 2);
    let mut failures = vec![];
    for (name, value) in
        [("chamber1.p", f64::MAX), ("chamber2.p", -f64::MAX), ("piston.v", 1e308), ("piston.x", -1e300)]
    {
        h.host.take();
        let status = i.set_real(vr(name), value);
        let log = h.host.take();
        if status == fmu::ffi::fmi2Status::fmi2OK {
            failures.push(format!("{name} = {value:e} accepted"));
        } else if !log.iter().any(|r| r.is_error() && r.message.contains(name) && r.message.contains("range")) {
            failures.push(format!("{name} = {value:e}: no message naming it and its range: {log:?}"));
        }
    }
    ok(i.do_step(1e-3, 1e-3));
    let (_, error) = i.get_real(vr("error"));
    assert!(error.is_finite(), "error = {error} after the refused inputs");
    assert!(failures.is_empty(), "{}", failures.join("\n"));

    // the corners of the declared ranges, with the largest gains: the error stays finite
    let corner = h.instantiate("corner");
    for (name, value) in [("tau_c", 10.0), ("Kp", 1e-5), ("Ksw", 100.0)] {
        ok(corner.set_real(vr(name), value));
    }
    corner.init(0.0, &[]);
    let mut t = 0.0;
    for (xd, x, v, p1, p2) in [(1e3, -1e3, 1e3, 1e9, -1e9), (-1e3, 1e3, -1e3, -1e9, 1e9), (1e3, 1e3, 1e3, 1e9, -1e9)] {
        for (name, value) in
            [("target.x", xd), ("piston.x", x), ("piston.v", v), ("chamber1.p", p1), ("chamber2.p", p2)]
        {
            ok(corner.set_real(vr(name), value));
        }
        for _ in 0..10 {
            ok(corner.do_step(t, 1e-3));
            t += 1e-3;
            assert!(corner.real(vr("error")).is_finite());
        }
    }
}

fn tolerance_with_tolerance_defined_is_checked<A: Api>(h: &Harness<A>) {
    hostile::check_tolerance_argument(h);
}

fn non_utf8_instance_name_and_token_are_refused_accurately<A: Api>(h: &Harness<A>) {
    hostile::check_non_utf8_strings(h);
}

fn calls_from_inside_the_logger_are_refused<A: Api>(h: &Harness<A>) {
    use fmu_testing::StatusCode;
    let refused_set = |i: &Instance<A>| {
        assert_ne!(i.set_real(9999, 0.0), A::OK);
    };
    // a step longer than the largest safe step: the controller warns from inside doStep,
    // which returns a warning
    let warning_step = |i: &Instance<A>| {
        assert_eq!(i.do_step(i.last_successful_time(), 0.01).code(), fmu::Status::Warning);
    };
    let refused_step = |i: &Instance<A>| {
        assert_ne!(i.do_step(i.last_successful_time(), -1.0), A::OK);
    };
    hostile::check_reentrant_calls_refused(
        h,
        &[
            ("a refused set", &refused_set),
            ("doStep logging a warning", &warning_step),
            ("a refused doStep", &refused_step),
        ],
    );
}

fn time_never_goes_backward<A: Api>(h: &Harness<A>) {
    hostile::check_time_never_goes_backward(h);
}

/// A tunable parameter set between steps goes through the checks of fmi2Set* and of
/// initialization: a value that is not finite, outside the declared range, or at an open
/// end the controller refuses is refused with its name and allowed range, changes nothing
/// (the run goes on bitwise as a twin's that never saw it), and an accepted retune is
/// part of the FMU state: captured, serialized and restored, it passes the restored-state
/// checks and continues bitwise.
#[test]
fn retuned_values_are_checked_and_a_retuned_state_restores() {
    let h = harness();
    let twin = running(&h, 250);
    let i = running(&h, 250);
    let names = &ControllerParams::NAMES;
    let mut cases = vec![];
    for name in [names.k_sw, names.tau_c, names.k_p, names.x_tolerance, names.v_tolerance, names.target_tolerance] {
        for bad in [f64::NAN, f64::INFINITY, -1.0, 1e300] {
            cases.push((name, bad));
        }
    }
    // within the declared [min, max] but at an open end, which the controller refuses
    cases.extend([(names.x_tolerance, 0.0), (names.v_tolerance, 0.0), (names.target_tolerance, 0.0)]);
    let mut failures = vec![];
    for (name, bad) in &cases {
        let vr = h.vr(name);
        let before = i.real(vr);
        h.host.take();
        let status = i.set_real(vr, *bad);
        let log = h.host.take();
        let named = log.iter().any(|r| r.is_error() && r.message.contains(name) && r.message.contains("allowed range"));
        if status != fmi2Status::fmi2Error || !named || i.real(vr).to_bits() != before.to_bits() {
            failures.push(format!("{name} = {bad}: {status:?}, value now {}, log {log:?}", i.real(vr)));
        }
        assert_eq!(i.state(), Some(State::StepComplete), "{name} = {bad}: the refusal changed the state");
    }
    assert!(
        failures.is_empty(),
        "{} of {} retunes not refused as they should be:\n{}",
        failures.len(),
        cases.len(),
        failures.join("\n")
    );
    let step_both = |k: usize| {
        for x in [&twin, &i] {
            let t = x.last_successful_time();
            ok(x.set_real(vr("piston.x"), 0.13 - 1e-3 * (k as f64 * 0.01).cos()));
            ok(x.do_step(t, 1e-3));
        }
    };
    for k in 0..50 {
        step_both(k);
        assert_eq!(twin.bits(), i.bits(), "step {k}: a refused retune changed the run");
    }
    // an accepted retune, captured and restored into a fresh instance
    for x in [&twin, &i] {
        ok(x.set_real(vr("tau_c"), 0.05));
        ok(x.set_real(vr("arrival.xTolerance"), 2e-3));
    }
    let bytes = serialized(&i);
    let fresh = h.initialized("fresh", 0.0);
    let mut s =
        fresh.deserialize(&bytes).unwrap_or_else(|e| panic!("a retuned state refused: {e:?} {:?}", h.host.take()));
    ok(fresh.set_fmu_state(s));
    ok(fresh.free_fmu_state(&mut s));
    assert_eq!(fresh.real(vr("tau_c")), 0.05);
    for k in 50..100 {
        step_both(k);
        let t = fresh.last_successful_time();
        ok(fresh.set_real(vr("piston.x"), 0.13 - 1e-3 * (k as f64 * 0.01).cos()));
        ok(fresh.do_step(t, 1e-3));
        assert_eq!(fresh.bits(), i.bits(), "step {k}: the restored retuned state runs differently");
    }
}

/// FMI 3.0: a refused retune (NaN, out of range, an open end) leaves the instance in
/// Terminated, as the standard prescribes after fmi3Error, and changes nothing: the FMU
/// state saved before it brings the instance back, which then runs bitwise as a twin's
/// that never saw the retune.
#[test]
fn fmi3_a_refused_retune_leaves_terminated_and_a_saved_state_restores() {
    let h = Harness::new(fmu_testing::exports3!(controller_fmu));
    let twin = running(&h, 250);
    let i = running(&h, 250);
    let names = &ControllerParams::NAMES;
    for (name, bad) in [(names.k_sw, f64::NAN), (names.tau_c, -1.0), (names.x_tolerance, 0.0)] {
        let mut saved = i.get_fmu_state();
        h.host.take();
        assert_eq!(i.set_real(h.vr(name), bad), <Exports3 as Api>::ERROR, "{name} = {bad}");
        assert!(h
            .host
            .take()
            .iter()
            .any(|r| r.is_error() && r.message.contains(name) && r.message.contains("allowed range")));
        assert_eq!(i.state(), Some(State::Terminated), "{name} = {bad}");
        ok(i.set_fmu_state(saved));
        ok(i.free_fmu_state(&mut saved));
        assert_eq!(i.state(), Some(State::StepComplete));
    }
    for k in 0..50 {
        for x in [&twin, &i] {
            let t = x.last_successful_time();
            ok(x.set_real(vr("piston.x"), 0.13 - 1e-3 * (k as f64 * 0.01).cos()));
            ok(x.do_step(t, 1e-3));
        }
        assert_eq!(twin.bits(), i.bits(), "step {k}: a refused retune changed the run");
    }
}
