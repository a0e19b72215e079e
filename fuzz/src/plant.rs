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

/// The script of [`script`] with a friction brake of every part (docs/brake.md): the
/// blocks deflect, slip, hold again and age, so the seeds hold each state of the contact.
fn braked_script() -> Script<'static> {
    let brake = [
        ("brake.F_C", 100.0),
        ("brake.staticRatio", 1.3),
        ("brake.dwellTime", 0.05),
        ("brake.stribeckVelocity", 0.01),
        ("brake.viscousVelocity", 0.05),
        ("brake.strengtheningVelocity", 0.01),
        ("brake.preslidingLength", 0.002),
        ("brake.dampingTime", 0.005),
    ];
    Script { parameters: brake.iter().map(|&(n, v)| (vr(n), Value::Real(v))).collect(), ..script() }
}

/// Rewrites the seed corpus of `state_plant`: states at rest before the first actuation,
/// with a valve change pending, sliding, braking, stuck and reversing, and before and
/// after initialization, without and with a brake (`cargo test --features plant -- --ignored`).
#[test]
#[ignore]
fn write_state_seeds() {
    let target = state_target();
    let seeds = [target.seeds(&script(), &[0, 15, 45, 62, 100, 140, 170]), target.seeds(&braked_script(), &[50, 90, 130, 170])];
    crate::write_corpus("state_plant", &seeds.concat());
}
