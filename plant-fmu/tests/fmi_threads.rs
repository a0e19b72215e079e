//! Eight PneumaticActuator instances stepped concurrently from eight threads give
//! bitwise the results of running them one after another (no shared mutable state
//! between instances, no thread-dependence in the layer or the model), through either
//! standard's functions.

use fmu::model_description::Value;
use fmu_testing::{assert_threads_match_sequential, Api, Harness, Script};

fmu_testing::both_standards!(plant_fmu => eight_instances_on_eight_threads_match_sequential_runs);

fn eight_instances_on_eight_threads_match_sequential_runs<A: Api>(h: &Harness<A>) {
    let (v1, v2, f, m) = (h.vr("valve1.toExhaust"), h.vr("valve2.toExhaust"), h.vr("external.F"), h.vr("load.m"));
    assert_threads_match_sequential(8, |i| {
        // each instance its own mass, switching pattern and load
        let period = 90 + 17 * i;
        let inputs = move |k: usize| {
            let phase = (k / period).is_multiple_of(2);
            let mut u = vec![(v1, Value::Boolean(!phase)), (v2, Value::Boolean(phase))];
            if k.is_multiple_of(250) {
                u.push((f, Value::Real(20.0 * i as f64 - 70.0)));
            }
            u
        };
        let script = Script {
            start: 0.0,
            step: 1e-3,
            steps: 1500,
            parameters: vec![(m, Value::Real(10.0 + 12.0 * i as f64))],
            inputs: &inputs,
        };
        h.instantiate(&format!("t{i}")).run(&script)
    });
    let errors: Vec<_> = h.host.take().into_iter().filter(|r| r.is_error()).collect();
    assert!(errors.is_empty(), "{errors:?}");
}
