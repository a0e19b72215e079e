//! Cost of the plant's `fmi2DoStep` at 1 ms communication steps, called through the
//! exported C entry points of the plant-fmu rlib (the same code as in the .so).
//!
//!     cargo bench -p plant-fmu --bench plant_step
//!     python3 scripts/bench/summarize.py        # per-step ns and real-time factors
//!
//! Each measured iteration is one replay (fresh instance, untimed set-up and prefix) of a
//! valve command sequence; the timed part is `fmi2SetBoolean` (two valve inputs) +
//! `fmi2DoStep(t, 1 ms)` per communication step. Throughput is in steps, so criterion's
//! "elem/s" is communication steps per second and x 1e-3 the real-time factor.
//! `layer/set_get` times one `fmi2SetBoolean` + one `fmi2GetReal` of four outputs, which a
//! closed-loop master adds per step. `plant_method_*` replays both sequences with each
//! `solver.method`: DP5(4) at tolerance 1e-7 (the default before BS3(2) was added), BS3(2)
//! at 1e-5 (the current default); the other groups run the defaults of params.rs.

mod common;

use std::hint::black_box;
use std::time::{Duration, Instant};

use common::{exp12_chatter, exp12_recorded, exp24_recorded, FmiPlant, EXP24_BRAKE};
use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use plant_fmu::model::params::{METHOD_BOGACKI_SHAMPINE, METHOD_DORMAND_PRINCE};

fn replay(c: &mut Criterion, group: &str, cmds: &[[bool; 2]], phases: &[(&str, usize, usize)]) {
    replay_with(c, group, cmds, phases, None);
}

/// `method`: (solver.method, solver.tolerance), None for the defaults.
fn replay_with(
    c: &mut Criterion,
    group: &str,
    cmds: &[[bool; 2]],
    phases: &[(&str, usize, usize)],
    method: Option<(i32, f64)>,
) {
    replay_plant(c, group, cmds, phases, &|| match method {
        Some((m, tol)) => FmiPlant::with_method(&[("solver.tolerance", tol)], Some(m)),
        None => FmiPlant::new(None),
    });
}

/// As [`replay`] on the plant `make` builds (fresh for every replay).
fn replay_plant(
    c: &mut Criterion,
    group: &str,
    cmds: &[[bool; 2]],
    phases: &[(&str, usize, usize)],
    make: &dyn Fn() -> FmiPlant,
) {
    let mut g = c.benchmark_group(group);
    g.sample_size(30).warm_up_time(Duration::from_secs(1)).measurement_time(Duration::from_secs(6));
    for &(name, from, to) in phases {
        g.throughput(Throughput::Elements((to - from) as u64));
        g.bench_function(name, |b| {
            b.iter_custom(|iters| {
                let mut total = Duration::ZERO;
                for _ in 0..iters {
                    let mut p = make();
                    for (k, &cmd) in cmds.iter().enumerate().take(from) {
                        p.step(k, cmd);
                    }
                    let t0 = Instant::now();
                    for (k, &cmd) in cmds.iter().enumerate().take(to).skip(from) {
                        p.step(k, cmd);
                    }
                    total += t0.elapsed();
                    black_box(p.x());
                }
                total
            })
        });
    }
    g.finish();
}

fn plant_exp12(c: &mut Criterion) {
    let rec = exp12_recorded();
    assert_eq!(rec.len(), 3000);
    replay(
        c,
        "plant_exp12_recorded",
        &rec,
        &[("full_0-3s", 0, 3000), ("move_0-0.6s", 0, 600), ("limit_cycle_0.6-3s", 600, 3000)],
    );
    let chat = exp12_chatter();
    replay(c, "plant_exp12_chatter_1kHz", &chat, &[("full_0-3s", 0, 3000), ("chatter_0.6-3s", 600, 3000)]);
}

/// The brake-on case: EXP24's valve commands on a plant with EXP24's brake (stick/slip
/// events at every stop and break-away).
fn plant_exp24(c: &mut Criterion) {
    let rec = exp24_recorded();
    assert_eq!(rec.len(), 3000);
    replay_plant(c, "plant_exp24_recorded", &rec, &[("full_0-3s", 0, 3000)], &|| {
        FmiPlant::with_parameters(EXP24_BRAKE)
    });
}

fn plant_method(c: &mut Criterion) {
    let rec = exp12_recorded();
    let chat = exp12_chatter();
    for (name, method) in [("dp5", (METHOD_DORMAND_PRINCE, 1e-7)), ("bs3", (METHOD_BOGACKI_SHAMPINE, 1e-5))] {
        replay_with(c, &format!("plant_method_{name}_recorded"), &rec, &[("full_0-3s", 0, 3000)], Some(method));
        replay_with(c, &format!("plant_method_{name}_chatter_1kHz"), &chat, &[("full_0-3s", 0, 3000)], Some(method));
    }
}

fn layer(c: &mut Criterion) {
    let mut g = c.benchmark_group("plant_layer");
    let mut p = FmiPlant::new(None);
    for k in 0..100 {
        p.step(k, [false, true]);
    }
    let vrs = [common::VALVE1_TO_EXHAUST, common::VALVE2_TO_EXHAUST];
    let vals = [0, 1];
    g.bench_function("set_get", |b| {
        // SAFETY: a live plant instance; the arrays hold the announced counts.
        b.iter(|| unsafe {
            plant_fmu::fmi2SetBoolean(p.c, vrs.as_ptr(), 2, vals.as_ptr());
            black_box(p.sensors())
        })
    });
    g.finish();
}

criterion_group!(benches, plant_exp12, plant_exp24, plant_method, layer);
criterion_main!(benches);
