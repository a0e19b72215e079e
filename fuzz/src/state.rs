//! Crafted FMU states: the fuzzer writes the payload (postcard-encoded snapshot) of a
//! serialized state; the envelope (magic, version, GUID, lengths) and the CRC-32 are made
//! valid around it, so every mutation reaches the decoder and the FMU's own checks.
//!
//! Most mutations generate valid states ([`crate::generate`]: the FMU's own states after
//! generated closed-loop runs, from the input's state or a real one); the rest break
//! invariants: [`mutate_fields`] decodes the payload as the FMU's snapshot
//! type with a tracing postcard flavor, which records where every 8-byte number (an f64)
//! and every one-byte value (a tag, a bool, a small integer) lies, and overwrites one of
//! them in place with a value chosen to break an invariant (NaN, infinities, zero, a
//! neighbour of the value, another field's value...), or libFuzzer's own byte-level
//! mutations. [`StateTarget::mutate`] mixes them.
//!
//! Input layout: `[flags, drive, payload...]`. `flags` bit 0: pass `[payload...]` as the
//! whole buffer instead (the envelope fuzzed too); bit 1: deserialize into an instance
//! that is only instantiated (else one initialized at t = 0). `drive` chooses the inputs
//! of the steps taken after a state is accepted.
//!
//! Checked: a refused buffer gives fmi2Error, a log line and no state, and leaves the
//! instance as it was; an accepted one restores with fmi2SetFMUstate into a state
//! fmi2GetFMUstate can capture, every readable Real is finite, it serializes again into a
//! buffer that is accepted again, each step returns fmi2OK with finite outputs and a
//! monotonic time, or refuses, or fails into the Error state; fmi2Reset then gives an
//! instance whose legal run is bitwise that of a fresh one.
//!
//! Counted: runs, refusals, restores, and restores in StepComplete that were then stepped;
//! the counts are printed when the process exits (`state target: ...`, scripts/fuzz shows
//! that line), and every 2^k runs with FUZZ_STATS=1.

use std::cell::RefCell;
use std::sync::atomic::{AtomicU64, Ordering};

use serde::de::DeserializeOwned;

use fmu::ffi::fmi2Status;
use fmu::model_description::ValueType;
use fmu::State;
use fmu_testing::hostile::reseal;

use crate::generate::{Explore, Generator, Rng};
use fmu_testing::{ok, Harness, Instance, Script, Trace};

/// Steps taken from an accepted state.
pub const STEPS: usize = 8;

/// The states fmi2GetFMUstate of these FMUs can capture.
const CAPTURED: [State; 5] =
    [State::Instantiated, State::InitializationMode, State::StepComplete, State::Terminated, State::Error];

/// Sets the inputs of step `k` from the `drive` byte.
pub type Drive = fn(&Instance, usize, u8);

pub struct StateTarget {
    pub h: &'static Harness,
    /// A serialized state of this FMU: its envelope is reused around fuzzed payloads.
    template: Vec<u8>,
    script: Script<'static>,
    reference: Trace,
    drive: Drive,
    generator: Generator,
    report: bool,
}

/// Inputs run, refused at fmi2DeSerializeFMUstate, restored, restored in StepComplete
/// (then stepped), over the process (one state target per process): to see how far the
/// fuzzer gets past the checks.
static COUNTS: [AtomicU64; 4] = [AtomicU64::new(0), AtomicU64::new(0), AtomicU64::new(0), AtomicU64::new(0)];

fn counts_line() -> String {
    let c: Vec<u64> = COUNTS.iter().map(|c| c.load(Ordering::Relaxed)).collect();
    let share = if c[0] == 0 { 0.0 } else { 100.0 * c[3] as f64 / c[0] as f64 };
    let (refused, first) = crate::generate::self_refusals();
    let mut line = format!(
        "state target: {} runs, {} refused, {} restored, {} restored in StepComplete and stepped ({share:.1} %); \
         {refused} generated states refused by the FMU that captured them",
        c[0], c[1], c[2], c[3]
    );
    if let Some(first) = first {
        line += &format!(", first: {first}");
    }
    line
}

extern "C" fn print_counts() {
    eprintln!("{}", counts_line());
}

extern "C" {
    fn atexit(f: extern "C" fn()) -> std::os::raw::c_int;
}

impl StateTarget {
    pub fn new(h: &'static Harness, script: Script<'static>, drive: Drive, explore: Explore) -> Self {
        let i = h.initialized("template", 0.0);
        let mut s = i.get_fmu_state();
        let template = i.serialize(s);
        ok(i.free_fmu_state(&mut s));
        let reference = h.instantiate("reference").run(&script);
        h.host.take();
        let report = std::env::var_os("FUZZ_STATS").is_some();
        let generator = Generator::new(h, template.clone(), &explore);
        // SAFETY: registers a function without arguments that only reads atomics; libFuzzer
        // ends a run with exit(), which calls it.
        unsafe { atexit(print_counts) };
        StateTarget { h, template, script, reference, drive, generator, report }
    }

    pub fn generator(&self) -> &Generator {
        &self.generator
    }

    /// libFuzzer's custom mutator for this target of model `M`: 11 in 16 calls a state
    /// generated valid ([`Generator::generate`]), 2 in 16 [`mutate_fields`], the rest
    /// (and whenever a generated state does not fit `max_size`) libFuzzer's own
    /// mutations. Returns the new size.
    pub fn mutate<M: DeserializeOwned>(&self, data: &mut [u8], size: usize, max_size: usize, seed: u32) -> usize {
        let tail = data[..size].iter().rev().take(8).fold(0u64, |h, &b| h << 8 | u64::from(b));
        let mut r = Rng::new(u64::from(seed) << 32 ^ tail ^ size as u64);
        let choice = r.below(16);
        if choice < 11 && size >= 2 {
            let payload = if size > 2 { &data[2..size] } else { &[][..] };
            let new = self.generator.generate(payload, &mut r);
            if new.len() + 2 <= max_size {
                data[0] = 0;
                data[1] = r.next() as u8;
                data[2..2 + new.len()].copy_from_slice(&new);
                return new.len() + 2;
            }
        }
        if (11..13).contains(&choice) {
            return mutate_fields::<M>(data, size, max_size, r.next() as u32 | 1);
        }
        libfuzzer_sys::fuzzer_mutate(data, size, max_size)
    }

    /// Serialized states of this FMU taken along `script` (the target's own, or one with
    /// other parameters) after each of `points` steps, and in the states before and after
    /// stepping, as seed inputs (`[0, 0, payload]`).
    pub fn seeds(&self, script: &Script, points: &[usize]) -> Vec<Vec<u8>> {
        let h = self.h;
        let seed = |i: &Instance| {
            let mut s = i.get_fmu_state();
            let bytes = i.serialize(s);
            ok(i.free_fmu_state(&mut s));
            [vec![0u8, 0u8], fmu_testing::hostile::payload(&bytes)].concat()
        };
        let mut out = vec![];
        let i = h.instantiate("seed");
        for (vr, v) in &script.parameters {
            ok(i.set_value(*vr, v));
        }
        out.push(seed(&i));
        ok(i.setup(script.start, Some(10.0)));
        ok(i.enter());
        out.push(seed(&i));
        ok(i.exit());
        let mut done = 0;
        for &k in points {
            i.continue_run(script, done, k);
            done = k;
            out.push(seed(&i));
        }
        ok(i.terminate());
        out.push(seed(&i));
        h.host.take();
        out
    }

    fn count(&self, i: usize) {
        let n = COUNTS[i].fetch_add(1, Ordering::Relaxed) + 1;
        if self.report && i == 0 && n.is_power_of_two() {
            eprintln!("{}", counts_line());
        }
    }

    pub fn run(&self, data: &[u8]) {
        self.count(0);
        let (flags, drive, payload) = match data {
            [f, d, rest @ ..] => (*f, *d, rest),
            _ => return,
        };
        let h = self.h;
        let buffer = if flags & 1 == 1 { payload.to_vec() } else { reseal(&self.template, payload) };
        let i = if flags & 2 == 2 { h.instantiate("fuzz") } else { h.initialized("fuzz", 0.0) };
        h.host.take();
        let before = i.state();
        let state = match i.deserialize(&buffer) {
            Err(status) => {
                self.count(1);
                let log = h.host.take();
                assert_eq!(status, fmi2Status::fmi2Error);
                assert!(
                    log.iter().any(|r| r.is_error() && r.message.starts_with("fmi2DeSerializeFMUstate")),
                    "refused without a message: {log:?}"
                );
                assert_eq!(i.state(), before, "a refused state changed the instance");
                return;
            }
            Ok(s) => s,
        };
        ok(i.set_fmu_state(state));
        self.count(2);
        let restored = i.state().expect("a live instance");
        assert!(CAPTURED.contains(&restored), "restored into {restored:?}");
        if restored != State::Instantiated {
            assert_reals_finite(&i, restored);
        }
        // What the FMU accepted, it serializes into a buffer it accepts again.
        let again = i.serialize(state);
        let mut copy =
            i.deserialize(&again).unwrap_or_else(|_| panic!("re-serialized state refused: {:?}", h.host.take()));
        ok(i.free_fmu_state(&mut copy));
        if restored == State::StepComplete {
            self.count(3);
            for k in 0..STEPS {
                (self.drive)(&i, k, drive);
                let t = i.last_successful_time();
                let status = i.do_step(t, 1e-3);
                match (status, i.state()) {
                    (fmi2Status::fmi2OK, Some(State::StepComplete)) => {
                        assert!(i.last_successful_time() >= t, "time went back");
                        assert_reals_finite(&i, State::StepComplete);
                    }
                    (fmi2Status::fmi2Error, Some(State::StepComplete)) => {}
                    (fmi2Status::fmi2Error, Some(State::Error)) => break,
                    other => panic!("fmi2DoStep from a restored state: {other:?} {:?}", h.host.take()),
                }
            }
        }
        let mut state = state;
        ok(i.free_fmu_state(&mut state));
        ok(i.reset());
        let trace = i.run(&self.script);
        assert!(trace == self.reference, "after fmi2Reset the legal run differs from a fresh instance's");
        h.host.take();
    }
}

fn assert_reals_finite(i: &Instance, state: State) {
    for v in i.h.info().variables.iter().filter(|v| v.value_type == ValueType::Real) {
        let (status, x) = i.get_real(v.value_reference);
        // In initialization mode outputs are computed from the parameters, which may be
        // refused there (with a message) while they do not fit together.
        if status == fmi2Status::fmi2OK {
            assert!(x.is_finite(), "{} = {x} in state {state:?}", v.name);
        } else {
            assert_eq!(state, State::InitializationMode, "fmi2GetReal({}) failed in {state:?}", v.name);
        }
    }
}

// ---------------------------------------------------------------------------------------
// Field-aware mutation

/// A postcard flavor over a slice that records the offset and width of every read.
struct Tracing<'de> {
    data: &'de [u8],
    at: usize,
    reads: &'de RefCell<Vec<(usize, usize)>>,
}

impl<'de> postcard::de_flavors::Flavor<'de> for Tracing<'de> {
    type Remainder = ();
    type Source = &'de [u8];

    fn pop(&mut self) -> postcard::Result<u8> {
        self.try_take_n(1).map(|b| b[0])
    }

    fn try_take_n(&mut self, n: usize) -> postcard::Result<&'de [u8]> {
        let end = self.at.checked_add(n).ok_or(postcard::Error::DeserializeUnexpectedEnd)?;
        let bytes = self.data.get(self.at..end).ok_or(postcard::Error::DeserializeUnexpectedEnd)?;
        self.reads.borrow_mut().push((self.at, n));
        self.at += n;
        Ok(bytes)
    }

    fn finalize(self) -> postcard::Result<()> {
        Ok(())
    }
}

/// The offsets and widths of the 8-byte and 1-byte values the payload holds as a
/// `Snapshot<M>`, as far as it decodes.
pub fn fields<M: DeserializeOwned>(payload: &[u8]) -> Vec<(usize, usize)> {
    let reads = RefCell::new(Vec::new());
    let flavor = Tracing { data: payload, at: 0, reads: &reads };
    let mut deserializer = postcard::Deserializer::from_flavor(flavor);
    let _ = <fmu::snapshot::Snapshot<M> as serde::Deserialize>::deserialize(&mut deserializer);
    reads.into_inner().into_iter().filter(|&(_, n)| n == 8 || n == 1).collect()
}

/// Values that break the invariants of a number.
const SPECIAL: [f64; 14] = [
    f64::NAN,
    f64::INFINITY,
    f64::NEG_INFINITY,
    0.0,
    -0.0,
    1.0,
    -1.0,
    f64::MAX,
    f64::MIN_POSITIVE,
    5e-324,
    1e300,
    1e-300,
    1e-12,
    1e9,
];

/// An invariant-breaking mutation for a state target of model `M`: for an odd `seed`,
/// overwrites one field of the payload (`data[2..size]`) in place, for an even one (or a
/// payload that does not decode at all) libFuzzer's own mutation. Returns the new size.
pub fn mutate_fields<M: DeserializeOwned>(data: &mut [u8], size: usize, max_size: usize, seed: u32) -> usize {
    if size < 3 || seed % 2 == 0 {
        return libfuzzer_sys::fuzzer_mutate(data, size, max_size);
    }
    let fields = fields::<M>(&data[2..size]);
    if fields.is_empty() {
        return libfuzzer_sys::fuzzer_mutate(data, size, max_size);
    }
    let mut r = seed.wrapping_mul(0x9e37_79b9);
    let mut next = || {
        r ^= r << 13;
        r ^= r >> 17;
        r ^= r << 5;
        r as usize
    };
    let (at, width) = fields[next() % fields.len()];
    let field = &mut data[2 + at..2 + at + width];
    if width == 1 {
        field[0] = [0u8, 1, 2, 3, 4, 5, 7, 8, 9, 0x7f, 0x80, 0xff][next() % 12];
        return size;
    }
    let old = f64::from_le_bytes(field.try_into().unwrap());
    // Another 8-byte field (there is at least this one).
    let others: Vec<usize> = fields.iter().filter(|f| f.1 == 8).map(|f| f.0).collect();
    let other_at = others[next() % others.len()];
    let new = match next() % 8 {
        0..=2 => SPECIAL[next() % SPECIAL.len()],
        3 => f64::from_bits(old.to_bits().wrapping_add(1)),
        4 => f64::from_bits(old.to_bits().wrapping_sub(1)),
        5 => -old,
        6 => old * [2.0, 0.5, 10.0, 0.1, 1e6, 1e-6][next() % 6],
        _ => f64::from_le_bytes(data[2 + other_at..2 + other_at + 8].try_into().unwrap()),
    };
    data[2 + at..2 + at + 8].copy_from_slice(&new.to_le_bytes());
    size
}
