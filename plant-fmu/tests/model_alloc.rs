//! Stepping the plant (commands, integration, outputs) never touches the heap.

use plant_fmu::model::{Plant, PlantParams};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);
thread_local! {
    static COUNTING: Cell<bool> = const { Cell::new(false) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if COUNTING.with(|c| c.get()) {
            ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        }
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn stepping_does_not_allocate() {
    let params = PlantParams { brake_static: 300.0, brake_coulomb: 250.0, ..PlantParams::default() };
    let mut plant = Plant::new(params, 0.0).unwrap();
    COUNTING.with(|c| c.set(true));
    let mut sum = 0.0;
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
    COUNTING.with(|c| c.set(false));
    assert!(sum.is_finite());
    assert_eq!(ALLOCATIONS.load(Ordering::SeqCst), 0);
}
