//! Crafted FMU states (mostly generated valid, payload checksum recomputed) against PneumaticActuator: see `pneumatic_fmu_fuzz::state`.
#![no_main]

use libfuzzer_sys::{fuzz_mutator, fuzz_target};

fuzz_target!(|data: &[u8]| pneumatic_fmu_fuzz::plant::state_target().run(data));

fuzz_mutator!(|data: &mut [u8], size: usize, max_size: usize, seed: u32| {
    pneumatic_fmu_fuzz::plant::state_target().mutate::<plant_fmu::PneumaticActuator>(data, size, max_size, seed)
});
