//! The DualModeController targets: a legal script through modes 1 and 2 of a move, step
//! inputs for restored states, and the closed loop of the state generator (a surrogate
//! plant) with its cases, one per scheme.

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

/// A surrogate of the plant, in closed loop (`crate::generate::Feedback`): a 1 kg piston
/// of 5 cm^2 on a 0.3 m stroke, chamber pressures relaxing in 20 ms toward the supply
/// (6.5 bar) or exhaust (1 bar) as the controller's valve outputs say, viscous friction,
/// end stops; its state is the controller's own measured inputs, advanced by one step of
/// `h`. The target jumps, for runs with an odd `run`, every 150 ms.
fn feedback(i: &Instance, h: f64, run: u64) {
    let (x, v) = (i.real(vr("piston.x")), i.real(vr("piston.v")));
    let (p1, p2) = (i.real(vr("chamber1.p")), i.real(vr("chamber2.p")));
    let port = |to_exhaust: bool| if to_exhaust { 1e5 } else { 6.5e5 };
    let relax = (h / 0.02).min(1.0);
    let p1 = p1 + (port(i.boolean(vr("valve1.toExhaust"))) - p1) * relax;
    let p2 = p2 + (port(i.boolean(vr("valve2.toExhaust"))) - p2) * relax;
    let a = ((p1 - p2) * 5e-4 - 40.0 * v) / 1.0;
    let v = v + a * h;
    let x = x + v * h;
    let (x, v) = if x <= 0.0 {
        (0.0, v.max(0.0))
    } else if x >= 0.3 {
        (0.3, v.min(0.0))
    } else {
        (x, v)
    };
    let _ = i.set_real(vr("piston.x"), x);
    let _ = i.set_real(vr("piston.v"), v);
    let _ = i.set_real(vr("chamber1.p"), p1);
    let _ = i.set_real(vr("chamber2.p"), p2);
    if run & 1 == 1 {
        let window = (i.last_successful_time() / 0.15).floor() as u64;
        let mut r = crate::generate::Rng::new(run ^ window.wrapping_mul(0x2545_f491_4f6c_dd1d));
        let _ = i.set_real(vr("target.x"), 0.02 + 0.26 * r.unit());
    }
}

/// The closed-loop cases of the pool and the seeds: schemes 1 to 4.
fn cases() -> Vec<Vec<(u32, Value)>> {
    (1..=4).map(|s| vec![(vr("scheme"), Value::Integer(s))]).collect()
}

fmu_targets!(controller_fmu);

/// Rewrites the seed corpus of `state_controller`: states idle, in mode 1 on and between
/// its samples, in mode 2, in position, and before and after initialization, with scheme
/// 3 (the default) and with scheme 4, whose planner is part of the state, and every 60 ms
/// along 300 ms of a closed loop with each scheme 1-4 of [`cases`]
/// (`cargo test --release --features controller -- --ignored`).
#[test]
#[ignore]
fn write_state_seeds() {
    let points = [0, 1, 12, 43, 90, 130, 175];
    let scheme4 = Script { parameters: vec![(vr("scheme"), Value::Integer(4))], ..script() };
    let t = state_target();
    let mut seeds = [t.seeds(&script(), &points), t.seeds(&scheme4, &points)].concat();
    for (k, case) in cases().iter().enumerate() {
        let states = t.generator().closed_loop(case, 300, 60, 2 * k as u64 + 1);
        seeds.extend(states.iter().map(|s| [vec![0u8, 0u8], fmu_testing::hostile::payload(s)].concat()));
    }
    crate::write_corpus("state_controller", &seeds);
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("corpus/state_controller");
    let rewrite = "cd fuzz && cargo test --release --features controller -- --ignored";
    assert_eq!(fmu_testing::hostile::check_state_seeds(t.h, &dir, rewrite), seeds.len());
}

/// The generator's states are states the controller accepts back: all of 100 generated from
/// the pool restore into StepComplete in a fresh instance.
#[test]
fn generated_states_restore() {
    let (accepted, refusal) = state_target().generator().acceptance(100);
    assert_eq!(accepted, 100, "{} of 100 generated states refused, first: {refusal:?}", 100 - accepted);
}
