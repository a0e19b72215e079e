//! The PneumaticActuator targets: a legal script with valve switches (moving, braking,
//! sticking, reversing), step inputs for restored states, and the closed loop of the
//! state generator (a surrogate bang-bang controller) with its cases.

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

/// A surrogate of the controller, in closed loop (`crate::generate::Feedback`): bang-bang
/// on piston.x toward a target that jumps every 100 ms (drawn from `run` and the time
/// window, one target in eight at an end stop), both chambers to supply (braking,
/// holding) or, for some runs, both to exhaust inside a band around it; an external force
/// of 0 or +-50 N fixed per run.
fn feedback(i: &Instance, _h: f64, run: u64) {
    let x = i.real(vr("piston.x"));
    let stroke = i.real(vr("cylinder.L"));
    let window = (i.last_successful_time() / 0.1).floor() as u64;
    let mut r = crate::generate::Rng::new(run ^ window.wrapping_mul(0x2545_f491_4f6c_dd1d));
    let target = match r.below(8) {
        0 => [0.0, stroke][r.below(2)],
        _ => stroke * (0.1 + 0.8 * r.unit()),
    };
    let band = 1e-3 * (1 + run % 10) as f64;
    let (v1, v2) = if x < target - band {
        (false, true)
    } else if x > target + band {
        (true, false)
    } else {
        let coast = run >> 8 & 3 == 0;
        (coast, coast)
    };
    let _ = i.set_boolean(vr("valve1.toExhaust"), v1);
    let _ = i.set_boolean(vr("valve2.toExhaust"), v2);
    let _ = i.set_real(vr("external.F"), [0.0, 0.0, -50.0, 50.0][(run >> 12 & 3) as usize]);
}

/// The closed-loop cases of the pool and the seeds: the defaults, each brake of
/// [`braked_script`], a supply drained within the run (source.k 20 bar/s from 6.5 bar),
/// and a short stroke (20 mm, starting mid-stroke), where the piston reaches its end stops.
fn cases() -> Vec<Vec<(u32, Value)>> {
    vec![
        vec![],
        braked_script().parameters,
        vec![(vr("source.k"), Value::Real(20e5))],
        vec![(vr("cylinder.L"), Value::Real(0.02)), (vr("initial.x"), Value::Real(0.01))],
    ]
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
/// after initialization, without and with a brake, and every 60 ms along 300 ms of each
/// closed-loop case of [`cases`] (`cargo test --release --features plant -- --ignored`).
#[test]
#[ignore]
fn write_state_seeds() {
    let target = state_target();
    let mut seeds =
        [target.seeds(&script(), &[0, 15, 45, 62, 100, 140, 170]), target.seeds(&braked_script(), &[50, 90, 130, 170])]
            .concat();
    for (k, case) in cases().iter().enumerate() {
        let states = target.generator().closed_loop(case, 300, 60, k as u64);
        seeds.extend(states.iter().map(|s| [vec![0u8, 0u8], fmu_testing::hostile::payload(s)].concat()));
    }
    crate::write_corpus("state_plant", &seeds);
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("corpus/state_plant");
    let rewrite = "cd fuzz && cargo test --release --features plant -- --ignored";
    assert_eq!(fmu_testing::hostile::check_state_seeds(target.h, &dir, rewrite), seeds.len());
}

/// The generator's states are states the plant accepts back: all of 100 generated from
/// the pool restore into StepComplete in a fresh instance.
#[test]
fn generated_states_restore() {
    let (accepted, refusal) = state_target().generator().acceptance(100);
    assert_eq!(accepted, 100, "{} of 100 generated states refused, first: {refusal:?}", 100 - accepted);
}
