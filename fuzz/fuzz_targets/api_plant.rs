//! Random API call sequences through the C entry points of PneumaticActuator: see `pneumatic_fmu_fuzz::api`.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| pneumatic_fmu_fuzz::plant::api_target().run(data));
