//! Random FMI call sequences and their checker.
//!
//! A sequence is a list of [`Op`]s on two instance slots: any function in any state, value
//! references of the right type, the wrong type or unknown, values at and beyond their
//! ranges, NaN, infinities, huge numbers, zero-length and NULL arrays, FMU states of the
//! instance, of the other instance, freed or bogus, serialized buffers intact, truncated,
//! corrupted or of another FMU, steps at the right time or not, of any size and sign, and
//! calls on NULL components. (Calls on a freed component are undefined behaviour in
//! FMI 2.0 and the layer keeps no process-wide registry to catch them, so none are made.)
//!
//! The checker predicts every outcome from the standard (the state table of
//! [`crate::standard::standard_table`], which variables it lets a master set when, how a
//! communication point must match, all in [`crate::standard`]) and from the FMU's
//! modelDescription.xml as a master reads it (causality, variability, initial, min, max,
//! log categories), never from the layer's own rules, and checks, after every call:
//! - no panic happened anywhere (the process-wide panic recorder), and no log line says
//!   the layer caught one ("internal error (panic");
//! - a call the standard does not allow in the current state returns fmi2Error, logs
//!   "illegal call sequence" naming the function, and leaves the state unchanged;
//! - a refused argument returns fmi2Error with a log line naming the function, state
//!   unchanged; an accepted call returns fmi2OK without an error line; where the standard
//!   leaves the answer to the FMU (a communication point off by more than round-off but
//!   less than a millionth, an input set before initialization mode) either is accepted;
//! - every log line is sent with the format "%s";
//! - the instance's state is the one the standard prescribes;
//! - no call takes longer than [`CALL_TIME_LIMIT`];
//! - an accepted fmi2DoStep never fails inside the model (the FMU accepted the parameters
//!   at initialization and every input when it was set, so it must be able to step), and
//!   every Real it returns afterwards is finite.
//!
//! After the sequence every live instance is reset and runs a fixed legal [`Script`]; the

mod lifecycle;
mod ops;
mod run;
mod states;
mod values;

pub use ops::{op, prelude, sequence, BufArg, Callbacks, GuidArg, Op, RealArg, StateRef, Target, TimeArg, VrArg};

use std::time::{Duration, Instant};

use proptest::strategy::{Strategy, ValueTree};
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};

use crate::harness::Harness;
use crate::host::install_panic_recorder;
use crate::script::{Script, Trace};
use crate::standard::ModelDescription;
use run::Run;

/// Longest a single call may take (release build).
pub const CALL_TIME_LIMIT: Duration = Duration::from_secs(3);

/// A call still running after this long is taken to hang: the watchdog prints it with the
/// sequence so far and ends the test process (exit status 101), rather than letting the
/// test run into CI's time limit.
pub const HANG_LIMIT: Duration = Duration::from_secs(30);

/// The call in progress (start, description, calls of the sequence before it).
static IN_PROGRESS: std::sync::Mutex<Option<(Instant, String, Vec<String>)>> = std::sync::Mutex::new(None);

fn start_watchdog() {
    static ONCE: std::sync::OnceLock<()> = std::sync::OnceLock::new();
    ONCE.get_or_init(|| {
        std::thread::Builder::new()
            .name("fmi-call-watchdog".into())
            .spawn(|| loop {
                std::thread::sleep(Duration::from_millis(500));
                let guard = IN_PROGRESS.lock().unwrap_or_else(|p| p.into_inner());
                if let Some((since, what, history)) = guard.as_ref() {
                    if since.elapsed() > HANG_LIMIT {
                        eprintln!(
                            "random call sequences: a call has not returned after {:?}: {what}\nsequence so far:\n{}",
                            since.elapsed(),
                            history.join("\n")
                        );
                        std::process::exit(101);
                    }
                }
            })
            .expect("spawn the watchdog");
    });
}

/// Counts of what the random sequences did.
#[derive(Clone, Debug, Default)]
pub struct Stats {
    pub sequences: u64,
    pub calls: u64,
    pub ok: u64,
    pub illegal_sequence: u64,
    pub refused: u64,
    pub discard: u64,
    pub model_refusals: u64,
    pub steps: u64,
    pub null_component: u64,
    pub resets_checked: u64,
    /// Accepted steps that failed inside the model (fmi2Error, Error state), when allowed.
    pub model_failures: u64,
    /// The first few of those: the log line and the calls before it.
    pub failure_examples: Vec<String>,
}

/// The same serialized state with a different GUID (and a correct checksum), as another
/// FMU of this project would write it.
pub fn foreign_guid(bytes: &[u8]) -> Vec<u8> {
    if bytes.len() < 12 {
        return bytes.to_vec();
    }
    let guid_len = u16::from_le_bytes([bytes[6], bytes[7]]) as usize;
    let mut out = bytes[..bytes.len() - 4].to_vec();
    if guid_len > 2 && 8 + guid_len <= out.len() {
        let at = 8 + guid_len - 2;
        out[at] = if out[at] == b'0' { b'1' } else { b'0' };
    }
    let crc = crc32fast::hash(&out);
    out.extend_from_slice(&crc.to_le_bytes());
    out
}

/// Runs `cases` random sequences (PROPTEST_CASES overrides) against the FMU of `h`;
/// panics with the shrunk failing sequence. `script` is the fixed legal run checked after
/// `fmi2Reset`. With `allow_model_failures`, an accepted step that fails inside the model
/// (fmi2Error with a log line, Error state) is counted in [`Stats::model_failures`]
/// instead of failing the test; everything else is still checked, including that the
/// instance then refuses everything but the calls allowed in the Error state and that
/// fmi2Reset recovers it.
pub fn check_random_sequences(
    h: &Harness,
    script: &Script,
    cases: u32,
    max_len: usize,
    allow_model_failures: bool,
) -> Stats {
    install_panic_recorder();
    start_watchdog();
    let reference = h.instantiate("reference").run(script);
    h.host.take();
    let description = ModelDescription::parse(&model_description::model_description_xml(h.info()));
    let cases = std::env::var("PROPTEST_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(cases);
    let config = Config { cases, failure_persistence: None, max_shrink_iters: 2000, ..Config::default() };
    // Deterministic by default (CI sees the same sequences every run); FMU_RANDOM_SEED=n
    // explores other ones.
    let seed: u64 = std::env::var("FMU_RANDOM_SEED").ok().and_then(|v| v.parse().ok()).unwrap_or(0x1987_0000_0002);
    let mut key = [0u8; 32];
    key[..8].copy_from_slice(&seed.to_le_bytes());
    let rng = proptest::test_runner::TestRng::from_seed(proptest::test_runner::RngAlgorithm::ChaCha, &key);
    let mut runner = TestRunner::new_with_rng(config, rng);
    let total = std::cell::RefCell::new(Stats::default());
    let result = runner.run(&sequence(max_len), |ops| {
        let mut run = Run::new(h, &description, allow_model_failures);
        for op in &ops {
            run.history.push(format!("{op:?}"));
            run.apply(op)?;
        }
        run.finish(script, &reference)?;
        let mut t = total.borrow_mut();
        let s = &run.stats;
        t.sequences += 1;
        t.calls += s.calls;
        t.ok += s.ok;
        t.illegal_sequence += s.illegal_sequence;
        t.refused += s.refused;
        t.discard += s.discard;
        t.model_refusals += s.model_refusals;
        t.steps += s.steps;
        t.null_component += s.null_component;
        t.resets_checked += s.resets_checked;
        t.model_failures += s.model_failures;
        if t.failure_examples.len() < 5 {
            t.failure_examples.extend(s.failure_examples.iter().cloned());
        }
        Ok(())
    });
    if let Err(e) = result {
        panic!("{} random call sequences: {e}", h.info().model_name);
    }
    let stats = total.into_inner();
    eprintln!("{} (seed {seed}, {cases} cases): {stats:?}", h.info().model_name);
    stats
}

/// One random sequence drawn from `bytes`, how a coverage-guided fuzzer drives the same
/// generator: the first byte chooses the prelude of [`sequence`] (live or initialized
/// instances to start from), and each following chunk of [`BYTES_PER_CALL`] bytes seeds
/// the generator of one call. A mutation of the bytes therefore changes one call, and
/// inserting, erasing or crossing over chunks inserts, erases or exchanges calls.
/// (Proptest's pass-through RNG, which reads the bytes directly, is no use here: the
/// string strategies split its bytes between derived generators until they are
/// exhausted, and on the zeros it then returns, rejection sampling never ends.)
pub fn sequence_from_bytes(bytes: &[u8], max_len: usize) -> Vec<Op> {
    let Some((&prelude, calls)) = bytes.split_first() else { return Vec::new() };
    let mut all = ops::prelude(prelude);
    for chunk in calls.chunks(BYTES_PER_CALL).take(max_len) {
        let mut seed = [0u8; 32];
        seed[..chunk.len()].copy_from_slice(chunk);
        let rng = TestRng::from_seed(RngAlgorithm::ChaCha, &seed);
        let mut runner = TestRunner::new_with_rng(Config::default(), rng);
        if let Ok(tree) = op().new_tree(&mut runner) {
            all.push(tree.current());
        }
    }
    all
}

/// The bytes of a fuzz input that make one call of [`sequence_from_bytes`].
pub const BYTES_PER_CALL: usize = 8;

/// The longest sequence the fuzz targets draw (the proptest tests draw up to 44 calls).
pub const MAX_OPS_FROM_BYTES: usize = 48;

/// What [`check_sequence`] needs once per process: the description as a master parses it
/// and the trace of the fixed legal script on a fresh instance.
pub struct Oracle {
    description: ModelDescription,
    reference: Trace,
}

impl Oracle {
    pub fn new(h: &Harness, script: &Script) -> Self {
        install_panic_recorder();
        start_watchdog();
        let reference = h.instantiate("reference").run(script);
        h.host.take();
        let description = ModelDescription::parse(&model_description::model_description_xml(h.info()));
        Oracle { description, reference }
    }
}

/// Runs `ops` with every check of [`check_random_sequences`] (no model failures allowed)
/// and the final reset-and-replay of `script`; `Err` describes the first failure.
pub fn check_sequence(h: &Harness, oracle: &Oracle, script: &Script, ops: &[Op]) -> Result<Stats, String> {
    let mut run = Run::new(h, &oracle.description, false);
    for op in ops {
        run.history.push(format!("{op:?}"));
        run.apply(op).map_err(|e| format!("{e}\nsequence:\n{}", run.history.join("\n")))?;
    }
    run.finish(script, &oracle.reference).map_err(|e| format!("{e}\nsequence:\n{}", run.history.join("\n")))?;
    Ok(run.stats.clone())
}
