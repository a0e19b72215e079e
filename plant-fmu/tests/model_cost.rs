//! Cost indication, not a check: `cargo test --release -p plant-fmu --test model_cost -- --ignored --nocapture`.
//! Prints the wall time of one SIM5 stroke at several communication steps and of 3 s of a
//! 1 kHz relay loop (scheme 3 of section 4.4) with and without the brake.

use plant_fmu::model::{Plant, PlantParams};
use std::time::Instant;

fn stroke_cost(dt: f64) {
    let t0 = Instant::now();
    let mut plant = Plant::new(PlantParams::sim5(), 0.0).unwrap();
    plant.command_valves(false, true);
    let n = (1.5 / dt).round() as usize;
    let (mut acc, mut rej, mut ev) = (0, 0, 0);
    for i in 1..=n {
        let s = plant.advance_with_stats(i as f64 * dt).unwrap();
        acc += s.accepted;
        rej += s.rejected;
        ev += s.events;
        std::hint::black_box(plant.outputs());
    }
    println!("dt {dt}: 1.5 s simulated in {:?} ({acc} steps, {rej} rejected, {ev} events)", t0.elapsed());
}

fn relay(brake: f64, tau: f64, kp: f64) {
    let p = PlantParams { brake_coulomb: 0.85 * brake, brake_static_ratio: 1.0 / 0.85, ..PlantParams::default() };
    let mut plant = Plant::new(p, 0.0).unwrap();
    let t0 = Instant::now();
    let (mut acc, mut ev) = (0, 0);
    let mut stuck_ms = 0;
    let mut xs = Vec::with_capacity(3000);
    for i in 0..3000 {
        let o = plant.outputs();
        let e = 0.130 - (o.sensor_x + tau * o.sensor_v + kp * (o.sensor_p1 - o.sensor_p2));
        let c = e > 0.0;
        plant.command_valves(!c, c);
        let s = plant.advance_with_stats((i + 1) as f64 * 1e-3).unwrap();
        acc += s.accepted;
        ev += s.events;
        if plant.outputs().stuck {
            stuck_ms += 1;
        }
        xs.push(plant.outputs().x);
    }
    let tail = &xs[2000..];
    let (mn, mx) = tail.iter().fold((1.0f64, 0.0f64), |(a, b), &x| (a.min(x), b.max(x)));
    println!("relay brake {brake} tau {tau} kp {kp}: {:?}, {acc} steps, {ev} events, stuck {stuck_ms} ms, last 1 s x in [{mn:.4}, {mx:.4}]", t0.elapsed());
}

#[test]
#[ignore = "timing report; run in release with --ignored --nocapture"]
fn cost_indication() {
    stroke_cost(1e-3);
    stroke_cost(1e-4);
    stroke_cost(1e-5);
    relay(0.0, 0.032, 92e-9);
    relay(300.0, 0.001, 3e-9);
    relay(150.0, 0.032, 92e-9);
}
