//! Shared by the controller bench and tests: the EXP12 controller inputs and a minimal
//! FMI driver over the controller's exported `fmi2*` functions.
#![allow(dead_code)]

use controller_fmu::vr;
use fmu::ffi::*;
use fmu::fmi3::ffi::*;

/// Value references of the variables the bench and tests drive.
pub const MEASURED: [u32; 4] = [vr("piston.x"), vr("piston.v"), vr("chamber1.p"), vr("chamber2.p")];
pub const VALVES: [u32; 2] = [vr("valve1.toExhaust"), vr("valve2.toExhaust")];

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
    parse_samples(include_str!("../data/exp12_inputs.txt"))
}

/// The same for EXP12 with scheme 4 (`scripts/run EXP12 --param scheme=4`, fmpy, 1 ms).
pub fn exp12_scheme4_inputs() -> Vec<Sample> {
    parse_samples(include_str!("../data/exp12_scheme4_inputs.txt"))
}

fn parse_samples(text: &str) -> Vec<Sample> {
    text.lines()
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
    _instance: fmu_testing::QuietInstance,
}

impl FmiController {
    /// Instantiate with the default parameters (those of EXP12, target 130 mm), initialise at 0.
    pub fn new() -> FmiController {
        Self::with_scheme(None)
    }

    /// As [`FmiController::new`] with `scheme` set (None: the default, 3).
    pub fn with_scheme(scheme: Option<i32>) -> FmiController {
        let values: Vec<_> =
            scheme.map(|s| (vr("scheme"), fmu::model_description::Value::Integer(s))).into_iter().collect();
        let instance = fmu_testing::QuietInstance::new(fmu_testing::exports!(controller_fmu), "controller", &values);
        FmiController { c: instance.c, _instance: instance }
    }

    /// Set the four measured inputs and do one step of `H` from k H.
    #[inline]
    pub fn step(&mut self, k: usize, inputs: &[f64; 4]) {
        // SAFETY: a live instance; four value references, four values.
        unsafe {
            let s = controller_fmu::fmi2SetReal(self.c, MEASURED.as_ptr(), 4, inputs.as_ptr());
            debug_assert_eq!(s, fmi2Status::fmi2OK);
            let s = controller_fmu::fmi2DoStep(self.c, k as f64 * H, H, fmi2True);
            assert_eq!(s, fmi2Status::fmi2OK);
        }
    }

    #[inline]
    pub fn valves(&self) -> [bool; 2] {
        let mut out = [0; 2];
        // SAFETY: a live instance; two value references, two output slots.
        unsafe {
            let s = controller_fmu::fmi2GetBoolean(self.c, VALVES.as_ptr(), 2, out.as_mut_ptr());
            debug_assert_eq!(s, fmi2Status::fmi2OK);
        }
        [out[0] != 0, out[1] != 0]
    }
}

/// [`FmiController`] through FMI 3.0's functions (`fmi3SetFloat64`, `fmi3DoStep`,
/// `fmi3GetBoolean`) of the same library.
pub struct FmiController3 {
    pub c: fmi3Instance,
    _instance: fmu_testing::QuietInstance3,
}

impl FmiController3 {
    /// As [`FmiController::with_scheme`].
    pub fn with_scheme(scheme: Option<i32>) -> FmiController3 {
        let values: Vec<_> =
            scheme.map(|s| (vr("scheme"), fmu::model_description::Value::Integer(s))).into_iter().collect();
        let instance =
            fmu_testing::QuietInstance3::new(fmu_testing::exports3!(controller_fmu), "controller", &values);
        FmiController3 { c: instance.c, _instance: instance }
    }

    /// Set the four measured inputs and do one step of `H` from k H.
    #[inline]
    pub fn step(&mut self, k: usize, inputs: &[f64; 4]) {
        let (mut event, mut terminate, mut early, mut reached) = (fmi3False, fmi3False, fmi3False, 0.0);
        // SAFETY: a live instance; four value references, four values; live out-pointers.
        unsafe {
            let s = controller_fmu::fmi3SetFloat64(self.c, MEASURED.as_ptr(), 4, inputs.as_ptr(), 4);
            debug_assert_eq!(s, fmi3Status::fmi3OK);
            let s = controller_fmu::fmi3DoStep(
                self.c,
                k as f64 * H,
                H,
                fmi3True,
                &mut event,
                &mut terminate,
                &mut early,
                &mut reached,
            );
            assert_eq!(s, fmi3Status::fmi3OK);
        }
    }

    #[inline]
    pub fn valves(&self) -> [bool; 2] {
        let mut out = [0; 2];
        // SAFETY: a live instance; two value references, two output slots.
        unsafe {
            let s = controller_fmu::fmi3GetBoolean(self.c, VALVES.as_ptr(), 2, out.as_mut_ptr(), 2);
            debug_assert_eq!(s, fmi3Status::fmi3OK);
        }
        [out[0] != 0, out[1] != 0]
    }
}
