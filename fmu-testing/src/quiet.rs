//! An instance without a logger, set up and initialised: what a benchmark needs before
//! it calls the exported functions directly.

use std::ffi::CString;
use std::ptr;

use fmu::ffi::*;
use fmu::fmi3::ffi::*;
use model_description::Value;

use crate::harness::ok;
use crate::{Exports, Exports3};

/// An instance without a logger, set up and initialized at t = 0 with the given
/// parameters: what a benchmark needs before it calls the exported functions directly.
/// Terminated and freed on drop.
pub struct QuietInstance {
    pub c: fmi2Component,
    x: Exports,
    _callbacks: Box<fmi2CallbackFunctions>,
}

impl QuietInstance {
    /// Instantiates, sets the Real, Integer and Boolean `parameters`, initialises at t = 0.
    pub fn new(x: Exports, name: &str, parameters: &[(u32, Value)]) -> Self {
        let callbacks = Box::new(fmi2CallbackFunctions {
            logger: None,
            allocateMemory: None,
            freeMemory: None,
            stepFinished: None,
            componentEnvironment: ptr::null_mut(),
        });
        let name = CString::new(name).unwrap();
        let guid = CString::new(x.description.guid.as_str()).unwrap();
        // SAFETY: valid strings; the callbacks are kept alive with the instance; every
        // value reference and value points to one element.
        unsafe {
            let c = (x.instantiate)(
                name.as_ptr(),
                fmi2CoSimulation,
                guid.as_ptr(),
                ptr::null(),
                &*callbacks,
                fmi2False,
                fmi2False,
            );
            assert!(!c.is_null(), "fmi2Instantiate refused");
            for (vr, value) in parameters {
                let status = match value {
                    Value::Real(v) => (x.set_real)(c, vr, 1, v),
                    Value::Integer(v) => (x.set_integer)(c, vr, 1, v),
                    Value::Boolean(v) => (x.set_boolean)(c, vr, 1, &(*v as fmi2Boolean)),
                    Value::String(_) => panic!("QuietInstance sets no String parameters"),
                };
                ok(status);
            }
            ok((x.setup_experiment)(c, fmi2False, 0.0, 0.0, fmi2False, 0.0));
            ok((x.enter_initialization_mode)(c));
            ok((x.exit_initialization_mode)(c));
            QuietInstance { c, x, _callbacks: callbacks }
        }
    }
}

impl Drop for QuietInstance {
    fn drop(&mut self) {
        // SAFETY: the instance is live and freed only here.
        unsafe {
            (self.x.terminate)(self.c);
            (self.x.free_instance)(self.c);
        }
    }
}

/// [`QuietInstance`] through FMI 3.0's functions: instantiated for Co-Simulation without a
/// logMessage callback, the parameters set, initialised at t = 0; terminated and freed on
/// drop.
pub struct QuietInstance3 {
    pub c: fmi3Instance,
    x: Exports3,
}

impl QuietInstance3 {
    /// Instantiates, sets the Real (Float64), Integer (Int32) and Boolean `parameters`,
    /// initialises at t = 0.
    pub fn new(x: Exports3, name: &str, parameters: &[(u32, Value)]) -> Self {
        let name = CString::new(name).unwrap();
        let token = CString::new(x.description.instantiation_token.as_str()).unwrap();
        // SAFETY: valid strings; no callbacks; every value reference and value points to
        // one element.
        unsafe {
            let c = (x.instantiate_co_simulation)(
                name.as_ptr(),
                token.as_ptr(),
                ptr::null(),
                fmi3False,
                fmi3False,
                fmi3False,
                fmi3False,
                ptr::null(),
                0,
                ptr::null_mut(),
                None,
                None,
            );
            assert!(!c.is_null(), "fmi3InstantiateCoSimulation refused");
            for (vr, value) in parameters {
                let status = match value {
                    Value::Real(v) => (x.set_float64)(c, vr, 1, v, 1),
                    Value::Integer(v) => (x.set_int32)(c, vr, 1, v, 1),
                    Value::Boolean(v) => (x.set_boolean)(c, vr, 1, &(*v as fmi3Boolean), 1),
                    Value::String(_) => panic!("QuietInstance3 sets no String parameters"),
                };
                ok(status);
            }
            ok((x.enter_initialization_mode)(c, fmi3False, 0.0, 0.0, fmi3False, 0.0));
            ok((x.exit_initialization_mode)(c));
            QuietInstance3 { c, x }
        }
    }
}

impl Drop for QuietInstance3 {
    fn drop(&mut self) {
        // SAFETY: the instance is live and freed only here.
        unsafe {
            (self.x.terminate)(self.c);
            (self.x.free_instance)(self.c);
        }
    }
}
