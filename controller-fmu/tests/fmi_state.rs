//! FMU state of DualModeController: states taken in mode 1 (between two 200 Hz samples)
//! and in mode 2 restore the sample clock, mode, latched target and in-position timer
//! bitwise, in place and through serialization into fresh instances; damaged and foreign
//! buffers are refused. Through both standards' functions.

use fmu::model_description::Value;
use fmu_testing::{check_buffer_refusals, check_fmu_state, Api, Harness, Instance, Script};

fmu_testing::both_standards!(controller_fmu => state_in_mode_1_and_mode_2);

const STEPS: usize = 600;

/// A synthetic plant: the piston runs from 30 mm toward the 130 mm target in 0.3 s and
/// then oscillates slightly around it.
fn script_inputs<A: Api>(h: &Harness<A>) -> impl Fn(usize) -> Vec<(u32, Value)> + Sync {
    let (xd, x, v, p1, p2) =
        (h.vr("target.x"), h.vr("piston.x"), h.vr("piston.v"), h.vr("chamber1.p"), h.vr("chamber2.p"));
    move |k| {
        let t = k as f64 * 1e-3;
        let s = (t / 0.3).min(1.0);
        let wobble = if s >= 1.0 { 5e-4 * (40.0 * t).sin() } else { 0.0 };
        let pos = 0.03 + 0.1 * (3.0 * s * s - 2.0 * s * s * s) + wobble;
        let vel = if s < 1.0 { 0.1 * 6.0 * s * (1.0 - s) / 0.3 } else { 0.02 * (40.0 * t).cos() };
        let mut u = vec![
            (x, Value::Real(pos)),
            (v, Value::Real(vel)),
            (p1, Value::Real(4.5e5 + 2e5 * (7.0 * t).sin())),
            (p2, Value::Real(4.0e5)),
        ];
        if k == 0 {
            u.push((xd, Value::Real(0.13)));
        }
        u
    }
}

/// Another history: a new setpoint far away (a new move from mode 1), other readings.
fn perturbation<A: Api>(h: &Harness<A>) -> impl Fn(usize) -> Vec<(u32, Value)> + Sync {
    let (xd, x, v) = (h.vr("target.x"), h.vr("piston.x"), h.vr("piston.v"));
    move |k| vec![(xd, Value::Real(0.25)), (x, Value::Real(0.1 + 1e-4 * k as f64)), (v, Value::Real(-0.2))]
}

fn state_in_mode_1_and_mode_2<A: Api>(h: &Harness<A>) {
    let inputs = script_inputs(h);
    let script = Script { start: 0.0, step: 1e-3, steps: STEPS, parameters: vec![], inputs: &inputs };
    let mode = h.vr("mode") as usize;
    let reference = h.instantiate("profile").run(&script);
    let modes: Vec<u64> = reference.0.iter().map(|b| b[mode]).collect();
    let in_mode_1 = (1..STEPS).find(|&k| modes[k] == 1 && k % 5 == 2).expect("mode 1 between two of its samples");
    let in_mode_2 = (1..STEPS).find(|&k| modes[k] == 2 && modes[k - 20] == 2).expect("settled in mode 2");
    assert!(modes.contains(&1) && in_mode_1 < in_mode_2);
    let perturb = perturbation(h);
    let m = h.vr("mode");
    let mut sizes = vec![];
    for (at, want) in [(in_mode_1, 1), (in_mode_2, 2)] {
        let bytes = check_fmu_state(h, &script, at, &perturb, 37, &|i: &Instance<A>| {
            assert_eq!(i.integer(m), want, "mode when the state is taken");
        });
        sizes.push(bytes.len());
        check_buffer_refusals(h, &bytes);
    }
    eprintln!("serialized controller state: {sizes:?} bytes");
}

/// The seed corpus of the `state_controller` fuzz target holds states this FMU accepts (else the
/// fuzzer would start from states refused at the decoder and never reach the model).
#[test]
fn fuzz_seed_states_are_accepted() {
    let h = Harness::new(fmu_testing::exports!(controller_fmu));
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../fuzz/corpus/state_controller");
    let n = fmu_testing::hostile::check_state_seeds(
        &h,
        &dir,
        "cd fuzz && cargo test --release --features controller -- --ignored",
    );
    assert!(n >= 10, "{n} seeds");
}
