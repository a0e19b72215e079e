//! Crafted input against PneumaticActuator through its C entry points: FMU states edited
//! with a recomputed checksum (state-machine states fmi2GetFMUstate never captures,
//! non-finite or out-of-range parameters, values and continuous states, an impossible
//! integrator memory), tolerance and string arguments, calls from inside the logger
//! callback, and communication points behind the FMU's time. Each case is refused with a
//! message naming what is wrong, and the instance stays usable (FMI 2.0) or can be reset
//! (FMI 3.0, where an error leaves Terminated): every check runs through both standards'
//! functions.

use fmu_testing::hostile::{self, assert_states_refused, edit_state, encoded, replace_all, serialized};
use fmu_testing::{ok, Api, Harness, Instance};
use plant_fmu::model::PlantParams;
use plant_fmu::{vr, PneumaticActuator};

fmu_testing::both_standards!(plant_fmu =>
    uncaptured_states_are_refused,
    crafted_parameters_values_and_states_are_refused,
    tolerance_with_tolerance_defined_is_checked,
    non_utf8_instance_name_and_token_are_refused_accurately,
    calls_from_inside_the_logger_are_refused,
    time_never_goes_backward,
);

/// An instance 120 ms into a move toward +x (chamber 2 exhausted from t = 0).
fn moving<A: Api>(h: &Harness<A>) -> Instance<'_, A> {
    let i = h.initialized("moving", 0.0);
    ok(i.set_boolean(vr("valve2.toExhaust"), true));
    for k in 0..120 {
        ok(i.do_step(k as f64 * 1e-3, 1e-3));
    }
    assert!(i.real(vr("piston.v")) > 0.0);
    i
}

fn uncaptured_states_are_refused<A: Api>(h: &Harness<A>) {
    hostile::check_uncaptured_states_refused::<PneumaticActuator, A>(&moving(h));
}

fn crafted_parameters_values_and_states_are_refused<A: Api>(h: &Harness<A>) {
    let i = moving(h);
    let bytes = serialized(&i);
    let t = i.last_successful_time();
    let x = i.real(vr("piston.x"));
    let params = encoded(&PlantParams::default());
    let with = |p: PlantParams| replace_all(&bytes, &params, &encoded(&p)).0;
    // The plant's time is followed by its continuous state, x first (also in the cached
    // derivative's stage): replacing x there makes sensor.x infinite after a step.
    let time_and_x = [t.to_le_bytes(), x.to_le_bytes()].concat();
    let time_and_inf = [t.to_le_bytes(), f64::INFINITY.to_le_bytes()].concat();
    let (infinite_x, hits) = replace_all(&bytes, &time_and_x, &time_and_inf);
    assert!(hits >= 1);
    let beyond = [t.to_le_bytes(), 0.5f64.to_le_bytes()].concat();
    let (x_beyond_stroke, _) = replace_all(&bytes, &time_and_x, &beyond);
    let cases: Vec<(&str, Vec<u8>, Vec<&str>)> = vec![
        (
            "the model's source.p0 = NaN",
            with(PlantParams { supply_pressure: f64::NAN, ..PlantParams::default() }),
            vec!["source.p0", "range"],
        ),
        ("the model's load.m = 0", with(PlantParams { mass: 0.0, ..PlantParams::default() }), vec!["load.m", "range"]),
        (
            "the model's friction.C_FA >= load.m",
            with(PlantParams { acceleration_friction: 40.0, ..PlantParams::default() }),
            vec!["friction.C_FA"],
        ),
        (
            "the model's solver.maxStep = 1e-300",
            with(PlantParams { max_step: 1e-300, ..PlantParams::default() }),
            vec!["solver.maxStep"],
        ),
        ("piston x = inf", infinite_x, vec!["piston.x", "inf"]),
        ("piston x beyond the stroke", x_beyond_stroke, vec!["piston.x", "cylinder.L"]),
        (
            "output supply.p = NaN in the value store",
            edit_state::<PneumaticActuator, A>(h, &bytes, |s| s.values.set_real(vr("supply.p"), f64::NAN)),
            vec!["supply.p", "NaN"],
        ),
        (
            "output sensor.x = inf in the value store",
            edit_state::<PneumaticActuator, A>(h, &bytes, |s| s.values.set_real(vr("sensor.x"), f64::INFINITY)),
            vec!["sensor.x"],
        ),
        (
            "input external.F = 1e30 in the value store",
            edit_state::<PneumaticActuator, A>(h, &bytes, |s| s.values.set_real(vr("external.F"), 1e30)),
            vec!["external.F", "range"],
        ),
        (
            "parameter load.m = -1 in the value store",
            edit_state::<PneumaticActuator, A>(h, &bytes, |s| s.values.set_real(vr("load.m"), -1.0)),
            vec!["load.m", "range"],
        ),
        ("time = inf", edit_state::<PneumaticActuator, A>(h, &bytes, |s| s.time = f64::INFINITY), vec!["time"]),
        (
            "no model after initialization",
            edit_state::<PneumaticActuator, A>(h, &bytes, |s| s.model = None),
            vec!["model"],
        ),
    ];
    let cases: Vec<_> = cases.into_iter().map(|(what, b, n)| (what.to_string(), b, n)).collect();
    assert_states_refused(&i, &cases);
    // the intact buffer is accepted and continues
    let mut s = i.deserialize(&bytes).unwrap();
    ok(i.set_fmu_state(s));
    ok(i.do_step(t, 1e-3));
    assert!(i.real(vr("sensor.x")).is_finite() && i.real(vr("supply.p")).is_finite());
    ok(i.free_fmu_state(&mut s));
}

fn tolerance_with_tolerance_defined_is_checked<A: Api>(h: &Harness<A>) {
    hostile::check_tolerance_argument(h);
}

fn non_utf8_instance_name_and_token_are_refused_accurately<A: Api>(h: &Harness<A>) {
    hostile::check_non_utf8_strings(h);
}

fn calls_from_inside_the_logger_are_refused<A: Api>(h: &Harness<A>) {
    let refused_set = |i: &Instance<A>| {
        assert_ne!(i.set_real(9999, 0.0), A::OK);
    };
    let refused_step = |i: &Instance<A>| {
        assert_ne!(i.do_step(i.last_successful_time(), 1e9), A::OK);
    };
    hostile::check_reentrant_calls_refused(h, &[("a refused set", &refused_set), ("a refused doStep", &refused_step)]);
}

fn time_never_goes_backward<A: Api>(h: &Harness<A>) {
    hostile::check_time_never_goes_backward(h);
}
