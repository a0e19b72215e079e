//! Eight DualModeController instances stepped concurrently from eight threads give
//! bitwise the results of running them one after another, through either standard's
//! functions.

use fmu::model_description::Value;
use fmu_testing::{assert_threads_match_sequential, Api, Harness, Script};

fmu_testing::both_standards!(controller_fmu => eight_instances_on_eight_threads_match_sequential_runs);

fn eight_instances_on_eight_threads_match_sequential_runs<A: Api>(h: &Harness<A>) {
    let (xd, x, v, p1, p2, scheme) =
        (h.vr("target.x"), h.vr("piston.x"), h.vr("piston.v"), h.vr("chamber1.p"), h.vr("chamber2.p"), h.vr("scheme"));
    assert_threads_match_sequential(8, |i| {
        let target = 0.05 + 0.025 * i as f64;
        // a crude plant: the piston follows the valve command of the previous step
        let inputs = move |k: usize| {
            let t = k as f64 * 1e-3;
            let pos = 0.03 + (target - 0.03) * (1.0 - (-t / (0.1 + 0.01 * i as f64)).exp()) + 3e-4 * (50.0 * t).sin();
            let vel = (target - 0.03) / 0.1 * (-t / 0.1).exp();
            let mut u = vec![
                (x, Value::Real(pos)),
                (v, Value::Real(vel)),
                (p1, Value::Real(5e5 + 1e4 * i as f64)),
                (p2, Value::Real(4e5)),
            ];
            if k == 0 {
                u.push((xd, Value::Real(target)));
            }
            u
        };
        let script = Script {
            start: 0.0,
            step: 1e-3,
            steps: 3000,
            parameters: vec![(scheme, Value::Integer(1 + (i % 3) as i32))],
            inputs: &inputs,
        };
        h.instantiate(&format!("t{i}")).run(&script)
    });
    let errors: Vec<_> = h.host.take().into_iter().filter(|r| r.is_error()).collect();
    assert!(errors.is_empty(), "{errors:?}");
}
