//! A fixed number of controller steps, for counting instructions with callgrind (the
//! criterion bench `controller_step` times them; instruction counts do not depend on the
//! machine's load, so a change's cost can be compared on a shared machine):
//!
//!     cargo bench -p controller-fmu --bench step_count --no-run
//!     valgrind --tool=callgrind --callgrind-out-file=/dev/null \
//!         target/release/deps/step_count-HASH (scheme3|scheme4) STEPS [fmi3]
//!
//! replays the first STEPS communication steps (1 ms) of the recorded EXP12 inputs
//! (benches/data: scheme 3, the defaults, or scheme 4) through the exported C entry points
//! (`fmi2SetReal` of the four inputs, `fmi2DoStep`, `fmi2GetBoolean` of the two valves), or
//! with `fmi3` through FMI 3.0's (`fmi3SetFloat64`, `fmi3DoStep`, `fmi3GetBoolean`).
//! The difference of two runs of different STEPS divided by the difference of STEPS is the
//! cost of one step over that stretch, without instantiation and initialisation.

mod common;

use common::{exp12_inputs, exp12_scheme4_inputs, FmiController, FmiController3, Sample};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).filter(|a| a != "--bench").collect();
    let (samples, scheme) = match args.first().map(String::as_str) {
        Some("scheme3") => (exp12_inputs(), None),
        Some("scheme4") => (exp12_scheme4_inputs(), Some(4)),
        _ => {
            // `cargo bench` runs every bench target without arguments: nothing to count
            eprintln!("usage: step_count (scheme3|scheme4) STEPS [fmi3]");
            return;
        }
    };
    let steps: usize = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(samples.len()).min(samples.len());
    let samples = &samples[..steps];
    let switches = if args.get(2).map(String::as_str) == Some("fmi3") {
        let mut ctrl = FmiController3::with_scheme(scheme);
        replay(samples, |k, s| {
            ctrl.step(k, &s.inputs);
            ctrl.valves()
        })
    } else {
        let mut ctrl = FmiController::with_scheme(scheme);
        replay(samples, |k, s| {
            ctrl.step(k, &s.inputs);
            ctrl.valves()
        })
    };
    println!("{steps} steps, {switches} valve changes");
}

/// Runs `step` (one communication step, returning the valves) over `samples`; the number
/// of valve changes.
fn replay(samples: &[Sample], mut step: impl FnMut(usize, &Sample) -> [bool; 2]) -> usize {
    let mut last = [false, false];
    let mut switches = 0;
    for (k, s) in samples.iter().enumerate() {
        let valves = std::hint::black_box(step(k, s));
        switches += usize::from(valves != last);
        last = valves;
    }
    switches
}
