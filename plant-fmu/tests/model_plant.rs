//! Plant-level tests of the physics model (no FMI): mass balance, call splitting,
//! the open-loop strokes of Tables 3.2-3.4, stick/slip, end stops and the delay line.

mod common;
use common::reversal_and_hold;
use plant_fmu::model::chamber::GasParams;
use plant_fmu::model::params::BAR;
use plant_fmu::model::valve::ValveParams;
use plant_fmu::model::{Plant, PlantOutputs, PlantParams};

/// One sample of a run.
#[derive(Clone, Copy, Debug)]
struct Sample {
    t: f64,
    o: PlantOutputs,
}

/// Open-loop stroke of section 3.5 (closed mode, exhaust valve 2 switched at the start):
/// advance in `dt` chunks until `t_max`, sampling after every chunk.
fn open_loop(params: PlantParams, dt: f64, t_max: f64) -> (Plant, Vec<Sample>) {
    let mut plant = Plant::new(params, 0.0).unwrap();
    plant.command_valves(false, true);
    let n = (t_max / dt).round() as usize;
    let mut out = Vec::with_capacity(n);
    for i in 1..=n {
        plant.advance_to(i as f64 * dt).unwrap();
        out.push(Sample { t: plant.time(), o: plant.outputs() });
    }
    (plant, out)
}

/// First sample time at which x reached `x` (m).
fn time_to_reach(run: &[Sample], x: f64) -> Option<f64> {
    run.iter().find(|s| s.o.x >= x).map(|s| s.t)
}

fn max_by(run: &[Sample], f: impl Fn(&PlantOutputs) -> f64) -> f64 {
    run.iter().map(|s| f(&s.o)).fold(f64::NEG_INFINITY, f64::max)
}

fn min_by(run: &[Sample], f: impl Fn(&PlantOutputs) -> f64) -> f64 {
    run.iter().map(|s| f(&s.o)).fold(f64::INFINITY, f64::min)
}

// ---------------------------------------------------------------------------------------
// 1. Mass conservation

#[test]
fn isothermal_mass_balance_over_a_full_stroke() {
    // SIM1-SIM5 set-up (x0 = 0, both chambers at 6.4 bar, valve 2 to exhaust at t = 0)
    // with n = 1, for which p V / (R T) is the gas mass exactly (section 3.3.1).
    let mut params = PlantParams::sim5();
    params.gas.polytropic = 1.0;
    let plant0 = Plant::new(params.clone(), 0.0).unwrap();
    let m0 = plant0.chamber_gas_masses();
    let (plant, run) = open_loop(params.clone(), 1e-3, 1.6);
    assert_eq!(plant.outputs().x, params.stroke, "the stroke must be completed");
    let m = plant.chamber_gas_masses();
    let flow = plant.integrated_valve_mass();
    let mut worst: f64 = 0.0;
    for i in 0..2 {
        let dm = m[i] - m0[i];
        assert!(flow[i].abs() > 1e-4, "chamber {i} exchanged mass");
        let rel = (dm - flow[i]).abs() / flow[i].abs();
        worst = worst.max(rel);
        assert!(rel < 1e-3, "chamber {i}: dm {dm} vs flow {}", flow[i]);
    }
    // Chamber 2 lost mass, chamber 1 gained.
    assert!(flow[0] > 0.0 && flow[1] < 0.0);
    assert!(run.len() > 1000);
    println!("mass balance: worst relative error {worst:e}");
}

// ---------------------------------------------------------------------------------------
// 2. Call-splitting independence

fn assert_close(a: &PlantOutputs, b: &PlantOutputs, t: f64) -> (f64, f64) {
    let dx = (a.x - b.x).abs();
    let dp = (a.p1 - b.p1).abs().max((a.p2 - b.p2).abs());
    assert!(dx <= 0.05e-3, "t = {t}: x {} vs {}", a.x, b.x);
    assert!(dp <= 0.01 * BAR, "t = {t}: p {} {} vs {} {}", a.p1, a.p2, b.p1, b.p2);
    (dx, dp)
}

#[test]
fn result_does_not_depend_on_call_splitting() {
    let params = PlantParams::sim5();
    let (_, coarse) = open_loop(params.clone(), 1e-3, 1.5);
    let (_, fine) = open_loop(params.clone(), 1e-4, 1.5);
    let (mut worst_dx, mut worst_dp) = (0.0f64, 0.0f64);
    for (i, c) in coarse.iter().enumerate() {
        let f = &fine[(i + 1) * 10 - 1];
        assert!((f.t - c.t).abs() < 1e-12);
        let (dx, dp) = assert_close(&c.o, &f.o, c.t);
        worst_dx = worst_dx.max(dx);
        worst_dp = worst_dp.max(dp);
    }
    // One 1 s call.
    let mut one = Plant::new(params, 0.0).unwrap();
    one.command_valves(false, true);
    one.advance_to(1.0).unwrap();
    let c = &coarse[999];
    assert_eq!(c.t, 1.0);
    let (dx1, dp1) = assert_close(&one.outputs(), &c.o, 1.0);
    println!(
        "splitting: 1 ms vs 0.1 ms worst dx {worst_dx:e} m, dp {worst_dp:e} Pa; 1 s call vs 1 ms: dx {dx1:e} m, dp {dp1:e} Pa"
    );
}

#[test]
fn splitting_with_reversal_and_hold() {
    // Commands at fixed times (motion, reversal, hold), sampled at 1 ms and 0.1 ms.
    let run = |dt: f64| reversal_and_hold(PlantParams::default(), dt);
    let (pc, coarse) = run(1e-3);
    let (pf, fine) = run(1e-4);
    for (i, c) in coarse.iter().enumerate() {
        assert_close(c, &fine[(i + 1) * 10 - 1], (i + 1) as f64 * 1e-3);
    }
    assert!(pc.friction_reversed() && pf.friction_reversed());
}

// ---------------------------------------------------------------------------------------
// 3. Open-loop strokes of Tables 3.2-3.4

#[test]
fn sim5_full_stroke_time_and_shape() {
    let params = PlantParams::sim5();
    let (plant, run) = open_loop(params.clone(), 1e-3, 2.0);
    let t_full = time_to_reach(&run, params.stroke).expect("reaches the end stop");
    let v_peak = max_by(&run, |o| o.v);
    let stroke_part: Vec<Sample> = run.iter().copied().filter(|s| s.t <= t_full).collect();
    let p1_min = min_by(&stroke_part, |o| o.p1);
    let p2_min = min_by(&stroke_part, |o| o.p2);
    println!(
        "SIM5: full stroke {t_full:.3} s, peak v {v_peak:.4} m/s, min p1 {:.3} bar, min p2 {:.3} bar",
        p1_min / BAR,
        p2_min / BAR
    );
    assert!((0.8..=1.4).contains(&t_full), "full stroke in {t_full} s");
    // Nothing moves before the 50 ms solenoid dead time of SIM5.
    assert!(run.iter().filter(|s| s.t < 0.05).all(|s| s.o.x == 0.0 && s.o.stuck));
    // At the stop: x exactly L, at rest, and it stays there.
    let end = plant.outputs();
    assert_eq!(end.x, params.stroke);
    assert_eq!(end.v, 0.0);
    assert!(end.stuck);
    assert!(run.iter().all(|s| s.o.x <= params.stroke && s.o.x >= 0.0));
    // Pressures physical: above exhaust, not above the initial supply.
    assert!(run.iter().all(|s| s.o.p1 >= params.exhaust_pressure * 0.99 && s.o.p1 <= params.supply_pressure * 1.001));
    assert!(p2_min > params.exhaust_pressure);
}

/// Acceleration-phase measures: time to the first 20 mm and the peak acceleration.
fn start_measures(params: PlantParams) -> (f64, f64, f64) {
    let (_, run) = open_loop(params.clone(), 1e-3, 2.5);
    let t20 = time_to_reach(&run, 0.02).unwrap();
    let a_peak = max_by(&run, |o| o.a);
    let t_full = time_to_reach(&run, params.stroke).unwrap();
    (t20, a_peak, t_full)
}

#[test]
fn heavier_mass_accelerates_more_slowly() {
    // SIM8 (17 kg), SIM5 (37 kg), SIM7 (47 kg) masses, other SIM5 settings equal.
    let m = |kg: f64| start_measures(PlantParams { mass: kg, ..PlantParams::sim5() });
    let (l, n, h) = (m(17.0), m(37.0), m(47.0));
    println!("mass 17/37/47 kg: t(20 mm) {:.3}/{:.3}/{:.3} s, peak a {:.2}/{:.2}/{:.2}", l.0, n.0, h.0, l.1, n.1, h.1);
    assert!(l.0 < n.0 && n.0 < h.0);
    assert!(l.1 > n.1 && n.1 > h.1);
}

#[test]
fn lower_supply_pressure_moves_more_slowly() {
    // SIM9: supply and initial chamber pressures 4.80 bar instead of 6.4.
    let low =
        PlantParams { supply_pressure: 4.8 * BAR, p1_initial: 4.8 * BAR, p2_initial: 4.8 * BAR, ..PlantParams::sim5() };
    let (l, n) = (start_measures(low), start_measures(PlantParams::sim5()));
    println!("supply 4.8/6.4 bar: t(20 mm) {:.3}/{:.3} s, full stroke {:.3}/{:.3} s", l.0, n.0, l.2, n.2);
    assert!(l.0 > n.0);
    assert!(l.2 > n.2);
}

/// Velocity oscillation during the stroke: total variation of v beyond what a
/// monotone rise would need, while clear of the end stop.
fn velocity_oscillation(run: &[Sample], stroke: f64) -> f64 {
    let part: Vec<&Sample> = run.iter().filter(|s| s.o.x < stroke - 0.005 && !s.o.stuck).collect();
    let tv: f64 = part.windows(2).map(|w| (w[1].o.v - w[0].o.v).abs()).sum();
    let rise = part.last().unwrap().o.v - part.first().unwrap().o.v;
    tv - rise.abs()
}

#[test]
fn start_from_50_mm_is_more_oscillatory() {
    // Section 3.5.2 (SIM6/EXP2): from 50 mm the model's response is "considerably more
    // oscillatory" than from the bump stop, while the average slope of the position is similar.
    let from0 = PlantParams::sim5();
    let from50 = PlantParams { x0: 0.05, ..PlantParams::sim5() };
    let (_, r0) = open_loop(from0.clone(), 1e-3, 2.0);
    let (_, r50) = open_loop(from50.clone(), 1e-3, 2.0);
    let (o0, o50) = (velocity_oscillation(&r0, from0.stroke), velocity_oscillation(&r50, from50.stroke));
    // Average slope over 100 mm once moving: from the 10 mm to the 110 mm point of each run.
    let slope =
        |r: &[Sample], x0: f64| 0.1 / (time_to_reach(r, x0 + 0.11).unwrap() - time_to_reach(r, x0 + 0.01).unwrap());
    let (s0, s50) = (slope(&r0, 0.0), slope(&r50, 0.05));
    println!("velocity oscillation x0=0: {o0:.4} m/s, x0=50 mm: {o50:.4} m/s; mean slope {s0:.3} vs {s50:.3} m/s");
    assert!(o50 > 0.05, "start from 50 mm oscillates ({o50})");
    assert!(o50 > 5.0 * o0, "{o50} vs {o0}");
    assert!((s50 / s0 - 1.0).abs() < 0.25);
}

/// SIM10-SIM12 set-up (Table 3.4): start at 50 mm, valve 2 to exhaust; when the piston
/// reaches 150 mm (the 100 mm "piston step") both valves are switched to reverse the motion.
fn reversal_run(params: PlantParams) -> (Vec<Sample>, f64, Vec<bool>) {
    let mut plant = Plant::new(params, 0.0).unwrap();
    plant.command_valves(false, true);
    let mut out = Vec::new();
    let mut flags = Vec::new();
    let mut t_switch = f64::NAN;
    for i in 1..=900 {
        plant.advance_to(i as f64 * 1e-3).unwrap();
        let o = plant.outputs();
        if t_switch.is_nan() && o.x >= 0.150 {
            t_switch = plant.time();
            plant.command_valves(true, false);
        }
        out.push(Sample { t: plant.time(), o });
        flags.push(plant.friction_reversed());
    }
    (out, t_switch, flags)
}

fn sim11() -> PlantParams {
    PlantParams {
        x0: 0.05,
        supply_pressure: 6.30 * BAR,
        p1_initial: 6.30 * BAR,
        p2_initial: 6.30 * BAR,
        coulomb_friction: 10.0,
        static_friction: 10.0,
        viscous_friction: 75.0,
        viscous_friction_reversed: 75.0,
        pressure_friction: 30e-5,
        valve: ValveParams { first_delay: 0.030, ..ValveParams::default() },
        ..PlantParams::default()
    }
}

#[test]
fn sim12_reversal_switches_viscous_friction() {
    let p12 = PlantParams { viscous_friction_reversed: 375.0, ..sim11() };
    let (r11, ts11, _) = reversal_run(sim11());
    let (r12, ts12, flags) = reversal_run(p12.clone());
    assert!(ts12 > 0.2 && ts12 < 0.8, "switch at {ts12}");
    // The latch flips exactly when the velocity turns negative and never clears.
    let first_neg = r12.iter().position(|s| s.o.v < 0.0).expect("motion reverses");
    assert!(r12[first_neg].t > ts12 + 0.010, "reversal after the 10 ms switching delay");
    assert!(flags[..first_neg].iter().all(|&f| !f));
    assert!(flags[first_neg..].iter().all(|&f| f));
    // While sliding downward the friction output follows eq 13 with C_FV = 375.
    let s = r12.iter().find(|s| s.o.v < -0.05).expect("moves downward");
    let expected = -(10.0 + 375.0 * s.o.v.abs() + 30e-5 * s.o.dp.abs());
    assert!((s.o.friction - expected).abs() < 1e-6, "{} vs {expected}", s.o.friction);
    // The higher friction damps the first negative velocity peak (section 3.6.1, fig 3.25).
    let after = |r: &[Sample], ts: f64| r.iter().filter(|s| s.t > ts).map(|s| s.o.v).fold(f64::INFINITY, f64::min);
    let (vneg11, vneg12) = (after(&r11, ts11), after(&r12, ts12));
    let fr_after = |r: &[Sample], ts: f64| {
        r.iter().filter(|s| s.t > ts && s.o.v < 0.0).map(|s| s.o.friction.abs()).fold(0.0, f64::max)
    };
    println!(
        "SIM11/SIM12: switch at {ts11:.3}/{ts12:.3} s, first negative peak {vneg11:.3}/{vneg12:.3} m/s, peak friction after reversal {:.1}/{:.1} N",
        fr_after(&r11, ts11),
        fr_after(&r12, ts12)
    );
    assert!(vneg12 > vneg11, "{vneg12} vs {vneg11}");
    assert!(fr_after(&r12, ts12) > 1.5 * fr_after(&r11, ts11));
}

// ---------------------------------------------------------------------------------------
// 4. Stick / slip

fn braked() -> PlantParams {
    // Pressures balanced (equal chambers at mid stroke, both at supply).
    PlantParams { brake_coulomb: 250.0, brake_static_ratio: 1.2, x0: 0.15, ..PlantParams::default() }
}

#[test]
fn below_breakaway_the_piston_stays_exactly_still() {
    let p = braked();
    let mut plant = Plant::new(p.clone(), 0.0).unwrap();
    plant.set_external_force(100.0);
    for i in 1..=1000 {
        plant.advance_to(i as f64 * 1e-3).unwrap();
        let o = plant.outputs();
        assert_eq!(o.x.to_bits(), p.x0.to_bits());
        assert_eq!(o.v, 0.0);
        assert!(o.stuck);
        assert!((o.friction - (100.0 + p.piston_area * o.dp)).abs() < 1e-9, "static friction balances");
    }
    // Also with a one-second call.
    plant.advance_to(2.0).unwrap();
    assert_eq!(plant.outputs().x.to_bits(), p.x0.to_bits());
}

#[test]
fn above_breakaway_the_piston_moves_then_sticks_again() {
    let p = braked();
    let mut plant = Plant::new(p.clone(), 0.0).unwrap();
    plant.advance_to(0.1).unwrap();
    // Break-away = 22 (actuator) + 300 (brake) at dp = 0: 330 N beats it.
    plant.set_external_force(330.0);
    assert!(!plant.outputs().stuck);
    plant.advance_to(0.2).unwrap();
    let moving = plant.outputs();
    assert!(moving.x > p.x0 && moving.v > 0.0);
    // Sliding friction is the lower Coulomb level (250 + 22 + C_FP|dp| + C_FV v).
    let expected = 272.0 + p.pressure_friction * moving.dp.abs() + p.viscous_friction * moving.v;
    assert!((moving.friction - expected).abs() < 1e-6);
    // Remove the force: the brake stops the piston and it stays exactly there.
    plant.set_external_force(0.0);
    plant.advance_to(0.5).unwrap();
    let stopped = plant.outputs();
    assert!(stopped.stuck);
    assert_eq!(stopped.v, 0.0);
    plant.advance_to(1.5).unwrap();
    assert_eq!(plant.outputs().x.to_bits(), stopped.x.to_bits());
}

#[test]
fn pressure_driven_breakaway_happens_at_the_breakaway_force() {
    // With the brake, exhausting chamber 2 raises A dp until it beats the break-away force.
    let p = braked();
    let mut plant = Plant::new(p.clone(), 0.0).unwrap();
    plant.command_valves(false, true);
    let mut prev = plant.outputs();
    for i in 1..=5000 {
        plant.advance_to(i as f64 * 1e-4).unwrap();
        let o = plant.outputs();
        if !o.stuck {
            // At the step where it broke away, the drive had reached F_break (to within the
            // growth of A dp over one 0.1 ms sample).
            let fb = |o: &PlantOutputs| 22.0 + 300.0 + p.pressure_friction * o.dp.abs();
            assert!(p.piston_area * prev.dp <= fb(&prev) + 1e-9);
            assert!(p.piston_area * o.dp >= fb(&o) - 1e-6);
            return;
        }
        assert_eq!(o.x.to_bits(), p.x0.to_bits());
        prev = o;
    }
    panic!("never broke away");
}

#[test]
fn end_stop_is_inelastic_and_holds() {
    let p = PlantParams { x0: 0.28, ..PlantParams::default() };
    let mut plant = Plant::new(p.clone(), 0.0).unwrap();
    plant.command_valves(false, true);
    plant.advance_to(0.5).unwrap();
    let o = plant.outputs();
    assert_eq!(o.x, p.stroke);
    assert_eq!(o.v, 0.0);
    assert!(o.stuck);
    assert_eq!(o.friction, 0.0, "the stop, not friction, carries the pressure force");
    plant.advance_to(1.5).unwrap();
    assert_eq!(plant.outputs().x, p.stroke);
    // Reverse: it leaves the stop toward the bump stop and lands exactly on 0.
    plant.command_valves(true, false);
    plant.advance_to(4.0).unwrap();
    assert_eq!(plant.outputs().x, 0.0);
}

#[test]
fn reversal_right_at_the_stop_stays_inside() {
    // Found by the proptest: break away from the bump stop and reverse the force at once.
    let p = PlantParams {
        x0: 0.0,
        gas: GasParams { polytropic: 1.0, ..GasParams::default() },
        valve: ValveParams { first_delay: 0.0, switch_delay: 0.0, ..ValveParams::default() },
        ..PlantParams::default()
    };
    let mut plant = Plant::new(p, 0.0).unwrap();
    plant.set_external_force(-1636.9);
    plant.advance_to(0.7).unwrap();
    plant.set_external_force(1165.8);
    assert!(!plant.outputs().stuck);
    plant.set_external_force(-889.0);
    plant.advance_to(0.7 + 1e-5).unwrap();
    let o = plant.outputs();
    assert!(o.x >= 0.0 && o.stuck && o.v == 0.0, "{o:?}");
}

// ---------------------------------------------------------------------------------------
// 6. Delay line through the plant

#[test]
fn valve_delays_in_the_plant() {
    let p = PlantParams::default();
    let mut plant = Plant::new(p.clone(), 10.0).unwrap(); // arbitrary start time
    plant.command_valves(false, true);
    plant.advance_to(10.0 + p.valve.first_delay - 1e-6).unwrap();
    assert_eq!(plant.valve_positions(), [false, false]);
    // Only the small back-flow that lets chamber 2 follow the falling supply (0.17 bar/s).
    assert!(plant.outputs().mdot2 > -5e-4, "no exhaust flow yet");
    plant.advance_to(10.0 + p.valve.first_delay).unwrap();
    assert_eq!(plant.valve_positions(), [false, true]);
    assert!(plant.outputs().mdot2 < -5e-3, "exhausting (choked)");
    // A later change (reversal) takes the switching delay.
    plant.advance_to(10.3).unwrap();
    plant.command_valves(true, false);
    plant.command_valves(true, false); // unchanged: no-op
    assert_eq!(plant.valves().line(0).pending_len(), 1);
    plant.advance_to(10.3 + p.valve.switch_delay - 1e-6).unwrap();
    assert_eq!(plant.valve_positions(), [false, true]);
    plant.advance_to(10.3 + p.valve.switch_delay).unwrap();
    assert_eq!(plant.valve_positions(), [true, false]);
    // Hold, let it take effect, then a new move: first-actuation delay again.
    plant.command_valves(false, false);
    plant.advance_to(10.5).unwrap();
    assert_eq!(plant.valve_positions(), [false, false]);
    plant.command_valves(true, false);
    let t = plant.time();
    assert_eq!(plant.valves().line(0).next_time(), Some(t + p.valve.first_delay));
}

// ---------------------------------------------------------------------------------------
// Snapshots

#[test]
fn plant_is_serde_serialisable() {
    fn check<T: serde::Serialize + serde::de::DeserializeOwned>() {}
    check::<Plant>();
    check::<PlantParams>();
}

#[test]
fn clone_continues_bit_identically() {
    let mut a = Plant::new(PlantParams::default(), 0.0).unwrap();
    a.command_valves(false, true);
    a.advance_to(0.2345).unwrap();
    let mut b = a.clone();
    for plant in [&mut a, &mut b] {
        plant.command_valves(true, false);
        plant.advance_to(0.7).unwrap();
    }
    assert_eq!(a.outputs(), b.outputs());
    assert_eq!(a.integrated_valve_mass(), b.integrated_valve_mass());
}

#[test]
fn refuses_bad_parameters_and_times() {
    let e = Plant::new(PlantParams { mass: -1.0, ..PlantParams::default() }, 0.0).unwrap_err();
    assert_eq!(e.to_string(), "load.m = -1: allowed range [0.001, 100000]");
    let mut plant = Plant::new(PlantParams::default(), 0.0).unwrap();
    plant.advance_to(0.1).unwrap();
    let before = plant.outputs();
    assert!(plant.advance_to(0.05).is_err());
    assert!(plant.advance_to(f64::NAN).is_err());
    assert!(plant.advance_to(f64::INFINITY).is_err());
    assert_eq!(plant.outputs(), before);
    assert_eq!(plant.time(), 0.1);
    plant.advance_to(0.1).unwrap();
    plant.set_external_force(f64::NAN);
    assert_eq!(plant.external_force(), 0.0);
}
