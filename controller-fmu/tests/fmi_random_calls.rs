//! Random FMI call sequences against DualModeController (generator and checker:
//! `fmu_testing::random`): any function in any state, any arguments; no panic, every
//! illegal call refused with fmi2Error and a log line, and fmi2Reset restores a fresh
//! instance bitwise.

use fmu::model_description::Value;
use fmu_testing::{random, Harness, Script};

/// A synthetic plant response: the piston runs toward the target and stops near it, so
/// the run passes through modes 1 and 2.
fn inputs(h: &Harness) -> impl Fn(usize) -> Vec<(u32, Value)> + Sync {
    let (xd, x, v, p1, p2) =
        (h.vr("target.x"), h.vr("piston.x"), h.vr("piston.v"), h.vr("chamber1.p"), h.vr("chamber2.p"));
    move |k| {
        let t = k as f64 * 1e-3;
        let s = (t / 0.12).min(1.0);
        let pos = 0.03 + 0.1 * (3.0 * s * s - 2.0 * s * s * s);
        let vel = if s < 1.0 { 0.1 * 6.0 * s * (1.0 - s) / 0.12 } else { 0.0 };
        let mut u = vec![
            (x, Value::Real(pos)),
            (v, Value::Real(vel)),
            (p1, Value::Real(5.0e5 - 1e6 * t)),
            (p2, Value::Real(3.0e5 + 1e6 * t)),
        ];
        if k == 0 {
            u.push((xd, Value::Real(0.13)));
        }
        u
    }
}

#[test]
fn random_call_sequences() {
    let h = Harness::new(fmu_testing::exports!(controller_fmu));
    let inputs = inputs(&h);
    let script = Script { start: 0.0, step: 1e-3, steps: 150, parameters: vec![], inputs: &inputs };
    let stats = random::check_random_sequences(&h, &script, 20_000, 40, false);
    assert!(stats.sequences >= 1);
}
