//! Bitwise regression guard: the controller replaying the inputs it saw in a coupled
//! EXP12 run (controller-fmu/benches/data), hashed over every variable's bits after
//! initialisation and after every communication step, must equal the hash committed here
//! (computed before the variable-table redesign); the valve commands must also equal the
//! recorded ones.
//!
//! The run uses only the exported C functions and the variable names of the model
//! description, so it does not depend on how the variables are declared.

use controller_fmu::fmu_description;
use fmu::ffi::*;

const H: f64 = 1e-3;

/// (sensor.x, sensor.v, sensor.p1, sensor.p2) before each step and the recorded
/// (valve1.toExhaust, valve2.toExhaust) after it.
fn exp12_inputs() -> Vec<([f64; 4], [bool; 2])> {
    include_str!("../benches/data/exp12_inputs.txt")
        .lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .map(|l| {
            let f: Vec<&str> = l.split_whitespace().collect();
            let num = |i: usize| f[i].parse::<f64>().unwrap();
            ([num(0), num(1), num(2), num(3)], [f[4] == "1", f[5] == "1"])
        })
        .collect()
}

fn vr(name: &str) -> u32 {
    fmu_description()
        .info
        .variables
        .iter()
        .find(|v| v.name == name)
        .unwrap_or_else(|| panic!("no variable {name}"))
        .value_reference
}

/// FNV-1a over 64-bit words.
fn fold(hash: u64, word: u64) -> u64 {
    word.to_le_bytes().iter().fold(hash, |h, b| (h ^ u64::from(*b)).wrapping_mul(0x100_0000_01b3))
}

unsafe fn fold_all(c: fmi2Component, mut hash: u64) -> u64 {
    use fmu::model_description::ValueType;
    for v in &fmu_description().info.variables {
        let r = v.value_reference;
        let word = match v.value_type {
            ValueType::Real => {
                let mut x = 0.0;
                assert_eq!(controller_fmu::fmi2GetReal(c, &r, 1, &mut x), fmi2Status::fmi2OK);
                x.to_bits()
            }
            ValueType::Integer => {
                let mut i = 0;
                assert_eq!(controller_fmu::fmi2GetInteger(c, &r, 1, &mut i), fmi2Status::fmi2OK);
                i as u32 as u64
            }
            ValueType::Boolean => {
                let mut b = 0;
                assert_eq!(controller_fmu::fmi2GetBoolean(c, &r, 1, &mut b), fmi2Status::fmi2OK);
                b as u64
            }
            ValueType::String => continue,
        };
        hash = fold(hash, word);
    }
    hash
}

#[test]
fn exp12_recorded_inputs() {
    let samples = exp12_inputs();
    assert_eq!(samples.len(), 3000);
    let callbacks = fmi2CallbackFunctions {
        logger: None,
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: std::ptr::null_mut(),
    };
    let name = std::ffi::CString::new("golden").unwrap();
    let guid = std::ffi::CString::new(fmu_description().guid.as_str()).unwrap();
    let inputs = [vr("piston.x"), vr("piston.v"), vr("chamber1.p"), vr("chamber2.p")];
    let valves = [vr("valve1.toExhaust"), vr("valve2.toExhaust")];
    // SAFETY: one instance made, used and freed here; every array argument holds the announced count.
    let hash = unsafe {
        let c = controller_fmu::fmi2Instantiate(
            name.as_ptr(),
            fmi2CoSimulation,
            guid.as_ptr(),
            std::ptr::null(),
            &callbacks,
            fmi2False,
            fmi2False,
        );
        assert!(!c.is_null());
        assert_eq!(controller_fmu::fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0), fmi2Status::fmi2OK);
        assert_eq!(controller_fmu::fmi2EnterInitializationMode(c), fmi2Status::fmi2OK);
        assert_eq!(controller_fmu::fmi2ExitInitializationMode(c), fmi2Status::fmi2OK);
        let mut hash = fold_all(c, 0xcbf2_9ce4_8422_2325);
        for (k, (u, recorded)) in samples.iter().enumerate() {
            assert_eq!(controller_fmu::fmi2SetReal(c, inputs.as_ptr(), 4, u.as_ptr()), fmi2Status::fmi2OK);
            assert_eq!(controller_fmu::fmi2DoStep(c, k as f64 * H, H, fmi2True), fmi2Status::fmi2OK, "step {k}");
            let mut out = [0; 2];
            assert_eq!(controller_fmu::fmi2GetBoolean(c, valves.as_ptr(), 2, out.as_mut_ptr()), fmi2Status::fmi2OK);
            assert_eq!([out[0] != 0, out[1] != 0], *recorded, "valve commands at step {k}");
            hash = fold_all(c, hash);
        }
        controller_fmu::fmi2Terminate(c);
        controller_fmu::fmi2FreeInstance(c);
        hash
    };
    let expected = 0xca6e_5251_09ea_79fc;
    assert_eq!(hash, expected, "trajectory hash {hash:#018x}, committed {expected:#018x}");
}
