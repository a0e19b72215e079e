//! No heap allocation inside the plant's FMI step loop: `fmi2SetBoolean` / `fmi2SetReal`
//! of the inputs, `fmi2DoStep` and `fmi2GetReal` / `fmi2GetBoolean` of the outputs, called
//! through the exported C entry points (the layer included), after initialisation.
//! tests/model_alloc.rs covers the model loop alone.

#[path = "../benches/common/mod.rs"]
mod common;

use common::{exp12_chatter, exp12_recorded, exp24_recorded, FmiPlant, EXP24_BRAKE};
use fmu::ffi::*;
use plant_fmu::vr;

use fmu_testing::alloc::{allocations_in, CountingAllocator};

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

/// Real outputs read after every step (all of them).
const REAL_OUTPUTS: [u32; 14] = [
    vr("piston.x"),
    vr("piston.v"),
    vr("piston.a"),
    vr("chamber1.p"),
    vr("chamber2.p"),
    vr("dp"),
    vr("piston.F_friction"),
    vr("chamber1.mdot"),
    vr("chamber2.mdot"),
    vr("supply.p"),
    vr("sensor.x"),
    vr("sensor.v"),
    vr("sensor.p1"),
    vr("sensor.p2"),
];
const LOAD_F: u32 = vr("external.F");
const PISTON_STUCK: u32 = vr("piston.stuck");

/// One master step, counted: load force and valve inputs, doStep, every output.
fn master_step(p: &mut FmiPlant, k: usize, cmd: [bool; 2], force: f64) -> f64 {
    let mut values = [0.0; REAL_OUTPUTS.len()];
    let mut stuck = fmi2False;
    // SAFETY: a live plant instance; every array argument holds the announced count.
    let count = allocations_in(|| unsafe {
        assert_eq!(plant_fmu::fmi2SetReal(p.c, &LOAD_F, 1, &force), fmi2Status::fmi2OK);
        p.step(k, cmd);
        let s = plant_fmu::fmi2GetReal(p.c, REAL_OUTPUTS.as_ptr(), REAL_OUTPUTS.len(), values.as_mut_ptr());
        assert_eq!(s, fmi2Status::fmi2OK);
        assert_eq!(plant_fmu::fmi2GetBoolean(p.c, &PISTON_STUCK, 1, &mut stuck), fmi2Status::fmi2OK);
    });
    assert_eq!(count, 0, "step {k} (t = {} s) allocated {count} times", k as f64 * common::H);
    values[0]
}

#[test]
fn exp12_step_loop_does_not_allocate() {
    let mut p = FmiPlant::new(None);
    let mut x = 0.0;
    for (k, &cmd) in exp12_recorded().iter().enumerate() {
        x = master_step(&mut p, k, cmd, 0.0);
    }
    assert!((x - 0.130).abs() < 1e-3, "EXP12 arrives: x = {x}");
}

/// The brake-on case of the benches (EXP24's commands and brake): also the replay whose
/// instructions per fmi2DoStep callgrind counts for the brake (docs/brake.md).
#[test]
fn exp24_step_loop_does_not_allocate() {
    let mut p = FmiPlant::with_parameters(EXP24_BRAKE);
    let mut stuck_steps = 0;
    for (k, &cmd) in exp24_recorded().iter().enumerate() {
        master_step(&mut p, k, cmd, 0.0);
        let mut stuck = fmi2False;
        // SAFETY: a live plant instance; one value reference, one slot.
        unsafe { plant_fmu::fmi2GetBoolean(p.c, &PISTON_STUCK, 1, &mut stuck) };
        stuck_steps += (stuck == fmi2True) as usize;
    }
    assert!(stuck_steps > 100, "the brake holds the piston for a while: {stuck_steps} stuck steps");
}

#[test]
fn chatter_with_brake_and_changing_force_does_not_allocate() {
    // 1 kHz valve chatter, a friction brake (stick/slip events), a load force that changes
    // every 0.25 s and a tight tolerance (rejected steps).
    let mut p = FmiPlant::with_parameters(&[
        ("brake.F_C", 50.0),
        ("brake.staticRatio", 1.2),
        ("brake.viscousVelocity", 2.5), // 20 N s/m
        ("solver.tolerance", 1e-10),
    ]);
    for (k, &cmd) in exp12_chatter().iter().enumerate() {
        let force = if k % 500 < 250 { 40.0 } else { -40.0 };
        master_step(&mut p, k, cmd, force);
    }
}

#[test]
fn the_counter_sees_allocations() {
    let n = allocations_in(|| {
        std::hint::black_box(Box::new(1u64));
        std::hint::black_box(format!("{}", 2.5));
    });
    assert_eq!(n, 2);
}
