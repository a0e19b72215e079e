//! The PneumaticActuator targets: a legal script with valve switches (moving, braking,
//! sticking, reversing), and step inputs for restored states.

use fmu::model_description::Value;
use fmu_testing::{Instance, Script};
use plant_fmu::vr;

/// Chamber 2 to exhaust at 0 (moves +x after the first-actuation delay), both to supply at
/// 60 ms (brakes), chamber 1 to exhaust at 120 ms (stops, sticks, reverses).
fn inputs(k: usize) -> Vec<(u32, Value)> {
    let (v1, v2) = (vr("valve1.toExhaust"), vr("valve2.toExhaust"));
    match k {
        0 => vec![(v2, Value::Boolean(true))],
        60 => vec![(v2, Value::Boolean(false))],
        120 => vec![(v1, Value::Boolean(true))],
        _ => vec![],
    }
}

fn script() -> Script<'static> {
    Script { start: 0.0, step: 1e-3, steps: 180, parameters: vec![], inputs: &inputs }
}

/// Valve commands from two bits of `drive` per step, a load force from its high bit.
fn drive(i: &Instance, k: usize, drive: u8) {
    let bits = drive.rotate_right(k as u32);
    fmu_testing::ok(i.set_boolean(vr("valve1.toExhaust"), bits & 1 == 1));
    fmu_testing::ok(i.set_boolean(vr("valve2.toExhaust"), bits & 2 == 2));
    let force = if drive & 0x80 == 0x80 { -50.0 } else { 0.0 };
    fmu_testing::ok(i.set_real(vr("external.F"), force));
}

fmu_targets!(plant_fmu);

/// Rewrites the seed corpus of `state_plant`: states at rest before the first actuation,
/// with a valve change pending, sliding, braking, stuck and reversing, and before and
/// after initialization (`cargo test --features plant -- --ignored`).
#[test]
#[ignore]
fn write_state_seeds() {
    crate::write_corpus("state_plant", &state_target().seeds(&script(), &[0, 15, 45, 62, 100, 140, 170]));
}
