//! Bitwise regression guard: the controller replaying the inputs it saw in a coupled
//! EXP12 run (controller-fmu/benches/data), hashed over every variable's bits after
//! initialisation and after every communication step, must equal the hash committed here
//! (computed before the variable-table redesign); the valve commands must also equal the
//! recorded ones.
//!
//! The in-position monitor was redesigned later (it tests the position's drift over the
//! hold time, not the velocity reading at each sample) and scheme 4's parameters were
//! appended: every variable that existed before except `inPosition` is checked against
//! the hash of the same columns computed from the code before those changes, the whole
//! table against a second committed hash.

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
    // the variables before scheme 4 (value references 0..23), without inPosition
    let in_position = h.vr("inPosition") as usize;
    let before = fmu_testing::Trace(
        trace
            .0
            .iter()
            .map(|row| row[..23].iter().enumerate().filter(|(i, _)| *i != in_position).map(|(_, w)| *w).collect())
            .collect(),
    );
    let (hash, expected) = (before.hash(), 0x4eed_b177_e274_b73c);
    assert_eq!(hash, expected, "trajectory hash without inPosition {hash:#018x}, committed {expected:#018x}");
    let (hash, expected) = (trace.hash(), 0x8b25_5f0d_4733_4c20);
    assert_eq!(hash, expected, "trajectory hash {hash:#018x}, committed {expected:#018x}");
}

/// Scheme 4 replaying the inputs it saw in a coupled EXP12 run with `scheme` = 4
/// (benches/data/exp12_scheme4_inputs.txt): the valve commands must equal the recorded
/// ones, and the whole table's bits after every step the committed hash. Scheme 4's
/// planner may change by rounding (docs/design.md, section 6): then the recording and the
/// hash are regenerated together, and docs/precision.md shows its targets still met.
#[test]
fn exp12_scheme4_recorded_inputs() {
    let samples = common::exp12_scheme4_inputs();
    assert_eq!(samples.len(), 3000);
    let h = Harness::new(fmu_testing::exports!(controller_fmu));
    let inputs = |k: usize| MEASURED.iter().zip(samples[k].inputs).map(|(vr, u)| (*vr, Value::Real(u))).collect();
    let parameters = vec![(h.vr("scheme"), Value::Integer(4))];
    let script = Script { start: 0.0, step: H, steps: samples.len(), parameters, inputs: &inputs };
    let trace = h.instantiate("golden4").run(&script);
    let differing: Vec<usize> = (0..samples.len())
        .filter(|&k| VALVES.map(|vr| trace.0[k + 1][vr as usize] != 0) != samples[k].valves)
        .collect();
    assert!(differing.is_empty(), "valve commands differ from the recorded ones at steps {differing:?}");
    let (hash, expected) = (trace.hash(), 0xc420_2a23_90fc_52bd);
    assert_eq!(hash, expected, "trajectory hash {hash:#018x}, committed {expected:#018x}");
}
