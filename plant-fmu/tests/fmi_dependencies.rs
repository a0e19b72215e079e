//! PneumaticActuator's ModelStructure against what the plant does, through the C API as a
//! master reads the published XML: no output follows an input within a communication
//! point (so the plant closes no algebraic loop with a controller), the outputs that
//! declare an input in Initialization Mode really follow it there, and every other initial
//! unknown stays put when any input or parameter it claims no dependence on changes.

use fmu::model_description::Value;
use fmu_testing::dependencies::knowns;
use fmu_testing::standard::{declared_model_structure, Declared};
use fmu_testing::{check_declared_dependencies, Harness, Script};

fn harness() -> Harness {
    Harness::new(fmu_testing::exports!(plant_fmu))
}

/// Moving (chamber 2 exhausted), so at the checked communication point every output is
/// live: the piston slides, both valves flow, friction is the sliding one.
fn moving(h: &Harness) -> impl Fn(usize) -> Vec<(u32, Value)> + Sync {
    let v2 = h.vr("valve2.toExhaust");
    move |k| if k == 0 { vec![(v2, Value::Boolean(true))] } else { vec![] }
}

/// Large enough to break the piston loose (22 N of static friction) at the start.
fn alternative(d: &Declared) -> Option<Value> {
    (d.name == "external.F").then_some(Value::Real(500.0))
}

#[test]
fn no_output_follows_an_input_within_a_step_and_initial_dependencies_are_what_the_plant_does() {
    let h = harness();
    let inputs = moving(&h);
    // with no first-actuation delay a valve command switches its valve at once; chambers
    // below the supply pressure (equal, so the piston starts stuck) draw air from it
    let parameters = vec![
        (h.vr("valve.firstDelay"), Value::Real(0.0)),
        (h.vr("initial.p1"), Value::Real(4e5)),
        (h.vr("initial.p2"), Value::Real(4e5)),
    ];
    let script = Script { start: 0.0, step: 1e-3, steps: 0, parameters, inputs: &inputs };
    let observed = check_declared_dependencies(&h, &script, 120, &alternative);
    let xml = fmu::model_description::model_description_xml(h.info());
    // every input and parameter perturbed in Initialization Mode, every input at the step
    let (initial, step) = knowns(&xml);
    assert_eq!((observed.initial.len(), observed.step.len()), (initial.len(), step.len()), "{observed:?}");
    assert_eq!(step.len(), 3, "the plant has no tunable parameter");

    let structure = declared_model_structure(&xml);
    let inputs: Vec<&str> = ["valve1.toExhaust", "valve2.toExhaust", "external.F"].into();
    for u in &structure.outputs {
        assert_eq!(u.dependencies.as_deref(), Some(&[][..]), "{} declares a feedthrough", u.name);
    }
    for input in &inputs {
        assert_eq!(observed.step_changes(input), &[] as &[String], "an output followed {input} within a step");
    }
    // every input a declared InitialUnknown lists is one the plant follows there
    for u in &structure.initial_unknowns {
        for d in u.dependencies.as_ref().unwrap().iter().filter(|d| inputs.contains(&d.as_str())) {
            assert!(observed.initial_changes(d).contains(&u.name), "{} declares {d} but does not follow it", u.name);
        }
    }
    let mut followed: Vec<(&str, Vec<String>)> =
        inputs.iter().map(|i| (*i, observed.initial_changes(i).to_vec())).collect();
    followed.iter_mut().for_each(|(_, v)| v.sort());
    assert_eq!(
        followed,
        [
            ("valve1.toExhaust", vec!["chamber1.mdot".to_string(), "supply.mdot".into()]),
            ("valve2.toExhaust", vec!["chamber2.mdot".to_string(), "supply.mdot".into()]),
            ("external.F", vec!["piston.F_friction".into(), "piston.a".into(), "piston.stuck".into()]),
        ]
    );
    // the piston starts at rest, with nothing drawn from the supply, whatever the parameters
    for known in ["initial.x", "load.m", "source.p0", "friction.F_static"] {
        let changed = observed.initial_changes(known);
        assert!(
            !changed.iter().any(|n| ["piston.v", "sensor.v", "supply.m"].contains(&n.as_str())),
            "{known}: {changed:?}"
        );
    }
    assert!(observed.initial_changes("initial.x").contains(&"piston.x".to_string()));
}
