//! Random command sequences and advance intervals never produce NaN/inf or panic, with and
//! without a brake of any structure (stiction growing at rest, Stribeck curve, viscous part,
//! compliant blocks), and every state they reach passes the checks of a restored state.

use plant_fmu::model::chamber::GasParams;
use plant_fmu::model::valve::ValveParams;
use plant_fmu::model::{Plant, PlantParams};
use proptest::prelude::*;

#[derive(Clone, Debug)]
enum Op {
    Command(bool, bool),
    Force(f64),
    Advance(f64),
}

fn op() -> impl Strategy<Value = Op> {
    prop_oneof![
        (any::<bool>(), any::<bool>()).prop_map(|(a, b)| Op::Command(a, b)),
        (-2000.0..2000.0f64).prop_map(Op::Force),
        prop_oneof![1e-5..1e-4f64, 1e-4..1e-2f64, 1e-2..1.0f64].prop_map(Op::Advance),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    #[test]
    fn random_use_stays_finite(
        ops in prop::collection::vec(op(), 1..60),
        x0 in 0.0..0.3f64,
        brake in 0.0..400.0f64,
        c_fa in 0.0..30.0f64,
        n in 1.0..1.67f64,
        first in 0.0..0.05f64,
        switch in 0.0..0.02f64,
        material in (1.0..2.0f64, prop_oneof![Just(0.0), 1e-3..2.0f64], prop_oneof![Just(0.0), 1e-3..0.05f64],
                     prop_oneof![Just(0.0), 0.01..1.0f64], prop_oneof![Just(0.0), 1e-5..0.01f64], 0.0..0.01f64),
    ) {
        let (static_ratio, dwell, stribeck, viscous, presliding, damping) = material;
        let params = PlantParams {
            x0,
            brake_coulomb: brake,
            brake_static_ratio: static_ratio,
            brake_dwell_time: dwell,
            brake_stribeck_velocity: stribeck,
            brake_viscous_velocity: viscous,
            brake_presliding_length: presliding,
            brake_damping_time: damping,
            acceleration_friction: c_fa,
            gas: GasParams { polytropic: n, ..GasParams::default() },
            valve: ValveParams { first_delay: first, switch_delay: switch, ..ValveParams::default() },
            ..PlantParams::default()
        };
        let mut plant = Plant::new(params.clone(), 1.5).unwrap();
        for op in ops {
            match op {
                Op::Command(a, b) => plant.command_valves(a, b),
                Op::Force(f) => plant.set_external_force(f),
                Op::Advance(dt) => {
                    let t_end = plant.time() + dt;
                    plant.advance_to(t_end).unwrap();
                    prop_assert_eq!(plant.time(), t_end);
                }
            }
            let o = plant.outputs();
            for v in [o.x, o.v, o.a, o.p1, o.p2, o.dp, o.friction, o.mdot1, o.mdot2, o.supply_p,
                      o.sensor_x, o.sensor_v, o.sensor_p1, o.sensor_p2] {
                prop_assert!(v.is_finite());
            }
            prop_assert!(o.x >= 0.0 && o.x <= params.stroke);
            prop_assert!(o.p1 >= 0.0 && o.p2 >= 0.0);
            if let Err(e) = plant.check_restored(plant.time()) {
                prop_assert!(false, "a reached state fails the restored-state checks: {}", e);
            }
            for m in plant.chamber_gas_masses().into_iter().chain(plant.integrated_valve_mass()) {
                prop_assert!(m.is_finite());
            }
        }
    }
}
