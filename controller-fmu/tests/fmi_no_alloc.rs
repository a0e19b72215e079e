//! No heap allocation inside the controller's FMI step loop: `fmi2SetReal` of the inputs,
//! `fmi2DoStep` and `fmi2GetBoolean` / `fmi2GetInteger` / `fmi2GetReal` of the outputs,
//! through the exported C entry points (the layer included), after initialisation, over
//! the whole EXP12 move (idle -> mode 1 -> mode 2 switches, the in-position monitor) with
//! debug logging off, as masters run by default.

#[path = "../benches/common/mod.rs"]
mod common;

use common::{exp12_inputs, FmiController, H};
use controller_fmu::vr;
use fmu::ffi::*;

use fmu_testing::alloc::{allocations_in, CountingAllocator};

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

#[test]
fn exp12_step_loop_does_not_allocate() {
    let samples = exp12_inputs();
    let mut ctrl = FmiController::new();
    let mut modes = Vec::with_capacity(samples.len());
    for (k, s) in samples.iter().enumerate() {
        let (mut valves, mut ints, mut error, mut in_position) = ([0; 2], [0; 2], 0.0, 0);
        // SAFETY: a live controller instance; every array argument holds the announced count.
        let count = allocations_in(|| unsafe {
            ctrl.step(k, &s.inputs);
            let vrs = common::VALVES;
            assert_eq!(
                controller_fmu::fmi2GetBoolean(ctrl.c, vrs.as_ptr(), 2, valves.as_mut_ptr()),
                fmi2Status::fmi2OK
            );
            let vrs = [vr("command"), vr("mode")];
            assert_eq!(controller_fmu::fmi2GetInteger(ctrl.c, vrs.as_ptr(), 2, ints.as_mut_ptr()), fmi2Status::fmi2OK);
            assert_eq!(controller_fmu::fmi2GetReal(ctrl.c, &vr("error"), 1, &mut error), fmi2Status::fmi2OK);
            assert_eq!(
                controller_fmu::fmi2GetBoolean(ctrl.c, &vr("inPosition"), 1, &mut in_position),
                fmi2Status::fmi2OK
            );
        });
        assert_eq!(count, 0, "step {k} (t = {} s, mode {}) allocated {count} times", k as f64 * H, ints[1]);
        assert_eq!([valves[0] != 0, valves[1] != 0], s.valves, "replay differs at step {k}");
        modes.push(ints[1]);
    }
    // The replay went through the mode changes whose log messages must not allocate.
    assert!(modes.contains(&1) && modes.contains(&2), "modes seen: {:?}", {
        let mut m = modes.clone();
        m.dedup();
        m
    });
}

#[test]
fn the_counter_sees_allocations() {
    let n = allocations_in(|| {
        std::hint::black_box(format!("{}", 2.5));
    });
    assert_eq!(n, 1);
}
