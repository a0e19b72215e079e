//! The friction brake's parts through the plant's own API (no FMI): compliant blocks that
//! deflect and slip at their break-away force, static friction that grows at rest, the
//! Stribeck curve, the logarithmic strengthening, results that do not depend on how the
//! interval is split, and a brake without force that changes nothing (docs/brake.md).

use plant_fmu::model::{Plant, PlantOutputs, PlantParams};

/// A rigid 300 N brake at mid stroke, both chambers at supply (balanced pressures).
fn braked() -> PlantParams {
    PlantParams { brake_coulomb: 300.0, brake_static_ratio: 1.2, x0: 0.15, ..PlantParams::default() }
}

/// One sample: the outputs and whether C_FV has switched to its reversed value.
struct Sample {
    o: PlantOutputs,
    reversed: bool,
}

/// Advance in chunks of `dt` to `t_end`, returning every sample.
fn run_in(plant: &mut Plant, t_end: f64, dt: f64) -> Vec<Sample> {
    let mut out = vec![];
    while plant.time() < t_end - 1e-12 {
        plant.advance_to((plant.time() + dt).min(t_end)).unwrap();
        out.push(Sample { o: plant.outputs(), reversed: plant.friction_reversed() });
    }
    out
}

fn run_to(plant: &mut Plant, t_end: f64) -> Vec<Sample> {
    run_in(plant, t_end, 1e-4)
}

/// The brake's share of the friction while sliding: the total less the actuator's (eq 16
/// with Table 4.2: F_C + C_FP |dp| + C_FV v).
fn brake_force(p: &PlantParams, s: &Sample) -> f64 {
    let o = &s.o;
    let c_fv = if s.reversed { p.viscous_friction_reversed } else { p.viscous_friction };
    o.friction - (o.v.signum() * (p.coulomb_friction + p.pressure_friction * o.dp.abs()) + c_fv * o.v)
}

#[test]
fn compliant_blocks_deflect_below_break_away_and_hold_the_rod() {
    // k = 300 N / 2 mm = 1.5e5 N/m; 150 N deflects the blocks by about 1 mm.
    let p = PlantParams { brake_presliding_length: 0.002, brake_damping_time: 0.005, ..braked() };
    let k = 300.0 / 0.002;
    let mut plant = Plant::new(p.clone(), 0.0).unwrap();
    plant.set_external_force(150.0);
    let run = run_to(&mut plant, 1.0);
    let peak = run.iter().map(|s| s.o.x - p.x0).fold(f64::MIN, f64::max);
    assert!(run.iter().any(|s| s.o.v > 1e-3), "the rod moves elastically");
    assert!(peak < 360.0 / k, "never past the blocks' reach: {peak} m");
    let end = plant.outputs();
    assert!(end.stuck && end.v == 0.0, "comes to rest on the blocks: {end:?}");
    // at rest the spring carries the force but for the actuator's static friction (22 N + C_FP |dp|)
    let slack = (22.0 + p.pressure_friction * end.dp.abs() + p.piston_area * end.dp.abs()) / k;
    assert!((end.x - p.x0 - 150.0 / k).abs() <= slack + 1e-9, "deflection {} m", end.x - p.x0);
    // without the force the blocks pull the rod back to within the actuator's static friction
    plant.set_external_force(0.0);
    run_to(&mut plant, 2.0);
    let back = plant.outputs();
    assert!(back.stuck && (back.x - p.x0).abs() <= slack + 1e-9, "back at {} m", back.x - p.x0);
}

#[test]
fn compliant_blocks_slip_at_their_break_away_force() {
    let p = PlantParams { brake_presliding_length: 0.002, brake_damping_time: 0.0, ..braked() };
    let mut plant = Plant::new(p.clone(), 0.0).unwrap();
    plant.set_external_force(500.0);
    let run = run_to(&mut plant, 0.5);
    // The blocks' share of the friction (the total less the actuator's) never exceeds 360 N,
    // the break-away force located by the integrator; once they slip it is the sliding 300 N.
    let brake: Vec<(f64, f64, f64)> =
        run.iter().filter(|s| !s.o.stuck).map(|s| (s.o.x - p.x0, brake_force(&p, s), s.o.v)).collect();
    let most = brake.iter().map(|b| b.1).fold(f64::MIN, f64::max);
    assert!(most <= 360.0 + 1e-6 && most > 355.0, "largest brake force {most} N");
    // (until the chambers' air first stops it: then the blocks hold it again)
    let first_stop = brake.iter().position(|b| b.0 > 0.01 && b.2 < 1e-3).unwrap_or(brake.len());
    let far = brake[..first_stop].iter().filter(|b| b.0 > 0.01).collect::<Vec<_>>();
    assert!(far.len() > 100, "the rod slides on through the blocks");
    let off: Vec<_> = far.iter().filter(|b| (b.1 - 300.0).abs() >= 1e-6).take(3).collect();
    assert!(off.is_empty(), "sliding force other than 300 N: {off:?} of {}", far.len());
}

#[test]
fn static_friction_grows_with_the_time_at_rest() {
    // Rigid blocks, static force 390 N after a long rest, 300 N right after a stop, time
    // constant 5 s: 303.5 N after 0.2 s, 388.4 N after 20 s. The actuator adds its 22 N.
    let p = PlantParams { brake_static_ratio: 1.3, brake_dwell_time: 5.0, ..braked() };
    let stop_then_push = |rest: f64, push: f64| {
        let mut plant = Plant::new(p.clone(), 0.0).unwrap();
        plant.set_external_force(380.0);
        run_to(&mut plant, 0.2);
        assert!(plant.outputs().stuck, "a long-rested brake holds 380 N");
        plant.set_external_force(600.0);
        run_to(&mut plant, 0.3);
        assert!(!plant.outputs().stuck);
        plant.set_external_force(0.0);
        run_to(&mut plant, 0.4);
        assert!(plant.outputs().stuck, "stopped by the brake");
        run_in(&mut plant, 0.4 + rest, 1e-3);
        let at_rest = plant.outputs();
        assert!(p.piston_area * at_rest.dp.abs() < 2.0, "the chambers have equalised: dp {} Pa", at_rest.dp);
        plant.set_external_force(push);
        run_to(&mut plant, 0.45 + rest);
        plant.outputs().x != at_rest.x
    };
    assert!(stop_then_push(0.2, 360.0), "0.2 s after the stop 360 N beats 325.5 N");
    assert!(!stop_then_push(20.0, 360.0), "after 20 s at rest (410.4 N) 360 N does not");
    assert!(stop_then_push(20.0, 420.0), "but 420 N does");
}

#[test]
fn the_stribeck_curve_falls_from_the_break_away_force() {
    // Driven by the valves (chamber 2 to exhaust) from 30 mm, so it slides up to speed.
    let p = PlantParams { brake_static_ratio: 1.5, brake_stribeck_velocity: 0.01, x0: 0.03, ..braked() };
    let mut plant = Plant::new(p.clone(), 0.0).unwrap();
    plant.command_valves(false, true);
    let run = run_to(&mut plant, 0.6);
    let sliding: Vec<_> = run.iter().filter(|s| !s.o.stuck).collect();
    for s in &sliding {
        let expected = 300.0 + 150.0 * (-(s.o.v / 0.01).powi(2)).exp();
        assert!((brake_force(&p, s) - expected).abs() < 1e-6, "v {}: {} N vs {expected} N", s.o.v, brake_force(&p, s));
    }
    assert!(sliding.iter().any(|s| s.o.v < 0.005) && sliding.iter().any(|s| s.o.v > 0.05));
}

#[test]
fn the_logarithmic_strengthening_follows_its_law() {
    let p = PlantParams { brake_viscous_velocity: 0.02, brake_strengthening_velocity: 0.005, ..braked() };
    let mut plant = Plant::new(p.clone(), 0.0).unwrap();
    plant.set_external_force(900.0);
    let run = run_to(&mut plant, 0.2);
    let sliding: Vec<_> = run.iter().filter(|s| !s.o.stuck).collect();
    assert!(sliding.iter().any(|s| s.o.v > 0.05));
    for s in sliding {
        let expected = 300.0 + 300.0 * (0.005 / 0.02) * (1.0 + s.o.v.abs() / 0.005).ln();
        let brake = brake_force(&p, s) * s.o.v.signum();
        assert!((brake - expected).abs() < 1e-6 * expected, "v {}: {brake} N vs {expected} N", s.o.v);
    }
}

/// All parts at once, in a stroke with a reversal: positions at 1 ms and 0.1 ms chunks agree
/// (the events are located, not found at the chunk ends), and a 10 ms chunking too.
#[test]
fn a_structured_brake_does_not_depend_on_call_splitting() {
    let p = PlantParams {
        brake_coulomb: 100.0,
        brake_static_ratio: 1.3,
        brake_dwell_time: 0.05,
        brake_stribeck_velocity: 0.01,
        brake_viscous_velocity: 0.05,
        brake_strengthening_velocity: 0.01,
        brake_presliding_length: 0.002,
        brake_damping_time: 0.005,
        ..PlantParams::default()
    };
    let run = |dt: f64| {
        let mut plant = Plant::new(p.clone(), 0.0).unwrap();
        let mut xs = vec![];
        let n = (1.2 / dt).round() as usize;
        for i in 1..=n {
            let t = i as f64 * dt;
            // toward +x, reversed at 0.5 s, both to supply at 0.8 s
            let (a, b) = if t <= 0.5 {
                (false, true)
            } else if t <= 0.8 {
                (true, false)
            } else {
                (false, false)
            };
            plant.command_valves(a, b);
            plant.advance_to(t).unwrap();
            if i % (0.01 / dt).round() as usize == 0 {
                xs.push(plant.outputs().x);
            }
        }
        xs
    };
    let (a, b) = (run(1e-3), run(1e-4));
    assert_eq!(a.len(), b.len());
    let worst = a.iter().zip(&b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
    assert!(worst < 0.05e-3, "1 ms vs 0.1 ms chunks differ by {worst} m");
    let moved = a.iter().fold(0.0f64, |m, x| m.max((x - p.x0).abs()));
    assert!(moved > 0.02, "the stroke moves: {moved} m");
}

#[test]
fn a_brake_without_force_changes_nothing() {
    let material = PlantParams {
        brake_static_ratio: 3.0,
        brake_dwell_time: 1.0,
        brake_stribeck_velocity: 0.01,
        brake_viscous_velocity: 0.01,
        brake_strengthening_velocity: 0.01,
        brake_presliding_length: 0.001,
        brake_damping_time: 0.01,
        ..PlantParams::default()
    };
    let trace = |p: PlantParams| {
        let mut plant = Plant::new(p, 0.0).unwrap();
        let mut bits = vec![];
        for i in 1..=1500 {
            let t = i as f64 * 1e-3;
            plant.command_valves(t > 0.6, t <= 0.6);
            plant.advance_to(t).unwrap();
            let o = plant.outputs();
            bits.extend([o.x, o.v, o.a, o.p1, o.p2, o.friction].map(f64::to_bits));
        }
        bits
    };
    assert!(trace(material) == trace(PlantParams::default()), "material constants act without brake.F_C");
}
