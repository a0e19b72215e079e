//! Both FMUs loaded by rust-fmi into one process and coupled at 1 ms (EXP12):
//! fmi2Reset of both gives bitwise the same run again; closed-loop FMU states restore
//! bitwise; a serialized controller state is refused by the plant and vice versa; eight
//! coupled loops on eight threads give bitwise the sequential results; every scheme-4
//! state captured along closed-loop moves is accepted back.

use conformance::fmi::traits::FmiStatus;
use conformance::{first_difference, fmus, take_messages, Loop, Setup};

const STEPS: usize = 3000; // EXP12's 3 s

#[test]
fn exp12_reset_reproduces_the_run_bitwise() {
    let f = fmus();
    let setup = Setup::exp12();
    let mut l = Loop::new(f, "reset", &setup, 0.0, 1e-3).unwrap();
    let first = l.run(STEPS).unwrap();
    let s = l.sample();
    assert!((s.x - 0.13).abs() <= 1e-3, "EXP12 ends within 1 mm: x = {}", s.x);
    l.reset(&setup).unwrap();
    let second = l.run(STEPS).unwrap();
    assert_eq!(first_difference(&first, &second), None, "after fmi2Reset of both the run differs");
    // a second reset after stepping only part way, and a fresh pair, too
    l.reset(&setup).unwrap();
    l.run(1234).unwrap();
    l.reset(&setup).unwrap();
    assert_eq!(first_difference(&first, &l.run(STEPS).unwrap()), None, "after a reset mid-run");
    let mut fresh = Loop::new(f, "fresh", &setup, 0.0, 1e-3).unwrap();
    assert_eq!(first_difference(&first, &fresh.run(STEPS).unwrap()), None, "fresh pair");
    let errors: Vec<_> = take_messages("reset.")
        .into_iter()
        .chain(take_messages("fresh."))
        .filter(|m| m.level == log::Level::Error)
        .collect();
    assert!(errors.is_empty(), "{errors:?}");
}

#[test]
fn closed_loop_fmu_state_restores_both_bitwise() {
    let f = fmus();
    let setup = Setup::exp12();
    let mut l = Loop::new(f, "state", &setup, 0.0, 1e-3).unwrap();
    l.run(180).unwrap(); // mid-move, mode 1
    assert_eq!(l.sample().mode, 1);
    let sp = l.plant.inst.get_fmu_state().unwrap();
    let sc = l.controller.inst.get_fmu_state().unwrap();
    let bytes_p = l.plant.inst.serialize_fmu_state(&sp).unwrap();
    let bytes_c = l.controller.inst.serialize_fmu_state(&sc).unwrap();
    let k = l.k;
    let continued = l.run(1500).unwrap();
    // a detour: another target, then back to the state
    l.set_target(0.25).unwrap();
    l.run(400).unwrap();
    assert!(l.plant.inst.set_fmu_state(&sp).ok().is_ok() && l.controller.inst.set_fmu_state(&sc).ok().is_ok());
    l.set_target(0.13).unwrap();
    l.k = k;
    assert_eq!(first_difference(&continued, &l.run(1500).unwrap()), None, "set FMU state of both and continue");
    // serialized into a fresh pair
    let mut fresh = Loop::new(f, "restored", &setup, 0.0, 1e-3).unwrap();
    let rp = fresh.plant.inst.deserialize_fmu_state(&bytes_p).unwrap();
    let rc = fresh.controller.inst.deserialize_fmu_state(&bytes_c).unwrap();
    assert!(fresh.plant.inst.set_fmu_state(&rp).ok().is_ok() && fresh.controller.inst.set_fmu_state(&rc).ok().is_ok());
    fresh.k = k;
    assert_eq!(first_difference(&continued, &fresh.run(1500).unwrap()), None, "deserialized into a fresh pair");

    // foreign buffers: the other FMU's state (other GUID) is refused with a message
    take_messages("restored.");
    assert!(fresh.plant.inst.deserialize_fmu_state(&bytes_c).is_err(), "plant accepted the controller's state");
    let log = take_messages(&fresh.plant.name);
    assert!(log.iter().any(|m| m.level == log::Level::Error && m.text.contains("belongs to another FMU")), "{log:?}");
    assert!(fresh.controller.inst.deserialize_fmu_state(&bytes_p).is_err(), "controller accepted the plant's state");
    let log = take_messages(&fresh.controller.name);
    assert!(log.iter().any(|m| m.level == log::Level::Error && m.text.contains("belongs to another FMU")), "{log:?}");
    // truncated and corrupted real buffers
    for n in [0, 3, 8, bytes_p.len() / 2, bytes_p.len() - 1] {
        assert!(fresh.plant.inst.deserialize_fmu_state(&bytes_p[..n]).is_err(), "truncated to {n}");
    }
    let mut bad = bytes_c.clone();
    let mid = bad.len() / 2;
    bad[mid] ^= 0x10;
    assert!(fresh.controller.inst.deserialize_fmu_state(&bad).is_err());
    assert!(take_messages(&fresh.controller.name).iter().any(|m| m.text.contains("checksum")));
    // and both instances still run on
    fresh.run(10).unwrap();
}

#[test]
fn eight_coupled_loops_on_eight_threads_match_sequential_runs() {
    let f = fmus();
    let run = |i: usize| {
        let mut setup = Setup::exp12();
        setup.plant.push(("load.m".into(), 20.0 + 5.0 * i as f64));
        setup.controller_real.push(("target.x".into(), 0.06 + 0.025 * i as f64));
        let mut l = Loop::new(f, &format!("thread{i}"), &setup, 0.0, 1e-3).unwrap();
        l.run(1500).unwrap()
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

/// Scheme 4 in the real closed loop through two moves (transport, landing, settling,
/// corrections, holding): every few steps the controller's state is captured, serialized,
/// deserialized and set back. fmi2DeSerializeFMUstate checks a restored planner field by
/// field; none of the states fmi2GetFMUstate captured along the way may be refused, and
/// setting each back changes nothing (the run is bitwise that of a loop never restored).
#[test]
fn scheme4_states_along_closed_loop_moves_are_all_accepted() {
    let f = fmus();
    let mut setup = Setup::exp12();
    setup.controller_integer = vec![("scheme".into(), 4)];
    let mut restored = Loop::new(f, "s4states", &setup, 0.0, 1e-3).unwrap();
    let mut plain = Loop::new(f, "s4plain", &setup, 0.0, 1e-3).unwrap();
    let mut modes = std::collections::BTreeSet::new();
    let mut checked = 0;
    for k in 0..3000 {
        if k == 1500 {
            restored.set_target(0.06).unwrap();
            plain.set_target(0.06).unwrap();
        }
        restored.step().unwrap();
        plain.step().unwrap();
        modes.insert(restored.sample().mode);
        if k % 5 == 0 {
            let c = &mut restored.controller;
            let s = c.inst.get_fmu_state().unwrap();
            let bytes = c.inst.serialize_fmu_state(&s).unwrap();
            let back = c.inst.deserialize_fmu_state(&bytes).unwrap_or_else(|e| {
                panic!("step {k}: a captured scheme-4 state refused: {e:?} {:?}", take_messages(&c.name))
            });
            assert!(c.inst.set_fmu_state(&back).ok().is_ok(), "step {k}: {:?}", take_messages(&c.name));
            checked += 1;
        }
    }
    assert!([1, 2, 4].iter().all(|m| modes.contains(m)), "phases seen: {modes:?}");
    assert_eq!(restored.bits(), plain.bits(), "setting the captured states back changed the run");
    println!("{checked} scheme-4 states accepted; phases seen {modes:?}");
}
