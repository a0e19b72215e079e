//! One FMU's instance handed to the other FMU: both libraries loaded into one process
//! (rust-fmi's raw bindings), a live instance of each, and every instance function of each
//! FMU called with the other FMU's instance and well-formed arguments. Each call must be
//! refused (fmi2Error, or nothing for fmi2FreeInstance) without touching the instance: no
//! crash, no message logged under the victim's name, and afterwards both instances run on
//! bitwise as a pair that never saw a foreign call.

use std::ffi::CString;
use std::ptr;

use conformance::fmi::fmi2::binding::{self, fmi2Component, fmi2FMUstate, fmi2String, Fmi2Binding};
use conformance::fmi::fmi2::import::Fmi2Import;
use conformance::fmi::fmi2::CallbackFunctions;
use conformance::fmi::traits::FmiImport;
use conformance::{fmus, take_messages};

const OK: binding::fmi2Status = binding::fmi2Status_fmi2OK;
const ERROR: binding::fmi2Status = binding::fmi2Status_fmi2Error;

struct Lib {
    binding: Fmi2Binding,
    guid: CString,
    /// The value references of the FMU's Real variables, and the first one of each type.
    reals: Vec<u32>,
    first: [u32; 4],
}

fn load(import: &Fmi2Import) -> Lib {
    let md = import.model_description();
    let id = &md.co_simulation.as_ref().unwrap().model_identifier;
    let lib = import.archive_path().join(import.shared_lib_path(id).unwrap());
    // SAFETY: the FMU's own shared library, loaded once per test.
    let binding = unsafe { Fmi2Binding::new(&lib) }.expect("dlopen");
    use conformance::fmi::fmi2::schema::ScalarVariableElement;
    let vars = &md.model_variables.variables;
    let reals =
        vars.iter().filter(|v| matches!(v.elem, ScalarVariableElement::Real(_))).map(|v| v.value_reference).collect();
    let first_of =
        |f: &dyn Fn(&ScalarVariableElement) -> bool| vars.iter().find(|v| f(&v.elem)).map_or(0, |v| v.value_reference);
    let first = [
        first_of(&|e| matches!(e, ScalarVariableElement::Real(_))),
        first_of(&|e| matches!(e, ScalarVariableElement::Integer(_))),
        first_of(&|e| matches!(e, ScalarVariableElement::Boolean(_))),
        first_of(&|e| matches!(e, ScalarVariableElement::String)),
    ];
    Lib { binding, guid: CString::new(md.guid.as_str()).unwrap(), reals, first }
}

impl Lib {
    fn instantiate(&self, name: &str, callbacks: &CallbackFunctions) -> fmi2Component {
        let name = CString::new(name).unwrap();
        // SAFETY: valid strings; the callbacks outlive the instance.
        let c = unsafe {
            self.binding.fmi2Instantiate(
                name.as_ptr(),
                binding::fmi2Type_fmi2CoSimulation,
                self.guid.as_ptr(),
                ptr::null(),
                callbacks as *const CallbackFunctions as *const _,
                0,
                1,
            )
        };
        assert!(!c.is_null());
        // SAFETY: a live instance of this library.
        unsafe {
            assert_eq!(self.binding.fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), OK);
            assert_eq!(self.binding.fmi2EnterInitializationMode(c), OK);
            assert_eq!(self.binding.fmi2ExitInitializationMode(c), OK);
        }
        c
    }

    /// Steps `c` from `from` to `to` (1 ms) and returns the bits of every Real after each.
    fn run(&self, c: fmi2Component, from: usize, to: usize) -> Vec<Vec<u64>> {
        let mut trace = vec![];
        for k in from..to {
            let mut values = vec![0.0; self.reals.len()];
            // SAFETY: a live instance of this library; the arrays hold the announced counts.
            unsafe {
                assert_eq!(self.binding.fmi2DoStep(c, k as f64 * 1e-3, 1e-3, 1), OK, "step {k}");
                assert_eq!(self.binding.fmi2GetReal(c, self.reals.as_ptr(), self.reals.len(), values.as_mut_ptr()), OK);
            }
            trace.push(values.iter().map(|x| x.to_bits()).collect());
        }
        trace
    }

    /// Every instance function of this library with well-formed arguments on `c`; the
    /// statuses (fmi2FreeInstance, which returns nothing, reports OK).
    ///
    /// # Safety
    /// `c` must point to a live instance (of whichever FMU).
    unsafe fn call_every_function(&self, c: fmi2Component) -> Vec<(&'static str, binding::fmi2Status)> {
        let b = &self.binding;
        let [real, int, boolean, string] = self.first;
        let mut r = [0.0f64; 1];
        let mut i = [0i32; 1];
        let mut s: [fmi2String; 1] = [ptr::null()];
        let mut state: fmi2FMUstate = ptr::null_mut();
        let mut size = 0usize;
        let mut bytes = [0 as binding::fmi2Byte; 64];
        let category = c"logAll".as_ptr();
        let text = c"x".as_ptr();
        let order = [1i32];
        // SAFETY: the caller's contract; every array holds the announced count.
        unsafe {
            vec![
                ("fmi2SetDebugLogging", b.fmi2SetDebugLogging(c, 1, 1, &category)),
                ("fmi2SetupExperiment", b.fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0)),
                ("fmi2EnterInitializationMode", b.fmi2EnterInitializationMode(c)),
                ("fmi2ExitInitializationMode", b.fmi2ExitInitializationMode(c)),
                ("fmi2GetReal", b.fmi2GetReal(c, &real, 1, r.as_mut_ptr())),
                ("fmi2GetInteger", b.fmi2GetInteger(c, &int, 1, i.as_mut_ptr())),
                ("fmi2GetBoolean", b.fmi2GetBoolean(c, &boolean, 1, i.as_mut_ptr())),
                ("fmi2GetString", b.fmi2GetString(c, &string, 0, s.as_mut_ptr())),
                ("fmi2SetReal", b.fmi2SetReal(c, &real, 1, [0.01].as_ptr())),
                ("fmi2SetInteger", b.fmi2SetInteger(c, &int, 1, [1].as_ptr())),
                ("fmi2SetBoolean", b.fmi2SetBoolean(c, &boolean, 1, [1].as_ptr())),
                ("fmi2SetString", b.fmi2SetString(c, &string, 1, &text)),
                ("fmi2GetFMUstate", b.fmi2GetFMUstate(c, &mut state)),
                ("fmi2SetFMUstate", b.fmi2SetFMUstate(c, state)),
                ("fmi2SerializedFMUstateSize", b.fmi2SerializedFMUstateSize(c, state, &mut size)),
                ("fmi2SerializeFMUstate", b.fmi2SerializeFMUstate(c, state, bytes.as_mut_ptr(), bytes.len())),
                ("fmi2DeSerializeFMUstate", b.fmi2DeSerializeFMUstate(c, bytes.as_ptr(), bytes.len(), &mut state)),
                ("fmi2FreeFMUstate", b.fmi2FreeFMUstate(c, &mut state)),
                (
                    "fmi2GetDirectionalDerivative",
                    b.fmi2GetDirectionalDerivative(c, &real, 1, &real, 1, [1.0].as_ptr(), r.as_mut_ptr()),
                ),
                (
                    "fmi2SetRealInputDerivatives",
                    b.fmi2SetRealInputDerivatives(c, &real, 1, order.as_ptr(), [0.0].as_ptr()),
                ),
                (
                    "fmi2GetRealOutputDerivatives",
                    b.fmi2GetRealOutputDerivatives(c, &real, 1, order.as_ptr(), r.as_mut_ptr()),
                ),
                ("fmi2DoStep", b.fmi2DoStep(c, 0.1, 1e-3, 1)),
                ("fmi2CancelStep", b.fmi2CancelStep(c)),
                ("fmi2GetStatus", b.fmi2GetStatus(c, binding::fmi2StatusKind_fmi2DoStepStatus, &mut 0)),
                (
                    "fmi2GetRealStatus",
                    b.fmi2GetRealStatus(c, binding::fmi2StatusKind_fmi2LastSuccessfulTime, r.as_mut_ptr()),
                ),
                ("fmi2GetIntegerStatus", b.fmi2GetIntegerStatus(c, binding::fmi2StatusKind_fmi2DoStepStatus, &mut 0)),
                ("fmi2GetBooleanStatus", b.fmi2GetBooleanStatus(c, binding::fmi2StatusKind_fmi2Terminated, &mut 0)),
                (
                    "fmi2GetStringStatus",
                    b.fmi2GetStringStatus(c, binding::fmi2StatusKind_fmi2PendingStatus, s.as_mut_ptr()),
                ),
                ("fmi2Terminate", b.fmi2Terminate(c)),
                ("fmi2Reset", b.fmi2Reset(c)),
                ("fmi2FreeInstance", {
                    b.fmi2FreeInstance(c);
                    OK
                }),
            ]
        }
    }
}

#[test]
fn each_fmu_refuses_the_other_fmus_instance() {
    let f = fmus();
    let (plant, controller) = (load(&f.plant), load(&f.controller));
    let callbacks = CallbackFunctions::default();
    // The reference pair never sees a foreign call.
    let (rp, rc) =
        (plant.instantiate("foreign.ref.p", &callbacks), controller.instantiate("foreign.ref.c", &callbacks));
    let reference = (plant.run(rp, 0, 150), controller.run(rc, 0, 150));
    let (p, c) = (plant.instantiate("foreign.p", &callbacks), controller.instantiate("foreign.c", &callbacks));
    let before = (plant.run(p, 0, 50), controller.run(c, 0, 50));
    let _ = take_messages("foreign.");
    let mut tried = 0;
    for (lib, victim, victim_name, owner) in
        [(&controller, p, "foreign.p", "DualModeController"), (&plant, c, "foreign.c", "PneumaticActuator")]
    {
        // SAFETY: `victim` is a live instance (of the other FMU).
        let statuses = unsafe { lib.call_every_function(victim) };
        assert_eq!(statuses.len(), 31, "every instance function of FMI 2.0 Co-Simulation");
        for (name, status) in &statuses {
            if *name != "fmi2FreeInstance" {
                assert_eq!(*status, ERROR, "{owner}'s {name} given the other FMU's instance returned {status}");
            }
            tried += 1;
        }
        let touched = take_messages(victim_name);
        assert!(touched.is_empty(), "{owner} logged through the foreign instance's logger: {touched:?}");
    }
    let after = (plant.run(p, 50, 150), controller.run(c, 50, 150));
    assert_eq!([before.0, after.0].concat(), reference.0, "the plant instance changed");
    assert_eq!([before.1, after.1].concat(), reference.1, "the controller instance changed");
    // SAFETY: the four live instances, each freed once by its own library.
    unsafe {
        for (lib, i) in [(&plant, rp), (&plant, p), (&controller, rc), (&controller, c)] {
            lib.binding.fmi2FreeInstance(i);
        }
    }
    eprintln!("{tried} foreign calls refused");
}
