//! The DualModeController targets: a legal script through modes 1 and 2 of a move, and
//! step inputs for restored states.

use controller_fmu::vr;
use fmu::model_description::Value;
use fmu_testing::{Instance, Script};

/// A synthetic plant: the piston runs from 30 mm toward the 130 mm target in 0.12 s and
/// stops there, so the run passes through modes 1 and 2.
fn inputs(k: usize) -> Vec<(u32, Value)> {
    let t = k as f64 * 1e-3;
    let s = (t / 0.12).min(1.0);
    let pos = 0.03 + 0.1 * (3.0 * s * s - 2.0 * s * s * s);
    let vel = if s < 1.0 { 0.1 * 6.0 * s * (1.0 - s) / 0.12 } else { 0.0 };
    vec![
        (vr("piston.x"), Value::Real(pos)),
        (vr("piston.v"), Value::Real(vel)),
        (vr("chamber1.p"), Value::Real(5.0e5 - 1e6 * t)),
        (vr("chamber2.p"), Value::Real(3.0e5 + 1e6 * t)),
    ]
}

fn script() -> Script<'static> {
    Script { start: 0.0, step: 1e-3, steps: 180, parameters: vec![], inputs: &inputs }
}

/// Measured inputs from `drive`: a position and velocity around the target, a pressure
/// difference, and now and then a new target.
fn drive(i: &Instance, k: usize, drive: u8) {
    let b = drive.rotate_right(k as u32);
    let ok = fmu_testing::ok;
    ok(i.set_real(vr("piston.x"), 0.12 + 0.002 * f64::from(b & 15)));
    ok(i.set_real(vr("piston.v"), 0.05 * (f64::from(b >> 4) - 8.0)));
    ok(i.set_real(vr("chamber1.p"), 4e5 + 1e4 * f64::from(b)));
    if b & 0x81 == 0x81 {
        ok(i.set_real(vr("target.x"), 0.05 + 0.001 * f64::from(b)));
    }
}

fmu_targets!(controller_fmu);

/// Rewrites the seed corpus of `state_controller`: states idle, in mode 1 on and between
/// its samples, in mode 2, in position, and before and after initialization, with scheme
/// 3 (the default) and with scheme 4, whose planner is part of the state
/// (`cargo test --features controller -- --ignored`).
#[test]
#[ignore]
fn write_state_seeds() {
    let points = [0, 1, 12, 43, 90, 130, 175];
    let scheme4 = Script { parameters: vec![(vr("scheme"), Value::Integer(4))], ..script() };
    let t = state_target();
    crate::write_corpus("state_controller", &[t.seeds(&script(), &points), t.seeds(&scheme4, &points)].concat());
}
