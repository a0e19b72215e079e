//! Crafted input, as an adversarial importer would send it, and the checks that the FMU
//! refuses it with a clear message and stays usable.
//!
//! * FMU states edited field by field with a valid checksum ([`edit_state`],
//!   [`patch_after`], [`replace_all`], [`reseal`]): the CRC-32 of the serialized form
//!   only catches accidental damage, so the FMU must check what a state says, not only
//!   that it is intact. [`assert_states_refused`] checks a list of crafted buffers.
//! * [`check_tolerance_argument`]: a negative, zero or NaN tolerance with
//!   toleranceDefined.
//! * [`check_non_utf8_strings`]: instance names and GUIDs that are not UTF-8.
//! * [`check_reentrant_calls_refused`]: every function called from inside the FMU's own
//!   logger callback, while the call that logged still runs on the same instance.
//! * [`check_time_never_goes_backward`]: communication points a little behind the FMU's
//!   time, with steps shorter than the lag.

use std::ffi::CString;
use std::sync::{Arc, Mutex};

use serde::de::DeserializeOwned;
use serde::Serialize;

use fmu::snapshot::{self, Snapshot};
use fmu::State;
use model_description::FmiVersion;

use crate::api::Api;
use crate::harness::{ok, Harness, Instance};
use crate::host::LogRecord;
use crate::standard::after_refusal;

// ---------------------------------------------------------------------------------------
// Crafted FMU states

/// The serialized form's parts (layout in `fmu::snapshot`): everything before the payload
/// length, and the payload.
fn split(bytes: &[u8]) -> (&[u8], &[u8]) {
    let guid_len = u16::from_le_bytes([bytes[6], bytes[7]]) as usize;
    let head = 8 + guid_len;
    let payload_len = u64::from_le_bytes(bytes[head..head + 8].try_into().unwrap()) as usize;
    (&bytes[..head], &bytes[head + 8..head + 8 + payload_len])
}

/// A serialized state with its payload replaced, the length and the CRC-32 recomputed.
pub fn reseal(bytes: &[u8], payload: &[u8]) -> Vec<u8> {
    let (head, _) = split(bytes);
    let mut out = head.to_vec();
    out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    out.extend_from_slice(payload);
    let crc = crc32fast::hash(&out);
    out.extend_from_slice(&crc.to_le_bytes());
    out
}

/// The payload of a serialized state.
pub fn payload(bytes: &[u8]) -> Vec<u8> {
    split(bytes).1.to_vec()
}

/// Decodes a serialized state of the harness's FMU, lets `edit` change it (the layer's
/// fields, the value store, the model as a whole) and encodes it again with a valid
/// checksum.
pub fn edit_state<M: Serialize + DeserializeOwned, A: Api>(
    h: &Harness<A>,
    bytes: &[u8],
    edit: impl FnOnce(&mut Snapshot<M>),
) -> Vec<u8> {
    let mut state: Snapshot<M> = snapshot::deserialize(bytes, h.guid()).expect("a valid serialized state");
    edit(&mut state);
    snapshot::serialize(&state, h.guid()).expect("serialize the edited state")
}

/// The bytes `value` has in a serialized state's payload (postcard).
pub fn encoded<T: Serialize>(value: &T) -> Vec<u8> {
    postcard::to_stdvec(value).expect("postcard encodes the value")
}

/// Overwrites the payload bytes that start `skip` bytes after the one occurrence of
/// `prefix` with `replacement` (how a private field of a model is edited: the encoded
/// fields before it are the prefix), and reseals. Panics unless `prefix` occurs exactly
/// once.
pub fn patch_after(bytes: &[u8], prefix: &[u8], skip: usize, replacement: &[u8]) -> Vec<u8> {
    let mut p = payload(bytes);
    let hits: Vec<usize> = p.windows(prefix.len()).enumerate().filter(|(_, w)| *w == prefix).map(|(i, _)| i).collect();
    assert_eq!(hits.len(), 1, "the prefix must occur exactly once in the payload (found {})", hits.len());
    let at = hits[0] + prefix.len() + skip;
    p[at..at + replacement.len()].copy_from_slice(replacement);
    reseal(bytes, &p)
}

/// Replaces every occurrence of `from` in the payload by `to` (same length) and reseals;
/// returns the buffer and the number of replacements.
pub fn replace_all(bytes: &[u8], from: &[u8], to: &[u8]) -> (Vec<u8>, usize) {
    assert_eq!(from.len(), to.len());
    let mut p = payload(bytes);
    let mut count = 0;
    let mut i = 0;
    while i + from.len() <= p.len() {
        if &p[i..i + from.len()] == from {
            p[i..i + from.len()].copy_from_slice(to);
            count += 1;
            i += from.len();
        } else {
            i += 1;
        }
    }
    (reseal(bytes, &p), count)
}

/// Every seed `fuzz/corpus/<target>/seed-*` of a state fuzz target in `dir` (`[flags = 0,
/// drive, payload]`) must still be a state the FMU accepts: the payload in the envelope of
/// one of its own states, deserialized by an initialized instance. A seed of an older
/// state layout is refused like any crafted state, and then the fuzzer never gets past
/// the decoder. Panics naming the stale seeds and how to rewrite them; returns how many
/// were checked.
pub fn check_state_seeds<A: Api>(h: &Harness<A>, dir: &std::path::Path, rewrite: &str) -> usize {
    let i = h.initialized("seeds", 0.0);
    let mut template = i.get_fmu_state();
    let envelope = i.serialize(template);
    ok(i.free_fmu_state(&mut template));
    let mut seeds: Vec<_> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().path())
        .filter(|p| p.file_name().is_some_and(|n| n.to_string_lossy().starts_with("seed-")))
        .collect();
    seeds.sort();
    assert!(!seeds.is_empty(), "no seeds in {}", dir.display());
    let stale: Vec<String> = seeds
        .iter()
        .filter_map(|path| {
            let bytes = std::fs::read(path).unwrap();
            let name = path.file_name().unwrap().to_string_lossy().into_owned();
            let [0, _, payload @ ..] = bytes.as_slice() else {
                return Some(format!("{name}: not [0, drive, payload]"));
            };
            h.host.take();
            match i.deserialize(&reseal(&envelope, payload)) {
                Ok(mut s) => {
                    ok(i.free_fmu_state(&mut s));
                    None
                }
                Err(_) => Some(format!("{name}: {:?}", h.host.take().last().map(|r| r.message.clone()))),
            }
        })
        .collect();
    assert!(
        stale.is_empty(),
        "{} of {} seeds in {} are refused (a state layout changed; rewrite them with `{rewrite}`):\n{}",
        stale.len(),
        seeds.len(),
        dir.display(),
        stale.join("\n")
    );
    seeds.len()
}

/// The serialized form of the instance's current state.
pub fn serialized<A: Api>(i: &Instance<A>) -> Vec<u8> {
    let mut s = i.get_fmu_state();
    let bytes = i.serialize(s);
    ok(i.free_fmu_state(&mut s));
    bytes
}

/// The state-machine states an FMU state never holds (a call in progress, Fatal, a failed
/// or canceled step; in FMI 3.0 also FMI 2.0's Error state, which FMI 3.0 does not have),
/// each written into the current state of `i`, an instance of the FMU whose model is `M`:
/// every one must be refused naming it, and the instance can still be reset (no restored
/// state leaves an instance that can be neither reset nor freed).
pub fn check_uncaptured_states_refused<M: Serialize + DeserializeOwned, A: Api>(i: &Instance<A>) {
    let bytes = serialized(i);
    let mut states = vec![
        (State::StepInProgress, "StepInProgress"),
        (State::Fatal, "Fatal"),
        (State::StepFailed, "StepFailed"),
        (State::StepCanceled, "StepCanceled"),
    ];
    if A::VERSION == FmiVersion::Fmi3 {
        states.push((State::Error, "Error"));
    }
    let cases: Vec<_> = states
        .iter()
        .map(|&(state, name)| {
            let crafted = edit_state::<M, A>(i.h, &bytes, |s| s.state = state);
            (format!("state {name}"), crafted, vec![name])
        })
        .collect();
    assert_states_refused(i, &cases);
    ok(i.reset());
}

/// Whether `crafted` is refused by the deserialize function of the instance `i` with an
/// error, no state and a log line containing every one of `needles`, leaving the instance
/// in the state the standard prescribes after an error (FMI 2.0: as it was; FMI 3.0:
/// Terminated); `Err` says what went wrong.
pub fn state_refusal<A: Api>(i: &Instance<A>, crafted: &[u8], needles: &[&str], what: &str) -> Result<(), String> {
    let h = i.h;
    h.host.take();
    let before = i.state();
    let result = i.deserialize(crafted);
    let log = h.host.take();
    if let Ok(mut s) = result {
        ok(i.free_fmu_state(&mut s));
        return Err(format!("{what}: the crafted state was accepted"));
    }
    if result != Err(A::ERROR) {
        return Err(format!("{what}: {result:?}"));
    }
    let line = log.iter().find(|r| r.is_error() && r.message.starts_with(A::DESERIALIZE_NAME));
    let Some(line) = line else { return Err(format!("{what}: refused without a log line: {log:?}")) };
    for needle in needles {
        if !line.message.contains(needle) {
            return Err(format!("{what}: the message does not name {needle:?}: {}", line.message));
        }
    }
    if i.state() != before.map(|s| after_refusal(A::VERSION, s)) {
        return Err(format!("{what}: after the refusal the instance is in {:?}", i.state()));
    }
    Ok(())
}

/// Every `(what, crafted buffer, needles)` must pass [`state_refusal`]; panics listing
/// every one that does not.
pub fn assert_states_refused<A: Api>(i: &Instance<A>, cases: &[(String, Vec<u8>, Vec<&str>)]) {
    let failures: Vec<String> =
        cases.iter().filter_map(|(what, crafted, needles)| state_refusal(i, crafted, needles, what).err()).collect();
    assert!(
        failures.is_empty(),
        "{} of {} crafted states not refused as they should be:\n{}",
        failures.len(),
        cases.len(),
        failures.join("\n")
    );
}

// ---------------------------------------------------------------------------------------
// The experiment's tolerance (fmi2SetupExperiment, fmi3EnterInitializationMode)

/// A tolerance that is not a finite number > 0 is refused when toleranceDefined (with a
/// message naming it), accepted and ignored when not; a valid one is accepted.
pub fn check_tolerance_argument<A: Api>(h: &Harness<A>) {
    for bad in [-1.0, -1e-6, 0.0, -0.0, f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let i = h.instantiate("tolerance");
        h.host.take();
        // SAFETY: a live instance of this FMU.
        let status = unsafe { h.x.enter_initialization(i.c, true, bad, 0.0, false, 0.0) };
        let log = h.host.take();
        assert_eq!(status, A::ERROR, "tolerance = {bad} with toleranceDefined accepted");
        assert!(
            log.iter().any(|r| r.is_error() && r.message.contains("tolerance") && r.message.contains("> 0")),
            "tolerance = {bad}: no message naming the tolerance and its range: {log:?}"
        );
        assert_eq!(i.state(), Some(after_refusal(A::VERSION, State::Instantiated)));
        ok(i.reset());
        // not defined: ignored
        // SAFETY: as above.
        ok(unsafe { h.x.enter_initialization(i.c, false, bad, 0.0, false, 0.0) });
    }
    let i = h.instantiate("tolerance");
    // SAFETY: as above.
    ok(unsafe { h.x.enter_initialization(i.c, true, 1e-6, 0.0, false, 0.0) });
}

// ---------------------------------------------------------------------------------------
// Strings that are not UTF-8

/// Instantiation with a name or token (GUID, instantiationToken) that is not UTF-8: NULL,
/// and a message that says so (not that the string is missing).
pub fn check_non_utf8_strings<A: Api>(h: &Harness<A>) {
    let bad = CString::new(vec![b'a', 0xff, 0xfe, b'z']).unwrap();
    let token = CString::new(h.guid()).unwrap();
    let name = CString::new("utf8").unwrap();
    for (what, name, token, needle) in [
        ("instance name", bad.as_ptr(), token.as_ptr(), "instance name"),
        (A::TOKEN_NAME, name.as_ptr(), bad.as_ptr(), A::TOKEN_NAME),
    ] {
        h.host.take();
        // SAFETY: valid NUL-terminated strings and callbacks; logging on (FMI 3.0 logs
        // nothing otherwise).
        let c = unsafe { h.x.instantiate(&h.host, name, token, true, true) };
        let log = h.host.take();
        assert!(c.is_null(), "a {what} that is not UTF-8 was accepted");
        assert!(
            log.iter().any(|r| r.is_error() && r.message.contains(needle) && r.message.contains("not valid UTF-8")),
            "{what}: the message does not say the {what} is not valid UTF-8: {log:?}"
        );
    }
}

// ---------------------------------------------------------------------------------------
// Calls from inside the FMU's own callbacks

/// A call that makes the FMU log while it runs, with what it is called in messages.
pub type Provoke<'a, A = crate::Exports> = (&'a str, &'a dyn Fn(&Instance<A>));

/// For each `provoke` (a call on the instance that makes the FMU log while the call runs),
/// the logger calls every function of the FMU on the same instance, its FreeInstance last:
/// each must be refused (an error, a log line naming it), and once `provoke` returns the
/// instance must still be live, in the state and with the values a twin instance has after
/// the same `provoke` without the calls from its logger, and still step.
pub fn check_reentrant_calls_refused<A: Api>(h: &Harness<A>, provokes: &[Provoke<A>]) {
    // The hook must be 'static: it gets a harness of its own for the same exports.
    let inner: &'static Harness<A> = Box::leak(Box::new(Harness::new(h.x)));
    for (what, provoke) in provokes {
        let twin = h.initialized("twin", 0.0);
        ok(twin.do_step(0.0, 1e-3));
        provoke(&twin);
        let expected = (twin.state(), twin.bits());
        let i = h.initialized("reentrant", 0.0);
        ok(i.do_step(0.0, 1e-3));
        h.host.take();
        let component = i.c as usize;
        let results: Arc<Mutex<Vec<(A::Function, A::Status)>>> = Arc::default();
        let record = results.clone();
        let all = h.x.functions();
        h.host.set_hook(Some(Box::new(move |_: &LogRecord| {
            let c = component as *mut std::os::raw::c_void;
            let mut out = record.lock().unwrap();
            if !out.is_empty() {
                return;
            }
            let mut functions: Vec<A::Function> = all.iter().copied().filter(|f| *f != A::FREE_INSTANCE).collect();
            functions.push(A::FREE_INSTANCE);
            for f in functions {
                // SAFETY: the instance is live (a correct FMU refuses to free it here).
                let status = unsafe { inner.call_well_formed(c, f) };
                out.push((f, status));
            }
        })));
        provoke(&i);
        h.host.set_hook(None);
        let log = h.host.take();
        let results = results.lock().unwrap().clone();
        assert!(!results.is_empty(), "{what}: the FMU did not log during the call, nothing was tried");
        assert!(i.state().is_some(), "{what}: the instance was freed from inside its own logger callback");
        for (f, status) in &results {
            let name = A::name(*f);
            if *f != A::FREE_INSTANCE {
                assert_eq!(*status, A::ERROR, "{what}: {name} from inside the logger was not refused");
            }
            assert!(
                log.iter().any(|r| r.is_error() && r.message.starts_with(name) && r.message.contains("while")),
                "{what}: no message for the refused {name}: {log:?}"
            );
        }
        assert_eq!((i.state(), i.bits()), expected, "{what}: the calls from inside the logger changed the instance");
        if i.state() == Some(State::StepComplete) {
            ok(i.do_step(i.last_successful_time(), 1e-3));
        }
        h.host.take();
    }
}

// ---------------------------------------------------------------------------------------
// Time

/// Communication points a little behind the FMU's time (inside any round-off tolerance),
/// with steps shorter than the lag: the instance's time never decreases, and a normal step
/// from there still works.
pub fn check_time_never_goes_backward<A: Api>(h: &Harness<A>) {
    let i = h.initialized("time", 0.0);
    let mut t = 0.0;
    for _ in 0..10 {
        ok(i.do_step(t, 1e-3));
        t += 1e-3;
    }
    let mut last = i.last_successful_time();
    let start = last;
    for k in 0..200 {
        let lag = 5e-10 * last.abs().max(1.0);
        let status = i.do_step(last - lag, 0.4 * lag);
        let now = i.last_successful_time();
        assert!(now >= last, "step {k}: the time went back from {last} to {now} ({status:?})");
        last = now;
    }
    assert!(last >= start);
    let lag = 5e-10 * last.abs().max(1.0);
    ok(i.do_step(last - lag, 1e-3));
    assert!(i.last_successful_time() >= last);
    h.host.take();
}
