//! Shared by the plant benches: the EXP12 valve command sequences and a minimal FMI
//! driver that calls the plant's exported `fmi2*` functions directly (no dlopen), as a
//! co-simulation master would.
#![allow(dead_code)]

use fmu::ffi::*;
use plant_fmu::model::params::PARAMETER_NAMES;
use plant_fmu::vr;

/// Communication step of every replay, s.
pub const H: f64 = 1e-3;

/// The valve commands of a coupled EXP12 run (scripts/bench/record_exp12.py): element k is
/// (valve1.toExhaust, valve2.toExhaust) applied over [k h, (k+1) h); 3000 steps = 3 s.
pub fn exp12_recorded() -> Vec<[bool; 2]> {
    include_str!("../data/exp12_valves.txt")
        .lines()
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

pub fn parameter_vr(name: &str) -> u32 {
    vr::FIRST_PARAMETER + PARAMETER_NAMES.iter().position(|n| *n == name).expect("known parameter") as u32
}

/// An instantiated and initialised plant instance (as `fmu::testing::QuietInstance`, which
/// sets Real parameters only, plus Integer ones); terminated and freed on drop.
struct Instance {
    c: fmi2Component,
    x: fmu::testing::Exports,
    _callbacks: Box<fmi2CallbackFunctions>,
}

impl Instance {
    fn new(reals: &[(u32, f64)], integers: &[(u32, i32)]) -> Instance {
        let x = fmu::testing_exports!(plant_fmu);
        let callbacks = Box::new(fmi2CallbackFunctions {
            logger: None,
            allocateMemory: None,
            freeMemory: None,
            stepFinished: None,
            componentEnvironment: std::ptr::null_mut(),
        });
        let name = std::ffi::CString::new("plant").unwrap();
        let guid = std::ffi::CString::new(x.description.guid.as_str()).unwrap();
        unsafe {
            let c = (x.instantiate)(
                name.as_ptr(),
                fmi2CoSimulation,
                guid.as_ptr(),
                std::ptr::null(),
                &*callbacks,
                fmi2False,
                fmi2False,
            );
            assert!(!c.is_null(), "fmi2Instantiate refused");
            for &(vr, value) in reals {
                fmu::testing::ok((x.set_real)(c, &vr, 1, &value));
            }
            for &(vr, value) in integers {
                fmu::testing::ok((x.set_integer)(c, &vr, 1, &value));
            }
            fmu::testing::ok((x.setup_experiment)(c, fmi2False, 0.0, 0.0, fmi2False, 0.0));
            fmu::testing::ok((x.enter_initialization_mode)(c));
            fmu::testing::ok((x.exit_initialization_mode)(c));
            Instance { c, x, _callbacks: callbacks }
        }
    }
}

impl Drop for Instance {
    fn drop(&mut self) {
        unsafe {
            (self.x.terminate)(self.c);
            (self.x.free_instance)(self.c);
        }
    }
}

/// One instance of the plant, driven through its C entry points.
pub struct FmiPlant {
    pub c: fmi2Component,
    pub t: f64,
    // The layer keeps the pointer to the callbacks struct only during instantiation, but
    // keep it alive for the instance's life anyway.
    _instance: Instance,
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
        let reals: Vec<(u32, f64)> = parameters.iter().map(|&(name, value)| (parameter_vr(name), value)).collect();
        let integers: Vec<(u32, i32)> = method.map(|m| (vr::SOLVER_METHOD, m)).into_iter().collect();
        let instance = Instance::new(&reals, &integers);
        FmiPlant { c: instance.c, t: 0.0, _instance: instance }
    }

    /// Set both valve inputs and do one communication step of `H`.
    #[inline]
    pub fn step(&mut self, k: usize, cmd: [bool; 2]) {
        let vrs = [vr::VALVE1_TO_EXHAUST, vr::VALVE2_TO_EXHAUST];
        let vals = [cmd[0] as fmi2Boolean, cmd[1] as fmi2Boolean];
        let t = k as f64 * H;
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
        let vrs = [vr::SENSOR_X, vr::SENSOR_V, vr::SENSOR_P1, vr::SENSOR_P2];
        let mut out = [0.0; 4];
        unsafe {
            let s = plant_fmu::fmi2GetReal(self.c, vrs.as_ptr(), 4, out.as_mut_ptr());
            debug_assert_eq!(s, fmi2Status::fmi2OK);
        }
        out
    }

    pub fn x(&self) -> f64 {
        let r = vr::PISTON_X;
        let mut x = 0.0;
        unsafe {
            plant_fmu::fmi2GetReal(self.c, &r, 1, &mut x);
        }
        x
    }
}
