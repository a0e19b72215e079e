//! Bitwise regression guard: the plant's trajectories on the recorded EXP12 valve
//! sequence and on a 1 kHz chatter sequence, with both `solver.method`s, hashed over
//! every variable's bits after initialisation and after every communication step, must
//! equal the hashes committed here (computed before the variable-table redesign). Any
//! change to the physics, the integrator, the FSAL reuse or the FMI layer's value
//! handling shows up as a different hash.
//!
//! The run uses only the exported C functions and the variable names of the model
//! description, so it does not depend on how the variables are declared.

use fmu::ffi::*;
use plant_fmu::fmu_description;

/// Communication step of every replay, s.
const H: f64 = 1e-3;

/// The recorded EXP12 valve commands (plant-fmu/benches/data, 3000 steps of 1 ms).
fn exp12_recorded() -> Vec<[bool; 2]> {
    include_str!("../benches/data/exp12_valves.txt")
        .lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .map(|l| {
            let mut it = l.split_whitespace().map(|s| s == "1");
            [it.next().unwrap(), it.next().unwrap()]
        })
        .collect()
}

/// Valve 2 to exhaust, reversal at 0.55 s, then a 1 kHz relay chatter from 0.60 s to 3 s.
fn exp12_chatter() -> Vec<[bool; 2]> {
    (0..3000)
        .map(|k| match k {
            k if k < 550 => [false, true],
            k if k < 600 => [true, false],
            k if k % 2 == 0 => [false, true],
            _ => [true, false],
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

/// Every variable's bits, in table order, folded into `hash`.
unsafe fn fold_all(c: fmi2Component, mut hash: u64) -> u64 {
    use fmu::model_description::ValueType;
    for v in &fmu_description().info.variables {
        let r = v.value_reference;
        let word = match v.value_type {
            ValueType::Real => {
                let mut x = 0.0;
                assert_eq!(plant_fmu::fmi2GetReal(c, &r, 1, &mut x), fmi2Status::fmi2OK);
                x.to_bits()
            }
            ValueType::Integer => {
                let mut i = 0;
                assert_eq!(plant_fmu::fmi2GetInteger(c, &r, 1, &mut i), fmi2Status::fmi2OK);
                i as u32 as u64
            }
            ValueType::Boolean => {
                let mut b = 0;
                assert_eq!(plant_fmu::fmi2GetBoolean(c, &r, 1, &mut b), fmi2Status::fmi2OK);
                b as u64
            }
            ValueType::String => continue,
        };
        hash = fold(hash, word);
    }
    hash
}

/// Replays `commands` with `solver.method` = `method` (None: the default) and returns the
/// trajectory hash.
fn trajectory_hash(commands: &[[bool; 2]], method: Option<i32>) -> u64 {
    let callbacks = fmi2CallbackFunctions {
        logger: None,
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: std::ptr::null_mut(),
    };
    let name = std::ffi::CString::new("golden").unwrap();
    let guid = std::ffi::CString::new(fmu_description().guid.as_str()).unwrap();
    let (v1, v2) = (vr("valve1.toExhaust"), vr("valve2.toExhaust"));
    // SAFETY: one instance made, used and freed here; every array argument holds the announced count.
    unsafe {
        let c = plant_fmu::fmi2Instantiate(
            name.as_ptr(),
            fmi2CoSimulation,
            guid.as_ptr(),
            std::ptr::null(),
            &callbacks,
            fmi2False,
            fmi2False,
        );
        assert!(!c.is_null());
        if let Some(m) = method {
            assert_eq!(plant_fmu::fmi2SetInteger(c, &vr("solver.method"), 1, &m), fmi2Status::fmi2OK);
        }
        assert_eq!(plant_fmu::fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0), fmi2Status::fmi2OK);
        assert_eq!(plant_fmu::fmi2EnterInitializationMode(c), fmi2Status::fmi2OK);
        assert_eq!(plant_fmu::fmi2ExitInitializationMode(c), fmi2Status::fmi2OK);
        let mut hash = fold_all(c, 0xcbf2_9ce4_8422_2325);
        for (k, cmd) in commands.iter().enumerate() {
            let vrs = [v1, v2];
            let values = [cmd[0] as fmi2Boolean, cmd[1] as fmi2Boolean];
            assert_eq!(plant_fmu::fmi2SetBoolean(c, vrs.as_ptr(), 2, values.as_ptr()), fmi2Status::fmi2OK);
            assert_eq!(plant_fmu::fmi2DoStep(c, k as f64 * H, H, fmi2True), fmi2Status::fmi2OK, "step {k}");
            hash = fold_all(c, hash);
        }
        plant_fmu::fmi2Terminate(c);
        plant_fmu::fmi2FreeInstance(c);
        hash
    }
}

fn check(what: &str, commands: &[[bool; 2]], method: Option<i32>, expected: u64) {
    let actual = trajectory_hash(commands, method);
    assert_eq!(actual, expected, "{what}: trajectory hash {actual:#018x}, committed {expected:#018x}");
}

#[test]
fn exp12_recorded_default_method() {
    check("EXP12 recorded, default method", &exp12_recorded(), None, 0xf27b_01f2_795a_4def);
}

#[test]
fn exp12_chatter_default_method() {
    check("EXP12 chatter, default method", &exp12_chatter(), None, 0x4079_5e18_30e3_3799);
}

#[test]
fn exp12_recorded_dormand_prince() {
    check("EXP12 recorded, Dormand-Prince", &exp12_recorded(), Some(1), 0x0eb6_e5f0_c91b_d320);
}

#[test]
fn exp12_chatter_dormand_prince() {
    check("EXP12 chatter, Dormand-Prince", &exp12_chatter(), Some(1), 0x2e78_1e75_70fc_f1c6);
}
