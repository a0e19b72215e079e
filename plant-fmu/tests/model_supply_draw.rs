//! The supply-draw outputs (`supply.mdot`, `supply.m`): the integral of the one is the
//! other, only chambers on supply draw, and adding them changed no trajectory.

use plant_fmu::model::params::BAR;
use plant_fmu::model::valve::ValveParams;
use plant_fmu::model::{Plant, PlantParams};

/// A closed-loop-like valve sequence: thrust, reversals, short pulses, vent, supply.
fn sequence(k: usize) -> (bool, bool) {
    match k {
        0..=199 => (false, true),
        200..=259 => (true, false),
        260..=299 => (false, true),
        300..=305 | 320..=322 | 340..=341 => (false, true),
        306..=319 | 323..=339 => (true, true),
        342..=599 => (true, true),
        _ => (false, false),
    }
}

#[test]
fn cumulative_draw_is_the_integral_of_the_supply_flow() {
    let mut plant = Plant::new(PlantParams::default(), 0.0).unwrap();
    let h = 1e-4;
    let mut integral = 0.0;
    let mut prev = plant.outputs().supply_mdot;
    for k in 0..8000 {
        let step = k / 10;
        let (a, b) = sequence(step);
        plant.command_valves(a, b);
        plant.advance_to((k + 1) as f64 * h).unwrap();
        let o = plant.outputs();
        integral += 0.5 * (prev + o.supply_mdot) * h;
        prev = o.supply_mdot;
    }
    let o = plant.outputs();
    assert!(o.supply_m > 1e-3, "a stroke draws grams: {} kg", o.supply_m);
    // the trapezoid over 0.1 ms steps misses the jumps at valve switches by at most a few
    // steps' worth of flow
    assert!((integral - o.supply_m).abs() < 2e-3 * o.supply_m, "{integral} vs {}", o.supply_m);
}

#[test]
fn only_chambers_on_supply_draw_and_both_on_supply_draw_what_the_chambers_gain() {
    // both chambers vented from the start: the supply gives nothing
    let mut p = Plant::new(
        PlantParams { valve: ValveParams { first_delay: 0.0, ..ValveParams::default() }, ..PlantParams::default() },
        0.0,
    )
    .unwrap();
    p.command_valves(true, true);
    p.advance_to(0.5).unwrap();
    assert_eq!(p.outputs().supply_m, 0.0);
    assert_eq!(p.outputs().supply_mdot, 0.0);
    // both on supply all the time, chambers below supply pressure: every gram the chambers
    // take came from the supply
    let params = PlantParams { p1_initial: 3.0 * BAR, p2_initial: 3.5 * BAR, x0: 0.15, ..PlantParams::default() };
    let mut p = Plant::new(params, 0.0).unwrap();
    p.advance_to(0.8).unwrap();
    let m = p.integrated_valve_mass();
    let o = p.outputs();
    assert!(o.supply_m > 1e-4);
    assert!((o.supply_m - (m[0] + m[1])).abs() <= 1e-12 * o.supply_m.max(1.0), "{} vs {:?}", o.supply_m, m);
}

#[test]
fn a_restored_plant_continues_its_supply_account() {
    let mut a = Plant::new(PlantParams::default(), 0.0).unwrap();
    for k in 0..250 {
        let (v1, v2) = sequence(k);
        a.command_valves(v1, v2);
        a.advance_to((k + 1) as f64 * 1e-3).unwrap();
    }
    let mut b = a.clone();
    for k in 250..700 {
        let (v1, v2) = sequence(k);
        a.command_valves(v1, v2);
        b.command_valves(v1, v2);
        a.advance_to((k + 1) as f64 * 1e-3).unwrap();
        b.advance_to((k + 1) as f64 * 1e-3).unwrap();
        assert_eq!(a.outputs().supply_m.to_bits(), b.outputs().supply_m.to_bits());
    }
}
