//! FMU state of PneumaticActuator with the real model: a state taken while a valve change
//! is pending in the delay line, one taken while the piston is stuck (after it moved), and
//! one before the first reversal of motion (the C_FV latch) all restore bitwise, in place
//! and through serialization into fresh instances; damaged and foreign buffers are refused.
//! Through both standards' functions (FMI 2.0's fmi2GetFMUstate ..., FMI 3.0's
//! fmi3GetFMUState ...).

use fmu::model_description::Value;
use fmu_testing::{check_buffer_refusals, check_fmu_state, Api, Harness, Instance, Script};

fmu_testing::both_standards!(plant_fmu =>
    state_with_a_valve_change_pending,
    state_while_stuck_after_moving_and_before_the_first_reversal,
    state_with_a_late_change_to_supply_pending,
);

const STEPS: usize = 700;

/// Chamber 2 to exhaust at 0 (moves +x after the 30 ms first-actuation delay), both to
/// supply at 200 ms (switch delay 10 ms; the piston brakes), chamber 1 to exhaust at
/// 450 ms (it stops, sticks, and moves back: the first reversal of motion).
fn script_inputs<A: Api>(h: &Harness<A>) -> impl Fn(usize) -> Vec<(u32, Value)> + Sync {
    let (v1, v2) = (h.vr("valve1.toExhaust"), h.vr("valve2.toExhaust"));
    move |k| match k {
        0 => vec![(v2, Value::Boolean(true))],
        200 => vec![(v2, Value::Boolean(false))],
        450 => vec![(v1, Value::Boolean(true))],
        _ => vec![],
    }
}

/// A different history: reverse at once, push with a load force, then both to exhaust.
fn perturbation<A: Api>(h: &Harness<A>) -> impl Fn(usize) -> Vec<(u32, Value)> + Sync {
    let (v1, v2, f) = (h.vr("valve1.toExhaust"), h.vr("valve2.toExhaust"), h.vr("external.F"));
    move |k| match k % 40 {
        0 => vec![(v1, Value::Boolean(true)), (v2, Value::Boolean(false)), (f, Value::Real(-80.0))],
        20 => vec![(v1, Value::Boolean(false)), (v2, Value::Boolean(true)), (f, Value::Real(40.0))],
        _ => vec![],
    }
}

/// Runs the script once and returns (x, v, stuck, mdot2) after each step.
fn profile<A: Api>(h: &Harness<A>, script: &Script) -> Vec<(f64, f64, bool, f64)> {
    let i = h.instantiate("profile");
    let trace = i.run(script);
    let (x, v, s, m2) = (
        h.vr("piston.x") as usize,
        h.vr("piston.v") as usize,
        h.vr("piston.stuck") as usize,
        h.vr("chamber2.mdot") as usize,
    );
    trace.0.iter().map(|b| (f64::from_bits(b[x]), f64::from_bits(b[v]), b[s] != 0, f64::from_bits(b[m2]))).collect()
}

fn state_with_a_valve_change_pending<A: Api>(h: &Harness<A>) {
    let inputs = script_inputs(h);
    let script = Script { start: 0.0, step: 1e-3, steps: STEPS, parameters: vec![], inputs: &inputs };
    let p = profile(h, &script);
    // Commanded to supply at step 200, applied 10 ms later: at 205 chamber 2 still exhausts
    // (mass flows out of it), a few steps after 210 it fills.
    assert!(p[205].3 < 0.0, "chamber 2 still exhausting at 205 ms: {:?}", p[205]);
    assert!(p[215].3 > 0.0, "chamber 2 filling at 215 ms: {:?}", p[215]);
    let m2 = h.vr("chamber2.mdot");
    let perturb = perturbation(h);
    let bytes = check_fmu_state(h, &script, 205, &perturb, 60, &|i: &Instance<A>| {
        assert!(i.real(m2) < 0.0, "the valve change must still be pending");
    });
    // Also at 15 ms: the first actuation (30 ms dead time) pending, piston still at rest.
    assert!(p[15].2, "stuck before the first actuation: {:?}", p[15]);
    check_fmu_state(h, &script, 15, &perturb, 60, &|_| {});
    let tried = check_buffer_refusals(h, &bytes);
    assert!(tried > 3 * bytes.len());
}

fn state_while_stuck_after_moving_and_before_the_first_reversal<A: Api>(h: &Harness<A>) {
    let inputs = script_inputs(h);
    let script = Script { start: 0.0, step: 1e-3, steps: STEPS, parameters: vec![], inputs: &inputs };
    let p = profile(h, &script);
    let x0 = p[0].0;
    // Braked by closed mode from 200 ms it creeps on; with chamber 1 exhausted at 450 ms
    // it stops and sticks until the pressure difference breaks it away toward -x: the
    // first reversal of motion, which switches C_FV to its reversed value.
    let at =
        (200..STEPS).find(|&k| p[k].2 && p[k].0 > x0 + 0.01).expect("the piston sticks after moving more than 10 mm");
    assert!(p[..at].iter().all(|q| q.1 >= 0.0), "no reversal before the state is taken");
    assert!((at..STEPS).any(|k| p[k].1 < -1e-3), "it breaks away and moves back after the state is taken");
    let stuck = h.vr("piston.stuck");
    let perturb = perturbation(h);
    check_fmu_state(h, &script, at, &perturb, 80, &|i: &Instance<A>| {
        assert!(i.boolean(stuck), "stuck when the state is taken");
    });
    // and mid-stroke while sliding, before the reversal
    let sliding = (40..200).find(|&k| !p[k].2 && p[k].1 > 0.05).expect("sliding toward +x");
    check_fmu_state(h, &script, sliding, &perturb, 80, &|_| {});
}

/// Regression (found by the state_plant fuzz target's generator, issue 29): with
/// valve.supplyDelayOffset = 0.1 s a change back to supply is scheduled switchDelay + 0.1 s
/// after its command, longer than valve.firstDelay; the restore check allowed pending
/// changes only max(firstDelay, switchDelay) ahead and so refused the FMU's own state
/// ("a pending change at t = 0.16 s is not ... at most 0.03 s after the time 0.051 s").
fn state_with_a_late_change_to_supply_pending<A: Api>(h: &Harness<A>) {
    let v2 = h.vr("valve2.toExhaust");
    let inputs = move |k: usize| match k {
        0 => vec![(v2, Value::Boolean(true))],
        50 => vec![(v2, Value::Boolean(false))],
        _ => vec![],
    };
    let parameters = vec![(h.vr("valve.supplyDelayOffset"), Value::Real(0.1))];
    let script = Script { start: 0.0, step: 1e-3, steps: 300, parameters, inputs: &inputs };
    let m2 = h.vr("chamber2.mdot");
    let p = profile(h, &script);
    // commanded to supply at 50 ms, applied 110 ms later: chamber 2 exhausts until then
    assert!(p[150].3 < 0.0 && p[170].3 > 0.0, "chamber 2 refills at 160 ms: {:?} {:?}", p[150], p[170]);
    let perturb = perturbation(h);
    check_fmu_state(h, &script, 52, &perturb, 60, &|i: &Instance<A>| {
        assert!(i.real(m2) < 0.0, "the change to supply must still be pending");
    });
}

/// The seed corpus of the `state_plant` fuzz target holds states this FMU accepts (else the
/// fuzzer would start from states refused at the decoder and never reach the model).
#[test]
fn fuzz_seed_states_are_accepted() {
    let h = Harness::new(fmu_testing::exports!(plant_fmu));
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../fuzz/corpus/state_plant");
    let n = fmu_testing::hostile::check_state_seeds(
        &h,
        &dir,
        "cd fuzz && cargo test --release --features plant -- --ignored",
    );
    assert!(n >= 10, "{n} seeds");
}

/// The same script through FMI 3.0's functions gives bitwise the trace of FMI 2.0's.
#[test]
fn both_standards_give_the_same_trace() {
    let h2 = Harness::new(fmu_testing::exports!(plant_fmu));
    let h3 = Harness::new(fmu_testing::exports3!(plant_fmu));
    let inputs = script_inputs(&h2);
    let script = Script { start: 0.0, step: 1e-3, steps: STEPS, parameters: vec![], inputs: &inputs };
    let (t2, t3) = (h2.instantiate("fmi2").run(&script), h3.instantiate("fmi3").run(&script));
    fmu_testing::assert_same_trace(h2.info(), &t2, &t3, "FMI 3.0 against FMI 2.0");
}
