//! Bitwise regression guard: the controller replaying the inputs it saw in a coupled
//! EXP12 run (controller-fmu/benches/data), hashed over every variable's bits after
//! initialisation and after every communication step, must equal the hash committed here
//! (computed before the variable-table redesign); the valve commands must also equal the
//! recorded ones.

#[path = "../benches/common/mod.rs"]
mod common;

use common::{exp12_inputs, H, MEASURED, VALVES};
use fmu::model_description::Value;
use fmu_testing::{Harness, Script};

#[test]
fn exp12_recorded_inputs() {
    let samples = exp12_inputs();
    assert_eq!(samples.len(), 3000);
    let h = Harness::new(fmu_testing::exports!(controller_fmu));
    let inputs = |k: usize| MEASURED.iter().zip(samples[k].inputs).map(|(vr, u)| (*vr, Value::Real(u))).collect();
    let script = Script { start: 0.0, step: H, steps: samples.len(), parameters: vec![], inputs: &inputs };
    let trace = h.instantiate("golden").run(&script);
    for (k, s) in samples.iter().enumerate() {
        let valves = VALVES.map(|vr| trace.0[k + 1][vr as usize] != 0);
        assert_eq!(valves, s.valves, "valve commands at step {k}");
    }
    let (hash, expected) = (trace.hash(), 0xca6e_5251_09ea_79fc);
    assert_eq!(hash, expected, "trajectory hash {hash:#018x}, committed {expected:#018x}");
}
