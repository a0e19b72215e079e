//! Random FMI call sequences against PneumaticActuator (generator and checker:
//! `fmu_testing::random`): any function in any state, any arguments; no panic, every
//! illegal call refused with fmi2Error and a log line, and fmi2Reset restores a fresh
//! instance bitwise.

use fmu::model_description::Value;
use fmu_testing::{random, Harness, Script};

/// Open loop: chamber 2 to exhaust at the start, reversed at 80 ms, a load force at 120 ms.
fn inputs(h: &Harness) -> impl Fn(usize) -> Vec<(u32, Value)> + Sync {
    let (v1, v2, f) = (h.vr("valve1.toExhaust"), h.vr("valve2.toExhaust"), h.vr("external.F"));
    move |k| match k {
        0 => vec![(v2, Value::Boolean(true))],
        80 => vec![(v1, Value::Boolean(true)), (v2, Value::Boolean(false))],
        120 => vec![(f, Value::Real(-150.0))],
        _ => vec![],
    }
}

#[test]
fn random_call_sequences() {
    let h = Harness::new(fmu_testing::exports!(plant_fmu));
    let inputs = inputs(&h);
    let script = Script { start: 0.0, step: 1e-3, steps: 150, parameters: vec![], inputs: &inputs };
    let stats = random::check_random_sequences(&h, &script, 20_000, 40, false);
    assert!(stats.sequences >= 1);
}
