//! Shared by the plant benches and tests: the EXP12 valve command sequences and a minimal
//! FMI driver that calls the plant's exported `fmi2*` functions directly (no dlopen), as a
//! co-simulation master would.
#![allow(dead_code)]

use fmu::ffi::*;
use fmu::fmi3::ffi::*;
use fmu::model_description::Value;
use fmu_testing::{QuietInstance, QuietInstance3};
use plant_fmu::vr;

/// Communication step of every replay, s.
pub const H: f64 = 1e-3;

/// The valve commands of a coupled EXP12 run (scripts/bench/record_exp12.py): element k is
/// (valve1.toExhaust, valve2.toExhaust) applied over [k h, (k+1) h); 3000 steps = 3 s.
pub fn exp12_recorded() -> Vec<[bool; 2]> {
    valve_lines(include_str!("../data/exp12_valves.txt"))
}

/// The valve commands of a coupled EXP24 run (`scripts/bench/record_exp12.py --case
/// EXP24`, the brake-on case: 300 N friction brake, tau_c 1 ms, K_p 3e-9), in the layout of
/// [`exp12_recorded`]; replay it with [`EXP24_BRAKE`].
pub fn exp24_recorded() -> Vec<[bool; 2]> {
    valve_lines(include_str!("../data/exp24_valves.txt"))
}

/// The brake of EXP24 (scenarios/table_5_1.toml) as plant parameters.
pub const EXP24_BRAKE: &[(&str, f64)] = &[("brake.F_C", 300.0), ("brake.staticRatio", 1.2)];

/// One `[valve1.toExhaust, valve2.toExhaust]` per line that is neither empty nor a comment.
fn valve_lines(text: &str) -> Vec<[bool; 2]> {
    text.lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .map(|l| {
            let mut it = l.split_whitespace().map(|s| s == "1");
            [it.next().unwrap(), it.next().unwrap()]
        })
        .collect()
}

/// A harsher EXP12-like sequence: valve 2 to exhaust from t = 0, reversal (valve 1 to
/// exhaust, valve 2 to supply) at 0.55 s, then from 0.60 s a 1 kHz relay chatter (the
/// command flips at every 1 ms sample) to 3 s. Every millisecond after 0.61 s brings a
/// valve switch, i.e. a breakpoint inside the plant's step.
pub fn exp12_chatter() -> Vec<[bool; 2]> {
    (0..3000)
        .map(|k| {
            if k < 550 {
                [false, true]
            } else if k < 600 {
                [true, false]
            } else if k % 2 == 0 {
                [false, true]
            } else {
                [true, false]
            }
        })
        .collect()
}

/// Value references of the variables the benches and tests drive.
pub const VALVE1_TO_EXHAUST: u32 = vr("valve1.toExhaust");
pub const VALVE2_TO_EXHAUST: u32 = vr("valve2.toExhaust");
pub const PISTON_X: u32 = vr("piston.x");
pub const SENSORS: [u32; 4] = [vr("sensor.x"), vr("sensor.v"), vr("sensor.p1"), vr("sensor.p2")];

/// One instance of the plant, driven through its C entry points.
pub struct FmiPlant {
    pub c: fmi2Component,
    pub t: f64,
    _instance: QuietInstance,
}

impl FmiPlant {
    /// Instantiate, set `solver.tolerance` (None: the default), initialise at t = 0.
    pub fn new(tolerance: Option<f64>) -> FmiPlant {
        match tolerance {
            Some(tol) => Self::with_parameters(&[("solver.tolerance", tol)]),
            None => Self::with_parameters(&[]),
        }
    }

    /// Instantiate, set the given Real parameters (public names), initialise at t = 0.
    pub fn with_parameters(parameters: &[(&str, f64)]) -> FmiPlant {
        Self::with_method(parameters, None)
    }

    /// As [`FmiPlant::with_parameters`], also setting `solver.method` (None: the default).
    pub fn with_method(parameters: &[(&str, f64)], method: Option<i32>) -> FmiPlant {
        let mut values: Vec<(u32, Value)> =
            parameters.iter().map(|&(name, value)| (vr(name), Value::Real(value))).collect();
        values.extend(method.map(|m| (vr("solver.method"), Value::Integer(m))));
        let instance = QuietInstance::new(fmu_testing::exports!(plant_fmu), "plant", &values);
        FmiPlant { c: instance.c, t: 0.0, _instance: instance }
    }

    /// Set both valve inputs and do one communication step of `H`.
    #[inline]
    pub fn step(&mut self, k: usize, cmd: [bool; 2]) {
        let vrs = [VALVE1_TO_EXHAUST, VALVE2_TO_EXHAUST];
        let vals = [cmd[0] as fmi2Boolean, cmd[1] as fmi2Boolean];
        let t = k as f64 * H;
        // SAFETY: a live instance; two value references, two values.
        unsafe {
            let s = plant_fmu::fmi2SetBoolean(self.c, vrs.as_ptr(), 2, vals.as_ptr());
            debug_assert_eq!(s, fmi2Status::fmi2OK);
            let s = plant_fmu::fmi2DoStep(self.c, t, H, fmi2True);
            assert_eq!(s, fmi2Status::fmi2OK, "fmi2DoStep at t = {t}");
        }
        self.t = t + H;
    }

    /// What a closed-loop master reads after a step: the four sensor signals.
    #[inline]
    pub fn sensors(&self) -> [f64; 4] {
        let mut out = [0.0; 4];
        // SAFETY: a live instance; four value references, four output slots.
        unsafe {
            let s = plant_fmu::fmi2GetReal(self.c, SENSORS.as_ptr(), 4, out.as_mut_ptr());
            debug_assert_eq!(s, fmi2Status::fmi2OK);
        }
        out
    }

    pub fn x(&self) -> f64 {
        let mut x = 0.0;
        // SAFETY: a live instance; one value reference, one output slot.
        unsafe {
            plant_fmu::fmi2GetReal(self.c, &PISTON_X, 1, &mut x);
        }
        x
    }
}

/// [`FmiPlant`] through FMI 3.0's functions (`fmi3SetBoolean`, `fmi3DoStep`,
/// `fmi3GetFloat64`) of the same library: what the FMI 3.0 FMU costs an importer per step.
pub struct FmiPlant3 {
    pub c: fmi3Instance,
    pub t: f64,
    _instance: QuietInstance3,
}

impl FmiPlant3 {
    /// Instantiate with the default parameters, initialise at t = 0.
    pub fn new() -> FmiPlant3 {
        let instance = QuietInstance3::new(fmu_testing::exports3!(plant_fmu), "plant", &[]);
        FmiPlant3 { c: instance.c, t: 0.0, _instance: instance }
    }

    /// Set both valve inputs and do one communication step of `H`.
    #[inline]
    pub fn step(&mut self, k: usize, cmd: [bool; 2]) {
        let vrs = [VALVE1_TO_EXHAUST, VALVE2_TO_EXHAUST];
        let vals = [cmd[0] as fmi3Boolean, cmd[1] as fmi3Boolean];
        let t = k as f64 * H;
        let (mut event, mut terminate, mut early, mut reached) = (fmi3False, fmi3False, fmi3False, 0.0);
        // SAFETY: a live instance; two value references, two values; live out-pointers.
        unsafe {
            let s = plant_fmu::fmi3SetBoolean(self.c, vrs.as_ptr(), 2, vals.as_ptr(), 2);
            debug_assert_eq!(s, fmi3Status::fmi3OK);
            let s = plant_fmu::fmi3DoStep(self.c, t, H, fmi3True, &mut event, &mut terminate, &mut early, &mut reached);
            assert_eq!(s, fmi3Status::fmi3OK, "fmi3DoStep at t = {t}");
        }
        self.t = t + H;
    }

    /// The four sensor signals.
    #[inline]
    pub fn sensors(&self) -> [f64; 4] {
        let mut out = [0.0; 4];
        // SAFETY: a live instance; four value references, four output slots.
        unsafe {
            let s = plant_fmu::fmi3GetFloat64(self.c, SENSORS.as_ptr(), 4, out.as_mut_ptr(), 4);
            debug_assert_eq!(s, fmi3Status::fmi3OK);
        }
        out
    }

    pub fn x(&self) -> f64 {
        let mut x = 0.0;
        // SAFETY: a live instance; one value reference, one output slot.
        unsafe {
            plant_fmu::fmi3GetFloat64(self.c, &PISTON_X, 1, &mut x, 1);
        }
        x
    }
}
