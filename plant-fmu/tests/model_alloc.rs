//! Stepping the plant (commands, integration, outputs) never touches the heap.

use fmu_testing::alloc::{allocations_in, CountingAllocator};
use plant_fmu::model::{Plant, PlantParams};

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

#[test]
fn stepping_does_not_allocate() {
    let params = PlantParams { brake_coulomb: 250.0, brake_static_ratio: 1.2, ..PlantParams::default() };
    let mut plant = Plant::new(params, 0.0).unwrap();
    let mut sum = 0.0;
    let allocations = allocations_in(|| {
        for i in 1..=3000 {
            // Relay around 130 mm: many valve switches, stick/slip with the brake,
            // and more pending changes than the delay buffer holds.
            let x = plant.outputs().x;
            let c = x < 0.13;
            plant.command_valves(!c, c);
            if i % 7 == 0 {
                plant.command_valves(c, !c);
            }
            plant.set_external_force(if i % 500 < 250 { 50.0 } else { -50.0 });
            plant.advance_to(i as f64 * 1e-3).unwrap();
            sum += plant.outputs().p1 + plant.chamber_gas_masses()[0] + plant.integrated_valve_mass()[1];
        }
    });
    assert!(sum.is_finite());
    assert_eq!(allocations, 0);
}
