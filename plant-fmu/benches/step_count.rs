//! A fixed number of plant steps, for counting instructions with callgrind (the criterion
//! bench `plant_step` times them; instruction counts do not depend on the machine's load):
//!
//!     cargo bench -p plant-fmu --bench step_count --no-run
//!     valgrind --tool=callgrind --callgrind-out-file=/dev/null \
//!         target/release/deps/step_count-HASH (exp12|chatter|exp24) STEPS [fmi3]
//!
//! replays the first STEPS communication steps (1 ms) of a valve command sequence
//! (benches/common: the recorded EXP12 commands, the 1 kHz chatter, or EXP24's recorded
//! commands on EXP24's friction brake, the brake-on case) through the exported
//! C entry points (`fmi2SetBoolean` of the two valves, `fmi2DoStep`, `fmi2GetReal` of the
//! four sensor outputs), or with `fmi3` through FMI 3.0's (`fmi3SetBoolean`, `fmi3DoStep`,
//! `fmi3GetFloat64`; EXP12's defaults only, so both standards' cost per step compare on the
//! same work). The difference of two runs of different STEPS divided by the
//! difference of STEPS is the cost of one step over that stretch, without instantiation and
//! initialisation.

mod common;

use common::{exp12_chatter, exp12_recorded, exp24_recorded, FmiPlant, FmiPlant3, EXP24_BRAKE};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).filter(|a| a != "--bench").collect();
    let (commands, parameters) = match args.first().map(String::as_str) {
        Some("exp12") => (exp12_recorded(), &[][..]),
        Some("chatter") => (exp12_chatter(), &[][..]),
        Some("exp24") => (exp24_recorded(), EXP24_BRAKE),
        _ => {
            // `cargo bench` runs every bench target without arguments: nothing to count
            eprintln!("usage: step_count (exp12|chatter|exp24) STEPS [fmi3]");
            return;
        }
    };
    let steps: usize = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(commands.len()).min(commands.len());
    let commands = &commands[..steps];
    let (sum, x) = if args.get(2).map(String::as_str) == Some("fmi3") {
        assert!(parameters.is_empty(), "the FMI 3.0 driver runs the default parameters only (exp12, chatter)");
        let mut plant = FmiPlant3::new();
        (
            replay(commands, |k, cmd| {
                plant.step(k, cmd);
                plant.sensors()
            }),
            plant.x(),
        )
    } else {
        let mut plant = FmiPlant::with_parameters(parameters);
        (
            replay(commands, |k, cmd| {
                plant.step(k, cmd);
                plant.sensors()
            }),
            plant.x(),
        )
    };
    println!("{steps} steps, final x {x} m, mean sensor.x {} m", sum / steps.max(1) as f64);
}

/// Runs `step` (one communication step, returning the sensors) over `commands`; the sum of
/// sensor.x.
fn replay(commands: &[[bool; 2]], mut step: impl FnMut(usize, [bool; 2]) -> [f64; 4]) -> f64 {
    let mut sum = 0.0;
    for (k, &cmd) in commands.iter().enumerate() {
        sum += std::hint::black_box(step(k, cmd))[0];
    }
    sum
}
