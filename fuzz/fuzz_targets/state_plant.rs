//! Crafted FMU states (payload from the fuzzer, checksum recomputed) against PneumaticActuator: see `pneumatic_fmu_fuzz::state`.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| pneumatic_fmu_fuzz::plant::state_target().run(data));
