//! Scripted open-loop runs shared by the plant's integration tests.

use plant_fmu::model::{Plant, PlantOutputs, PlantParams};

/// Motion (valve 2 to exhaust), reversal at 0.4 s, hold (both to supply) at 0.8 s, to
/// 1.2 s, in calls of `dt`; outputs after every call.
pub fn reversal_and_hold(params: PlantParams, dt: f64) -> (Plant, Vec<PlantOutputs>) {
    let mut plant = Plant::new(params, 0.0).unwrap();
    let mut out = Vec::new();
    let n = (1.2 / dt).round() as usize;
    for i in 0..n {
        let t = i as f64 * dt;
        if (0.4 - 1e-12..0.8 - 1e-12).contains(&t) {
            plant.command_valves(true, false);
        } else if t >= 0.8 - 1e-12 {
            plant.command_valves(false, false);
        } else {
            plant.command_valves(false, true);
        }
        plant.advance_to((i + 1) as f64 * dt).unwrap();
        out.push(plant.outputs());
    }
    (plant, out)
}
