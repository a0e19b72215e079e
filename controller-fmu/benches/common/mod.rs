//! Shared by the controller bench and tests: the EXP12 controller inputs and a minimal
//! FMI driver over the controller's exported `fmi2*` functions.
#![allow(dead_code)]

use controller_fmu::vr;
use fmu::ffi::*;

pub const H: f64 = 1e-3;

/// One communication step of EXP12: the controller's inputs (sensor.x, sensor.v,
/// sensor.p1, sensor.p2 of the plant at k h) and its valve outputs after doStep(k h, h),
/// from a coupled run (scripts/bench/record_exp12.py).
#[derive(Clone, Copy, Debug)]
pub struct Sample {
    pub inputs: [f64; 4],
    pub valves: [bool; 2],
}

pub fn exp12_inputs() -> Vec<Sample> {
    include_str!("../data/exp12_inputs.txt")
        .lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .map(|l| {
            let f: Vec<&str> = l.split_whitespace().collect();
            let num = |i: usize| f[i].parse::<f64>().unwrap();
            Sample { inputs: [num(0), num(1), num(2), num(3)], valves: [f[4] == "1", f[5] == "1"] }
        })
        .collect()
}

pub struct FmiController {
    pub c: fmi2Component,
    _instance: fmu::testing::QuietInstance,
}

impl FmiController {
    /// Instantiate with the default parameters (those of EXP12, target 130 mm), initialise at 0.
    pub fn new() -> FmiController {
        let instance = fmu::testing::QuietInstance::new(fmu::testing_exports!(controller_fmu), "controller", &[]);
        FmiController { c: instance.c, _instance: instance }
    }

    /// Set the four measured inputs and do one step of `H` from k H.
    #[inline]
    pub fn step(&mut self, k: usize, inputs: &[f64; 4]) {
        let vrs = [vr::PISTON_X, vr::PISTON_V, vr::CHAMBER1_P, vr::CHAMBER2_P];
        unsafe {
            let s = controller_fmu::fmi2SetReal(self.c, vrs.as_ptr(), 4, inputs.as_ptr());
            debug_assert_eq!(s, fmi2Status::fmi2OK);
            let s = controller_fmu::fmi2DoStep(self.c, k as f64 * H, H, fmi2True);
            assert_eq!(s, fmi2Status::fmi2OK);
        }
    }

    #[inline]
    pub fn valves(&self) -> [bool; 2] {
        let vrs = [vr::VALVE1_TO_EXHAUST, vr::VALVE2_TO_EXHAUST];
        let mut out = [0; 2];
        unsafe {
            let s = controller_fmu::fmi2GetBoolean(self.c, vrs.as_ptr(), 2, out.as_mut_ptr());
            debug_assert_eq!(s, fmi2Status::fmi2OK);
        }
        [out[0] != 0, out[1] != 0]
    }
}
