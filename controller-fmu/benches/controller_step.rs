//! Cost of the controller's `fmi2DoStep` at 1 ms communication steps, called through the
//! exported C entry points of the controller-fmu rlib (the same code as in the .so).
//!
//!     cargo bench -p controller-fmu --bench controller_step
//!
//! The inputs are those the controller saw in a coupled EXP12 run (benches/data/, recorded
//! by scripts/bench/record_exp12.py); the replay checks that it gives the same valve
//! commands. Each measured iteration replays the 3 s (3000 steps) on a fresh instance:
//! `fmi2SetReal` of the four measured inputs + `fmi2DoStep`; throughput is in steps, so
//! 1e9 / (elem/s) is ns per step. `read_valves` adds the `fmi2GetBoolean` of the two valve
//! outputs a master reads after each step.

mod common;

use std::hint::black_box;
use std::time::{Duration, Instant};

use common::{exp12_inputs, FmiController};
use criterion::{criterion_group, criterion_main, Criterion, Throughput};

fn controller(c: &mut Criterion) {
    let samples = exp12_inputs();
    assert_eq!(samples.len(), 3000);
    // The replay reproduces the recorded commands (same inputs, same controller).
    let mut check = FmiController::new();
    for (k, s) in samples.iter().enumerate() {
        check.step(k, &s.inputs);
        assert_eq!(check.valves(), s.valves, "step {k}");
    }
    drop(check);

    let mut g = c.benchmark_group("controller_exp12");
    g.sample_size(40).warm_up_time(Duration::from_secs(1)).measurement_time(Duration::from_secs(4));
    g.throughput(Throughput::Elements(samples.len() as u64));
    for read in [false, true] {
        g.bench_function(if read { "step_and_read_valves_0-3s" } else { "step_0-3s" }, |b| {
            b.iter_custom(|iters| {
                let mut total = Duration::ZERO;
                for _ in 0..iters {
                    let mut ctrl = FmiController::new();
                    let t0 = Instant::now();
                    for (k, s) in samples.iter().enumerate() {
                        ctrl.step(k, &s.inputs);
                        if read {
                            black_box(ctrl.valves());
                        }
                    }
                    total += t0.elapsed();
                    black_box(ctrl.valves());
                }
                total
            })
        });
    }
    g.finish();
}

criterion_group!(benches, controller);
criterion_main!(benches);
