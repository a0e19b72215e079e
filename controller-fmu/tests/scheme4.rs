//! Scheme 4 (precision positioning) as a controller: what it commands in simple situations,
//! FMU state, no allocation in the FMI step loop. Its closed-loop targets are tested on the
//! real FMUs in tests/test_precision.py.

#[path = "../benches/common/mod.rs"]
mod common;

use common::{exp12_inputs, H, MEASURED};
use controller_fmu::controller::{Controller, ControllerInputs, ControllerParams, Scheme};
use controller_fmu::vr;
use fmu::ffi::*;
use fmu::model_description::Value;
use fmu_testing::alloc::{allocations_in, CountingAllocator};
use fmu_testing::{check_fmu_state, Harness, Instance, Script};

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

fn precision() -> ControllerParams {
    ControllerParams { scheme: Scheme::Precision, ..ControllerParams::default() }
}

fn u(target_x: f64, x: f64, v: f64, p1: f64, p2: f64) -> ControllerInputs {
    ControllerInputs { target_x, x, v, p1, p2 }
}

#[test]
fn at_rest_on_target_with_vented_chambers_it_holds_with_the_valves_still() {
    let mut c = Controller::new(precision(), 0.0).unwrap();
    let mut states = vec![];
    for n in 0..400 {
        c.step(n as f64 * 1e-3, 1e-3, &u(0.13, 0.13, 0.0, 1.0e5, 1.0e5)).unwrap();
        let o = c.outputs();
        states.push((o.valve1_to_exhaust, o.valve2_to_exhaust));
        assert!(o.error.abs() < 41e-6, "{}", o.error);
    }
    let o = c.outputs();
    assert_eq!((o.mode, o.command), (3, 2), "holding, both chambers to exhaust");
    assert!(states.iter().all(|&s| s == (true, true)), "never switched away from the vent");
    assert!(o.in_position);
}

#[test]
fn off_target_at_rest_it_corrects_toward_the_target_then_vents() {
    // 0.5 mm short, both chambers at 4 bar, at rest (the readings never change here): a
    // correction pulse pair toward +x
    let mut c = Controller::new(precision(), 0.0).unwrap();
    let mut seen = vec![];
    for n in 0..200 {
        c.step(n as f64 * 1e-3, 1e-3, &u(0.1305, 0.13, 0.0, 4.0e5, 4.0e5)).unwrap();
        let o = c.outputs();
        if seen.last() != Some(&(o.command, o.mode)) {
            seen.push((o.command, o.mode));
        }
    }
    // within the new-move band: no transport. Vented (settling), then the correction:
    // thrust toward the target (+1), counter-thrust (-1), vented again
    assert!(seen.len() >= 4, "{seen:?}");
    assert_eq!(&seen[..3], &[(2, 2), (1, 5), (-1, 5)], "{seen:?}");
    assert_eq!(seen[3].0, 2, "{seen:?}");
}

#[test]
fn far_from_target_it_starts_with_full_thrust_toward_it() {
    let mut c = Controller::new(precision(), 0.0).unwrap();
    c.step(0.0, 1e-3, &u(0.05, 0.2, 0.0, 6.5e5, 6.5e5)).unwrap();
    let o = c.outputs();
    assert_eq!((o.mode, o.command, o.valve1_to_exhaust, o.valve2_to_exhaust), (1, -1, true, false));
}

#[test]
fn implausible_readings_vent_and_it_recovers() {
    let mut c = Controller::new(precision(), 0.0).unwrap();
    c.step(0.0, 1e-3, &u(0.13, 0.03, 0.0, 6.5e5, 6.5e5)).unwrap();
    assert_eq!(c.outputs().command, 1);
    // a pressure of 1000 bar: no model prediction means anything; vent
    c.step(1e-3, 1e-3, &u(0.13, 0.03, 0.0, 1e8, 6.5e5)).unwrap();
    assert_eq!((c.outputs().command, c.outputs().mode), (2, 2));
    // plausible again: a new transport toward the target
    c.step(2e-3, 1e-3, &u(0.13, 0.03, 0.0, 6.5e5, 6.5e5)).unwrap();
    assert_eq!((c.outputs().command, c.outputs().mode), (1, 1));
}

#[test]
fn refuses_inconsistent_parameters_by_name() {
    let mut p = precision();
    p.scheme4.release_band = 0.5 * p.scheme4.tolerance;
    let e = Controller::new(p, 0.0).unwrap_err();
    assert_eq!(e.name, "scheme4.releaseBand");
    let mut p = precision();
    p.scheme4.model.mass = f64::NAN;
    assert_eq!(Controller::new(p, 0.0).unwrap_err().name, "scheme4.model.m");
    let mut p = precision();
    p.scheme4.model.supply_pressure = 0.5e5;
    assert_eq!(Controller::new(p, 0.0).unwrap_err().name, "scheme4.model.p_supply");
}

/// The FMI step loop of scheme 4 (planning included) never allocates: replayed over the
/// EXP12 inputs, which take it through transport, landing, corrections and the vent.
#[test]
fn scheme4_step_loop_does_not_allocate() {
    let samples = exp12_inputs();
    let h = Harness::new(fmu_testing::exports!(controller_fmu));
    let instance = h.instantiate("scheme4");
    instance.init(0.0, &[(vr("scheme"), Value::Integer(4))]);
    let c = instance.c;
    // as masters run by default: debug logging off
    // SAFETY: a live instance; no categories.
    assert_eq!(unsafe { controller_fmu::fmi2SetDebugLogging(c, fmi2False, 0, std::ptr::null()) }, fmi2Status::fmi2OK);
    let mut modes = vec![];
    for (k, s) in samples.iter().enumerate() {
        let mut mode = 0;
        let mode_vr = vr("mode");
        // SAFETY: a live instance; every array argument holds the announced count.
        let count = allocations_in(|| unsafe {
            assert_eq!(controller_fmu::fmi2SetReal(c, MEASURED.as_ptr(), 4, s.inputs.as_ptr()), fmi2Status::fmi2OK);
            assert_eq!(controller_fmu::fmi2DoStep(c, k as f64 * H, H, fmi2True), fmi2Status::fmi2OK);
            assert_eq!(controller_fmu::fmi2GetInteger(c, &mode_vr, 1, &mut mode), fmi2Status::fmi2OK);
        });
        assert_eq!(count, 0, "step {k} (mode {mode}) allocated {count} times");
        if modes.last() != Some(&mode) {
            modes.push(mode);
        }
    }
    assert!(modes.contains(&1) && modes.len() > 2, "phases seen: {modes:?}");
}

/// A synthetic plant for the FMU-state test: a move from 30 mm to 130 mm in 0.3 s that
/// stops on target with both chambers at 4 bar.
fn script_inputs(h: &Harness) -> impl Fn(usize) -> Vec<(u32, Value)> + Sync {
    let (xd, x, v, p1, p2) =
        (h.vr("target.x"), h.vr("piston.x"), h.vr("piston.v"), h.vr("chamber1.p"), h.vr("chamber2.p"));
    move |k| {
        let t = k as f64 * 1e-3;
        let s = (t / 0.3).min(1.0);
        let pos = 0.03 + 0.1 * (3.0 * s * s - 2.0 * s * s * s);
        let vel = if s < 1.0 { 0.1 * 6.0 * s * (1.0 - s) / 0.3 } else { 0.0 };
        let p = 6.5e5 - 2.5e5 * s;
        let mut u = vec![(x, Value::Real(pos)), (v, Value::Real(vel)), (p1, Value::Real(p)), (p2, Value::Real(p))];
        if k == 0 {
            u.push((xd, Value::Real(0.13)));
        }
        u
    }
}

#[test]
fn fmu_state_restores_scheme4_bitwise() {
    let h = Harness::new(fmu_testing::exports!(controller_fmu));
    let inputs = script_inputs(&h);
    let scheme = h.vr("scheme");
    let script =
        Script { start: 0.0, step: 1e-3, steps: 500, parameters: vec![(scheme, Value::Integer(4))], inputs: &inputs };
    let mode = h.vr("mode") as usize;
    let reference = h.instantiate("profile").run(&script);
    let modes: Vec<u64> = reference.0.iter().map(|b| b[mode]).collect();
    let in_transport = (1..500).find(|&k| modes[k] == 1).expect("transport");
    let late = (in_transport + 150..450).find(|&k| modes[k] != 1).expect("a later phase");
    let perturb =
        |k: usize| vec![(h.vr("target.x"), Value::Real(0.25)), (h.vr("piston.x"), Value::Real(0.1 + 1e-4 * k as f64))];
    let m = h.vr("mode");
    for at in [in_transport, late] {
        let want = modes[at] as i32;
        check_fmu_state(&h, &script, at, &perturb, 23, &|i: &Instance| {
            assert_eq!(i.integer(m), want, "mode when the state is taken");
        });
    }
}
