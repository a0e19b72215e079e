//! Checks with a real model: FMU states restored in place and through serialization,
//! damaged and foreign buffers refused, and instances on threads against sequential runs.

use model_description::Value;

use fmu::State;

use crate::api::Api;
use crate::harness::{ok, Harness, Instance};
use crate::random;
use crate::script::{assert_same_trace, Script, Trace};
use crate::standard::after_refusal;

/// Runs `work(i)` for i in 0..n one after another, then all at once on n threads, and
/// asserts that every result is bitwise the same both ways.
pub fn assert_threads_match_sequential<T, F>(n: usize, work: F)
where
    T: PartialEq + std::fmt::Debug + Send,
    F: Fn(usize) -> T + Sync,
{
    let sequential: Vec<T> = (0..n).map(&work).collect();
    assert!(n < 2 || sequential.windows(2).all(|w| w[0] != w[1]), "the workloads must differ from each other");
    let barrier = std::sync::Barrier::new(n);
    let concurrent: Vec<T> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..n)
            .map(|i| {
                let work = &work;
                let barrier = &barrier;
                std::thread::Builder::new()
                    .name(format!("instance-{i}"))
                    .spawn_scoped(s, move || {
                        barrier.wait();
                        work(i)
                    })
                    .unwrap()
            })
            .collect();
        handles.into_iter().map(|h| h.join().expect("a worker thread panicked")).collect()
    });
    for (i, (a, b)) in sequential.iter().zip(&concurrent).enumerate() {
        assert!(a == b, "instance {i}: concurrent result differs from the sequential one");
    }
}

// ---------------------------------------------------------------------------------------
// FMU state with a real model

/// Checks getting and setting the FMU state and its serialization at step `at` of
/// `script` (either standard's functions):
/// - `probe` is called on the instance at that point (to assert the hybrid condition the
///   state is meant to capture, e.g. a pending valve change);
/// - the instance then runs `perturb_steps` steps with `perturbation` inputs (which must
///   change the trajectory), the state is set back, and the rest of the script must give
///   the fresh reference run's trace bitwise; twice from the same state;
/// - the serialized state, deserialized into a fresh initialized instance and into a fresh
///   instance that was only instantiated, continues bitwise the same, and serializes back
///   to the same bytes.
///
/// Returns the serialized state.
pub fn check_fmu_state<A: Api>(
    h: &Harness<A>,
    script: &Script,
    at: usize,
    perturbation: &(dyn Fn(usize) -> Vec<(u32, Value)> + Sync),
    perturb_steps: usize,
    probe: &dyn Fn(&Instance<A>),
) -> Vec<u8> {
    let info = h.info();
    let reference = h.instantiate("reference").run(script);
    let tail = Trace(reference.0[at + 1..].to_vec());

    let a = h.instantiate("a");
    a.init(script.start, &script.parameters);
    a.continue_run(script, 0, at);
    assert_eq!(a.bits(), reference.0[at], "before the snapshot the run equals the reference");
    probe(&a);
    let t_at = a.last_successful_time();
    let state = a.get_fmu_state();
    let bytes = a.serialize(state);

    let other = Script { start: script.start, step: script.step, steps: 0, parameters: vec![], inputs: perturbation };
    let perturbed = a.continue_run(&other, at, at + perturb_steps);
    assert_ne!(
        perturbed.0,
        reference.0[at + 1..at + 1 + perturb_steps].to_vec(),
        "the perturbation must change the trajectory"
    );

    for round in 0..2 {
        ok(a.set_fmu_state(state));
        assert_eq!(a.last_successful_time().to_bits(), t_at.to_bits(), "time restored");
        let again = a.continue_run(script, at, script.steps);
        assert_same_trace(info, &tail, &again, &format!("set FMU state (round {round}) and continue"));
    }

    let b = h.instantiate("b");
    b.init(script.start, &script.parameters);
    let restored = b.deserialize(&bytes).expect("deserialize into a fresh initialized instance");
    ok(b.set_fmu_state(restored));
    assert_eq!(b.serialize(restored), bytes, "serialize(deserialize(bytes)) == bytes");
    let continued = b.continue_run(script, at, script.steps);
    assert_same_trace(info, &tail, &continued, "deserialized into a fresh initialized instance");

    let c = h.instantiate("c");
    let restored = c.deserialize(&bytes).expect("deserialize into a fresh instantiated instance");
    ok(c.set_fmu_state(restored));
    assert_eq!(c.state(), Some(State::StepComplete));
    let continued = c.continue_run(script, at, script.steps);
    assert_same_trace(info, &tail, &continued, "deserialized into a fresh instance (not initialized)");

    let mut state = state;
    ok(a.free_fmu_state(&mut state));
    assert!(state.is_null());
    h.host.take();
    bytes
}

/// Every truncation of `bytes`, every byte flipped (two ways), one byte appended and the
/// same state under another GUID: each refused with an error, a log line and no state, the
/// instance in the state the standard prescribes after an error (FMI 2.0: as it was; FMI
/// 3.0: Terminated). Returns the number of buffers tried.
pub fn check_buffer_refusals<A: Api>(h: &Harness<A>, bytes: &[u8]) -> usize {
    let i = h.initialized("refusals", 0.0);
    h.host.take();
    let after = after_refusal(A::VERSION, State::StepComplete);
    let deserialize = A::DESERIALIZE_NAME;
    let mut tried = 0;
    let mut refuse = |buffer: &[u8], what: &str| {
        let result = i.deserialize(buffer);
        assert_eq!(result, Err(A::ERROR), "{what} accepted");
        let log = h.host.take();
        assert!(log.iter().any(|r| r.is_error() && r.message.starts_with(deserialize)), "{what}: no log line: {log:?}");
        assert_eq!(i.state(), Some(after), "{what}: state");
        tried += 1;
    };
    for n in 0..bytes.len() {
        refuse(&bytes[..n], &format!("truncated to {n} bytes"));
    }
    for k in 0..bytes.len() {
        for x in [0x01u8, 0xff] {
            let mut bad = bytes.to_vec();
            bad[k] ^= x;
            refuse(&bad, &format!("byte {k} ^ {x:#x}"));
        }
    }
    let mut longer = bytes.to_vec();
    longer.push(0);
    refuse(&longer, "one byte appended");
    refuse(&random::foreign_guid(bytes), "same state under another GUID");
    // the intact buffer is still accepted
    let mut s = i.deserialize(bytes).expect("intact buffer");
    ok(i.free_fmu_state(&mut s));
    tried
}
