//! One simulated hour of the coupled FMUs at 1 ms (3.6 million communication steps of each
//! FMU through rust-fmi): a new random setpoint every 2 s; every move must end in
//! position, the chamber pressures and the gas content of the chambers must stay bounded
//! without drift, and the process's resident memory must stay flat.
//!
//! The plant exposes no mass outputs, so the gas content is computed from its outputs as
//! p V / (R T) per chamber with V from the position, the dead volumes and the area (the
//! gas mass exactly for isothermal gas; a bounded proxy for the polytropic model).
//! The supply pressure is held constant (source.k = 0): the thesis's receiver empties at
//! 0.17 bar/s, which would leave no supply after 40 s.
//!
//! LONG_RUN_SECONDS shortens (or lengthens) the run.

use conformance::{fmus, rss_bytes, take_messages, Loop, Setup};

/// Uniform numbers in [0, 1) from a xorshift generator: the same setpoints every run.
fn uniform(mut seed: u64) -> impl FnMut() -> f64 {
    move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64
    }
}

#[test]
fn one_hour_of_random_moves() {
    let seconds: u64 = std::env::var("LONG_RUN_SECONDS").ok().and_then(|v| v.parse().ok()).unwrap_or(3600);
    let f = fmus();
    let mut setup = Setup::exp12();
    setup.plant.push(("source.k".into(), 0.0));
    let mut l = Loop::new(f, "long", &setup, 0.0, 1e-3).unwrap();
    let (area, stroke, vd1, vd2) = (
        l.plant.real("cylinder.A"),
        l.plant.real("cylinder.L"),
        l.plant.real("cylinder.V_dead1"),
        l.plant.real("cylinder.V_dead2"),
    );
    let rt = l.plant.real("gas.R") * l.plant.real("gas.T");
    let gas = |x: f64, p1: f64, p2: f64| (p1 * (vd1 + area * x) + p2 * (vd2 + area * (stroke - x))) / rt;

    let mut next = uniform(0x1987_0612);
    let moves = seconds / 2;
    let steps_per_move = 2000;
    let started = std::time::Instant::now();
    let mut rss_after_warmup = 0;
    let (mut p_min, mut p_max) = (f64::INFINITY, f64::NEG_INFINITY);
    let mut end_gas = Vec::with_capacity(moves as usize);
    let mut misses = Vec::new();
    let mut worst_error: f64 = 0.0;
    let mut target = 0.13;
    for m in 0..moves {
        let previous = target;
        target = 0.02 + 0.26 * next();
        l.set_target(target).unwrap();
        for k in 0..steps_per_move {
            l.step().unwrap_or_else(|e| panic!("move {m} ({previous:.4} -> {target:.4} m), step {k}: {e}"));
            if k % 10 == 0 {
                let (p1, p2) = (l.plant.real("chamber1.p"), l.plant.real("chamber2.p"));
                assert!(p1.is_finite() && p2.is_finite());
                p_min = p_min.min(p1.min(p2));
                p_max = p_max.max(p1.max(p2));
            }
        }
        let s = l.sample();
        let error = (s.x - target).abs();
        worst_error = worst_error.max(error);
        if !(s.in_position || error <= 1e-3) {
            misses.push(format!(
                "move {m} at t = {:.0} s: {previous:.4} -> {target:.4} m ended at {:.4} m (error {:.2} mm, mode {})",
                l.time() - 2.0,
                s.x,
                error * 1e3,
                s.mode
            ));
        }
        end_gas.push(gas(s.x, s.p1, s.p2));
        if m == 29 {
            rss_after_warmup = rss_bytes(); // after 60 s
        }
    }
    let rss_end = rss_bytes();
    let wall = started.elapsed();
    let errors: Vec<_> = take_messages("long.").into_iter().filter(|m| m.level == log::Level::Error).collect();
    let n = end_gas.len();
    let tenth = (n / 10).max(1);
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let (gas_first, gas_last) = (mean(&end_gas[..tenth]), mean(&end_gas[n - tenth..]));
    let (gas_min, gas_max) =
        end_gas.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), g| (a.min(*g), b.max(*g)));
    eprintln!(
        "long run: {seconds} s simulated ({moves} moves, {} coupled steps) in {wall:.1?}; {} moves missed; worst final error {:.3} mm; \
         pressures {:.3}..{:.3} bar; chamber gas at move ends {:.3}..{:.3} g, first tenth mean {:.4} g, last tenth {:.4} g; RSS {} KiB after 60 s, {} KiB at the end",
        moves * steps_per_move,
        misses.len(),
        worst_error * 1e3,
        p_min / 1e5,
        p_max / 1e5,
        gas_min * 1e3,
        gas_max * 1e3,
        gas_first * 1e3,
        gas_last * 1e3,
        rss_after_warmup / 1024,
        rss_end / 1024
    );
    assert!(errors.is_empty(), "{errors:?}");
    assert!(misses.is_empty(), "{} of {moves} moves did not end in position:\n{}", misses.len(), misses.join("\n"));
    // the chambers stay bounded: above half the exhaust pressure, below 1.5 x supply (a
    // chamber being compressed by the braking piston rises above supply for a moment)
    let (pe, ps) = (l.plant.real("exhaust.p"), l.plant.real("source.p0"));
    assert!(p_min > 0.5 * pe && p_max < 1.5 * ps, "pressures {p_min}..{p_max} Pa");
    // no drift of the gas content: the move ends of the last tenth hold what the first did
    assert!(
        (gas_last - gas_first).abs() < 0.03 * gas_first,
        "gas content drifted from {gas_first} kg to {gas_last} kg"
    );
    if moves >= 60 {
        let growth = rss_end.saturating_sub(rss_after_warmup);
        assert!(growth < 2 << 20, "RSS grew by {} KiB", growth / 1024);
    }
}
