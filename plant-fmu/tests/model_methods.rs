//! The two embedded pairs of `solver.method` (1 Dormand-Prince 5(4), 2 Bogacki-Shampine
//! 3(2)): they agree within 0.001 mm (and 0.01 bar) on strokes with reversal, stick and hold, BS3(2)
//! keeps the call-splitting independence and the agreement with the 1 us RK4 reference,
//! a plant of either method continues bit-identically from a clone, and the FMU exposes
//! the choice as an Integer parameter with range 1..2.

use fmu::model_description::{Value, ValueType};
use fmu_testing::Harness;
use plant_fmu::model::params::{BAR, METHOD_BOGACKI_SHAMPINE, METHOD_DORMAND_PRINCE};
use plant_fmu::model::{Plant, PlantOutputs, PlantParams};

const METHODS: [i32; 2] = [METHOD_DORMAND_PRINCE, METHOD_BOGACKI_SHAMPINE];

/// 0.001 mm: 10x inside the 0.01 mm accuracy criterion of issue 7.
mod common;
use common::reversal_and_hold;

const AGREEMENT: f64 = 1e-6;

/// The open-loop SIM5 stroke (valve 2 to exhaust at 0, to the end stop), 1 ms calls.
fn sim5_stroke(method: i32) -> Vec<PlantOutputs> {
    let mut plant = Plant::new(PlantParams { method, ..PlantParams::sim5() }, 0.0).unwrap();
    plant.command_valves(false, true);
    (1..=1500)
        .map(|i| {
            plant.advance_to(i as f64 * 1e-3).unwrap();
            plant.outputs()
        })
        .collect()
}

fn max_dx(a: &[PlantOutputs], b: &[PlantOutputs]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter().zip(b).map(|(a, b)| (a.x - b.x).abs()).fold(0.0, f64::max)
}

fn max_dp(a: &[PlantOutputs], b: &[PlantOutputs]) -> f64 {
    a.iter().zip(b).map(|(a, b)| (a.p1 - b.p1).abs().max((a.p2 - b.p2).abs())).fold(0.0, f64::max)
}

#[test]
fn both_methods_agree_within_a_micrometre() {
    let with = |method| PlantParams { method, ..PlantParams::default() };
    let (pd, dp5) = reversal_and_hold(with(METHOD_DORMAND_PRINCE), 1e-3);
    let (pb, bs3) = reversal_and_hold(with(METHOD_BOGACKI_SHAMPINE), 1e-3);
    let (dx, dp) = (max_dx(&dp5, &bs3), max_dp(&dp5, &bs3));
    println!("reversal and hold: DP5 vs BS3 max dx {dx:e} m, dp {dp:e} Pa");
    assert!(dx <= AGREEMENT, "{dx}");
    assert!(dp <= 0.01 * BAR, "{dp}");
    assert!(pd.friction_reversed() && pb.friction_reversed());
    assert!(dp5.last().unwrap().stuck && bs3.last().unwrap().stuck);

    let (a, b) = (sim5_stroke(METHOD_DORMAND_PRINCE), sim5_stroke(METHOD_BOGACKI_SHAMPINE));
    let dx = max_dx(&a, &b);
    println!("SIM5 stroke: DP5 vs BS3 max dx {dx:e} m");
    assert!(dx <= AGREEMENT, "{dx}");
    assert_eq!(a.last().unwrap().x, b.last().unwrap().x, "both reach the end stop");
}

#[test]
fn bogacki_shampine_matches_the_rk4_reference() {
    // The reversal-and-hold run against RK4 at 2 us over the same model.
    let params = PlantParams { method: METHOD_BOGACKI_SHAMPINE, ..PlantParams::default() };
    let (_, bs3) = reversal_and_hold(params.clone(), 1e-3);
    let mut reference = Plant::new(params, 0.0).unwrap();
    let mut worst: f64 = 0.0;
    for (i, o) in bs3.iter().enumerate() {
        let t = i as f64 * 1e-3;
        if (0.4 - 1e-12..0.8 - 1e-12).contains(&t) {
            reference.command_valves(true, false);
        } else if t >= 0.8 - 1e-12 {
            reference.command_valves(false, false);
        } else {
            reference.command_valves(false, true);
        }
        reference.advance_reference((i + 1) as f64 * 1e-3, 2e-6).unwrap();
        worst = worst.max((reference.outputs().x - o.x).abs());
    }
    println!("BS3 vs RK4 2 us: max dx {worst:e} m");
    assert!(worst <= AGREEMENT, "{worst}");
}

#[test]
fn bogacki_shampine_does_not_depend_on_call_splitting() {
    let limit_x = 0.05e-3;
    let limit_p = 0.01 * BAR;
    let params = PlantParams { method: METHOD_BOGACKI_SHAMPINE, ..PlantParams::default() };
    let (_, coarse) = reversal_and_hold(params.clone(), 1e-3);
    let (_, fine) = reversal_and_hold(params, 1e-4);
    let fine: Vec<PlantOutputs> = fine.iter().skip(9).step_by(10).copied().collect();
    let (dx, dp) = (max_dx(&coarse, &fine), max_dp(&coarse, &fine));
    println!("BS3 splitting, reversal and hold, 1 ms vs 0.1 ms: dx {dx:e} m, dp {dp:e} Pa");
    assert!(dx <= limit_x && dp <= limit_p, "{dx} {dp}");

    // SIM5 stroke: 1 ms calls vs 0.1 ms calls vs one 1 s call.
    let run = |dt: f64| {
        let mut plant =
            Plant::new(PlantParams { method: METHOD_BOGACKI_SHAMPINE, ..PlantParams::sim5() }, 0.0).unwrap();
        plant.command_valves(false, true);
        let n = (1.0 / dt).round() as usize;
        let mut out = Vec::new();
        for i in 1..=n {
            plant.advance_to(i as f64 * dt).unwrap();
            out.push(plant.outputs());
        }
        out
    };
    let coarse = run(1e-3);
    let fine: Vec<PlantOutputs> = run(1e-4).iter().skip(9).step_by(10).copied().collect();
    let one = run(1.0);
    let (dx, dp) = (max_dx(&coarse, &fine), max_dp(&coarse, &fine));
    let (dx1, dp1) = (max_dx(&one, &coarse[999..]), max_dp(&one, &coarse[999..]));
    println!(
        "BS3 splitting, SIM5: 1 ms vs 0.1 ms dx {dx:e} m, dp {dp:e} Pa; 1 s call vs 1 ms dx {dx1:e} m, dp {dp1:e} Pa"
    );
    assert!(dx <= limit_x && dp <= limit_p, "{dx} {dp}");
    assert!(dx1 <= limit_x && dp1 <= limit_p, "{dx1} {dp1}");
}

#[test]
fn either_method_continues_bit_identically_from_a_clone() {
    for method in METHODS {
        let mut a = Plant::new(PlantParams { method, ..PlantParams::default() }, 0.0).unwrap();
        a.command_valves(false, true);
        a.advance_to(0.2345).unwrap();
        let mut b = a.clone();
        for plant in [&mut a, &mut b] {
            plant.command_valves(true, false);
            plant.advance_to(0.7).unwrap();
        }
        assert_eq!(a.outputs(), b.outputs(), "method {method}");
        assert_eq!(a.integrated_valve_mass(), b.integrated_valve_mass(), "method {method}");
    }
}

#[test]
fn unknown_methods_are_refused() {
    for method in [0, 3, -1, i32::MAX] {
        let e = Plant::new(PlantParams { method, ..PlantParams::default() }, 0.0).unwrap_err();
        assert_eq!(e.name, "solver.method", "{method}");
    }
}

#[test]
fn fmu_exposes_the_method_as_an_integer_parameter() {
    let h = Harness::new(fmu_testing::exports!(plant_fmu));
    let vr = h.vr("solver.method");
    assert_eq!(vr, plant_fmu::vr("solver.method"));
    let v = h.info().variable(vr).unwrap();
    assert_eq!(v.value_type, ValueType::Integer);
    assert_eq!((v.range.min(), v.range.max()), (Some(1.0), Some(2.0)));
    assert_eq!(v.start, Some(Value::Integer(PlantParams::default().method)));
    assert!(!v.description.is_empty());

    // Both methods run through the FMI layer and give the model's results.
    let x_vr = h.vr("piston.x");
    let v2 = h.vr("valve2.toExhaust");
    for method in METHODS {
        let i = h.instantiate("method");
        i.init(0.0, &[(vr, Value::Integer(method))]);
        assert_eq!(i.integer(vr), method);
        fmu_testing::ok(i.set_boolean(v2, true));
        for k in 0..300 {
            fmu_testing::ok(i.do_step(k as f64 * 1e-3, 1e-3));
        }
        let mut plant = Plant::new(PlantParams { method, ..PlantParams::default() }, 0.0).unwrap();
        plant.command_valves(false, true);
        for k in 0..300 {
            // The end time as the layer computes it (t + h).
            plant.advance_to(k as f64 * 1e-3 + 1e-3).unwrap();
        }
        assert_eq!(i.real(x_vr), plant.outputs().x, "method {method}");
        i.free();
    }

    // Outside 1..2: refused when set (declared range) or at initialisation.
    let i = h.instantiate("bad");
    assert_ne!(i.set_integer(vr, 3), fmu::ffi::fmi2Status::fmi2OK);
    i.free();
}
