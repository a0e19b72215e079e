//! The FMI 3.0 pair through rust-fmi's FMI 3.0 importer (its own fmi3 schema, its own
//! bindings of the fmi3* functions), both FMUs in one process beside the FMI 2.0 pair: the
//! descriptions parse and name the same variables at the same value references, EXP12
//! coupled at 1 ms runs bitwise as through FMI 2.0, fmi3Reset of both repeats the run
//! bitwise, and eight coupled loops on eight threads match their sequential runs.

use conformance::fmi::traits::FmiImport;
use conformance::{first_difference, fmus, fmus3, take_messages, Loop, Setup};

const STEPS: usize = 3000; // EXP12's 3 s

#[test]
fn descriptions_parse_and_name_the_fmi2_variables() {
    let (f2, f3) = (fmus(), fmus3());
    for (fmi2, fmi3) in [(&f2.plant, &f3.plant), (&f2.controller, &f3.controller)] {
        let (md2, md3) = (fmi2.model_description(), fmi3.model_description());
        assert_eq!(md3.fmi_version, "3.0");
        assert!(md3.instantiation_token.starts_with('{') && md3.instantiation_token != md2.guid);
        let own: Vec<(String, u32)> =
            md2.model_variables.variables.iter().map(|v| (v.name.clone(), v.value_reference)).collect();
        let mut declared: Vec<(String, u32)> =
            md3.model_variables.iter_abstract().map(|v| (v.name().to_string(), v.value_reference())).collect();
        declared.sort_by_key(|(_, vr)| *vr);
        let time = declared.pop().expect("the independent variable");
        assert_eq!(time, ("time".to_string(), own.len() as u32), "time comes after the model's variables");
        assert_eq!(declared, own, "the same names at the same value references");
    }
}

#[test]
fn exp12_through_fmi3_is_bitwise_the_fmi2_run_and_reset_repeats_it() {
    let setup = Setup::exp12();
    let fmi2 = Loop::new(fmus(), "two", &setup, 0.0, 1e-3).unwrap().run(STEPS).unwrap();
    let mut l = Loop::new3(fmus3(), "three", &setup, 0.0, 1e-3).unwrap();
    let fmi3 = l.run(STEPS).unwrap();
    let s = l.sample();
    assert!((s.x - 0.13).abs() <= 1e-3, "EXP12 ends within 1 mm: x = {}", s.x);
    assert_eq!(first_difference(&fmi2, &fmi3), None, "FMI 3.0 against FMI 2.0");
    l.reset(&setup).unwrap();
    assert_eq!(first_difference(&fmi3, &l.run(STEPS).unwrap()), None, "after fmi3Reset of both");
    let errors: Vec<_> = take_messages("three.").into_iter().filter(|m| m.level == log::Level::Error).collect();
    assert!(errors.is_empty(), "{errors:?}");
}

#[test]
fn eight_coupled_fmi3_loops_on_eight_threads_match_sequential_runs() {
    let f = fmus3();
    let run = |i: usize| {
        let mut setup = Setup::exp12();
        setup.plant.push(("load.m".into(), 20.0 + 5.0 * i as f64));
        setup.controller_real.push(("target.x".into(), 0.06 + 0.025 * i as f64));
        Loop::new3(f, &format!("fmi3thread{i}"), &setup, 0.0, 1e-3).unwrap().run(1500).unwrap()
    };
    let sequential: Vec<_> = (0..8).map(run).collect();
    let concurrent: Vec<_> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..8).map(|i| s.spawn(move || run(i))).collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    for i in 0..8 {
        assert_eq!(first_difference(&sequential[i], &concurrent[i]), None, "loop {i}");
    }
    assert!(sequential.windows(2).all(|w| w[0] != w[1]), "the eight loops are different runs");
}
