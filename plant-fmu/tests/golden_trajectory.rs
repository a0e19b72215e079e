//! Bitwise regression guard: the plant's trajectories on the recorded EXP12 valve
//! sequence and on a 1 kHz chatter sequence, with both `solver.method`s, hashed over
//! every variable's bits after initialisation and after every communication step, must
//! equal the hashes committed here (computed before the variable-table redesign). Any
//! change to the physics, the integrator, the FSAL reuse or the FMI layer's value
//! handling shows up as a different hash (and so does a new variable in the table).
//!
//! The supply-draw outputs (`supply.mdot`, `supply.m`) came later: the committed hashes
//! of the variables before them are checked with those two columns left out (every other
//! variable bitwise as it was), the whole table against a second committed hash.
//!
//! The two model-change parameters of the calibration study (`valve.supplyDelayOffset`,
//! `friction.C_FV_decayRate`, docs/calibration.md) came later still: at their defaults
//! (0) they change nothing, so both hashes leave their columns out, and every row must
//! hold exactly 0 in them.
//!
//! The brake's material constants (docs/brake.md) replaced the two brake parameters the
//! hashes were taken with, `brake.F_static` and `brake.C_V` (both 0 by default, in the rows
//! right after `brake.F_C`): every row must hold the new constants' defaults, and is hashed
//! as the table then was, with the new columns left out and the two old ones back as 0.

#[path = "../benches/common/mod.rs"]
mod common;

use common::{exp12_chatter, exp12_recorded, H};
use fmu::model_description::Value;
use fmu_testing::{Harness, Script};
use plant_fmu::vr;

/// Replays `commands` with `solver.method` = `method` (None: the default) and returns the
/// trajectory hash without the supply-draw columns and of the whole table.
fn trajectory_hash(commands: &[[bool; 2]], method: Option<i32>) -> (u64, u64) {
    let h = Harness::new(fmu_testing::exports!(plant_fmu));
    let (v1, v2) = (vr("valve1.toExhaust"), vr("valve2.toExhaust"));
    let inputs = |k: usize| vec![(v1, Value::Boolean(commands[k][0])), (v2, Value::Boolean(commands[k][1]))];
    let parameters = method.map(|m| (vr("solver.method"), Value::Integer(m))).into_iter().collect();
    let script = Script { start: 0.0, step: H, steps: commands.len(), parameters, inputs: &inputs };
    let trace = h.instantiate("golden").run(&script);
    let calibration = [vr("valve.supplyDelayOffset") as usize, vr("friction.C_FV_decayRate") as usize];
    for (k, row) in trace.0.iter().enumerate() {
        for &i in &calibration {
            assert_eq!(row[i], 0.0f64.to_bits(), "row {k}: calibration parameter {i} is not its default 0");
        }
    }
    let brake_f_c = vr("brake.F_C") as usize;
    let material: Vec<(usize, f64)> =
        BRAKE_MATERIAL.iter().map(|&(name, default)| (vr(name) as usize, default)).collect();
    for (k, row) in trace.0.iter().enumerate() {
        for &(i, default) in &material {
            assert_eq!(row[i], default.to_bits(), "row {k}: brake material {i} is not its default {default}");
        }
    }
    let without = |left_out: &[usize]| {
        fmu_testing::Trace(
            trace
                .0
                .iter()
                .map(|row| {
                    let mut old = Vec::with_capacity(row.len());
                    for (i, w) in row.iter().enumerate() {
                        if !left_out.contains(&i) && !material.iter().any(|&(j, _)| j == i) {
                            old.push(*w);
                        }
                        if i == brake_f_c {
                            old.extend([0.0f64.to_bits(); 2]); // brake.F_static, brake.C_V
                        }
                    }
                    old
                })
                .collect(),
        )
    };
    let supply_draw = [vr("supply.mdot") as usize, vr("supply.m") as usize];
    (without(&[supply_draw, calibration].concat()).hash(), without(&calibration).hash())
}

/// The brake's material constants and their defaults (the brake-off plant ignores them).
const BRAKE_MATERIAL: [(&str, f64); 7] = [
    ("brake.staticRatio", 1.0),
    ("brake.dwellTime", 0.0),
    ("brake.stribeckVelocity", 0.0),
    ("brake.viscousVelocity", 0.0),
    ("brake.strengtheningVelocity", 0.0),
    ("brake.preslidingLength", 0.0),
    ("brake.dampingTime", 0.0),
];

fn check(what: &str, commands: &[[bool; 2]], method: Option<i32>, expected: u64, expected_full: u64) {
    let (actual, full) = trajectory_hash(commands, method);
    assert_eq!(actual, expected, "{what}: trajectory hash {actual:#018x}, committed {expected:#018x}");
    assert_eq!(full, expected_full, "{what}: with supply.*: {full:#018x}, committed {expected_full:#018x}");
}

#[test]
fn exp12_recorded_default_method() {
    check("EXP12 recorded, default method", &exp12_recorded(), None, 0xf27b_01f2_795a_4def, 0x915b_eeba_b79a_ed0b);
}

#[test]
fn exp12_chatter_default_method() {
    check("EXP12 chatter, default method", &exp12_chatter(), None, 0x4079_5e18_30e3_3799, 0xf30e_9524_78f8_1c7f);
}

#[test]
fn exp12_recorded_dormand_prince() {
    check("EXP12 recorded, Dormand-Prince", &exp12_recorded(), Some(1), 0x0eb6_e5f0_c91b_d320, 0x1a53_8c85_44bd_e18b);
}

#[test]
fn exp12_chatter_dormand_prince() {
    check("EXP12 chatter, Dormand-Prince", &exp12_chatter(), Some(1), 0x2e78_1e75_70fc_f1c6, 0xa38e_d8fe_8bda_ec93);
}
