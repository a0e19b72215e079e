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
//! [`super::standard_table`], the variable table's causality, variability and range) and
//! checks, after every call:
//! - no panic happened anywhere (the process-wide panic recorder), and no log line says
//!   the layer caught one ("internal error (panic");
//! - a call the standard does not allow in the current state returns fmi2Error, logs
//!   "illegal call sequence" naming the function, and leaves the state unchanged;
//! - a refused argument returns fmi2Error with a log line naming the function, state
//!   unchanged; an accepted call returns fmi2OK without an error line;
//! - every log line is sent with the format "%s";
//! - the instance's state is the one the standard prescribes;
//! - no call takes longer than [`CALL_TIME_LIMIT`];
//! - an accepted fmi2DoStep never fails inside the model (the FMU accepted the parameters
//!   at initialization and every input when it was set, so it must be able to step), and
//!   every Real it returns afterwards is finite.
//!
//! After the sequence every live instance is reset and runs a fixed legal [`Script`]; the
//! trace must be bitwise the one of a fresh instance.

use std::ffi::{CStr, CString};
use std::os::raw::c_int;
use std::ptr;
use std::time::{Duration, Instant};

use model_description::{Value, ValueType, Variable};
use proptest::prelude::*;
use proptest::test_runner::{Config, TestCaseError, TestRunner};

use super::{panic_count, panics_since, standard_allows, Harness, Script, Trace};
use crate::ffi::*;
use crate::{Function, State};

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

const SLOTS: usize = 2;

#[derive(Clone, Debug)]
pub enum VrArg {
    /// The i-th (mod count) variable of the call's type.
    OfType(usize),
    /// The i-th (mod count) parameter or input of the call's type.
    Settable(usize),
    /// Any value reference in the table (type may not match).
    Any(u32),
    /// A value reference past the table.
    Unknown(u32),
}

#[derive(Clone, Debug)]
pub enum RealArg {
    Start,
    Scaled(f64),
    Min,
    Max,
    BelowMin,
    AboveMax,
    Lit(f64),
    Bits(u64),
}

#[derive(Clone, Debug)]
pub enum TimeArg {
    Current,
    Ulps(i8),
    Offset(f64),
    Lit(f64),
}

#[derive(Clone, Debug)]
pub enum StateRef {
    /// The i-th (mod count) state this instance handed out.
    Own(usize),
    /// A state of the other instance.
    Foreign(usize),
    /// A state freed earlier.
    Stale(usize),
    Null,
    /// A pointer to something that is not an FMU state.
    Bogus,
}

#[derive(Clone, Debug)]
pub enum BufArg {
    Valid(usize),
    Truncated(usize, f64),
    Flipped(usize, f64, u8),
    Extended(usize),
    ForeignGuid(usize),
    Garbage(Vec<u8>),
    Empty,
    Null(usize),
}

#[derive(Clone, Debug)]
pub enum Target {
    Slot(u8),
    Null,
}

#[derive(Clone, Debug)]
pub enum GuidArg {
    Right,
    Wrong,
    Null,
}

#[derive(Clone, Debug)]
pub enum Callbacks {
    Logger,
    NoLogger,
    Null,
}

#[derive(Clone, Debug)]
pub enum Op {
    Instantiate {
        slot: u8,
        name: Option<String>,
        fmu_type: c_int,
        guid: GuidArg,
        callbacks: Callbacks,
        logging_on: bool,
    },
    Simple {
        target: Target,
        f: Function,
    },
    SetDebugLogging {
        slot: u8,
        on: bool,
        categories: Option<Vec<Option<String>>>,
        n: usize,
    },
    Setup {
        slot: u8,
        tol_defined: bool,
        tol: f64,
        start: f64,
        stop: Option<f64>,
    },
    Get {
        slot: u8,
        ty: ValueType,
        vrs: Vec<VrArg>,
        null_vrs: bool,
        null_out: bool,
    },
    SetReal {
        slot: u8,
        vrs: Vec<VrArg>,
        values: Vec<RealArg>,
        null_vrs: bool,
        null_values: bool,
    },
    SetInteger {
        slot: u8,
        vrs: Vec<VrArg>,
        values: Vec<i32>,
        null_values: bool,
    },
    SetBoolean {
        slot: u8,
        vrs: Vec<VrArg>,
        values: Vec<i32>,
        null_values: bool,
    },
    SetString {
        slot: u8,
        vrs: Vec<VrArg>,
        values: Vec<Option<String>>,
    },
    GetState {
        slot: u8,
        target: StateRef,
        null_pointer: bool,
    },
    SetState {
        slot: u8,
        which: StateRef,
    },
    FreeState {
        slot: u8,
        which: StateRef,
        null_pointer: bool,
    },
    StateSize {
        slot: u8,
        which: StateRef,
        null_size: bool,
    },
    Serialize {
        slot: u8,
        which: StateRef,
        size_delta: i64,
        null_buffer: bool,
    },
    Deserialize {
        slot: u8,
        buffer: BufArg,
        null_state: bool,
    },
    DoStep {
        slot: u8,
        t: TimeArg,
        h: f64,
        no_set_prior: bool,
    },
    Status {
        slot: u8,
        f: Function,
        kind: c_int,
        null_value: bool,
    },
    PlatformAndVersion,
}

fn special_reals() -> impl Strategy<Value = f64> {
    prop_oneof![
        Just(f64::NAN),
        Just(-f64::NAN),
        Just(f64::INFINITY),
        Just(f64::NEG_INFINITY),
        Just(1e300),
        Just(-1e300),
        Just(f64::MAX),
        Just(f64::MIN),
        Just(5e-324),
        Just(-0.0),
        Just(0.0),
        Just(1.0),
        Just(-1.0),
        Just(1e-300),
        Just(1e6),
        Just(-1e6),
    ]
}

fn real_arg() -> impl Strategy<Value = RealArg> {
    prop_oneof![
        4 => Just(RealArg::Start),
        3 => prop_oneof![Just(0.5), Just(0.9), Just(1.1), Just(2.0), Just(-1.0), Just(10.0), Just(1e-3), Just(0.0)].prop_map(RealArg::Scaled),
        1 => Just(RealArg::Min),
        1 => Just(RealArg::Max),
        1 => Just(RealArg::BelowMin),
        1 => Just(RealArg::AboveMax),
        3 => special_reals().prop_map(RealArg::Lit),
        1 => any::<u64>().prop_map(RealArg::Bits),
    ]
}

fn vr_arg() -> impl Strategy<Value = VrArg> {
    prop_oneof![
        3 => any::<usize>().prop_map(VrArg::OfType),
        4 => any::<usize>().prop_map(VrArg::Settable),
        1 => (0u32..64).prop_map(VrArg::Any),
        1 => prop_oneof![Just(u32::MAX), 64u32..1000, Just(0x8000_0000)].prop_map(VrArg::Unknown),
    ]
}

fn vrs() -> impl Strategy<Value = Vec<VrArg>> {
    prop::collection::vec(vr_arg(), 0..4)
}

fn slot() -> impl Strategy<Value = u8> {
    prop_oneof![4 => Just(0u8), 1 => Just(1u8)]
}

fn state_ref() -> impl Strategy<Value = StateRef> {
    prop_oneof![
        5 => any::<usize>().prop_map(StateRef::Own),
        1 => any::<usize>().prop_map(StateRef::Foreign),
        1 => any::<usize>().prop_map(StateRef::Stale),
        1 => Just(StateRef::Null),
        1 => Just(StateRef::Bogus),
    ]
}

fn buf_arg() -> impl Strategy<Value = BufArg> {
    prop_oneof![
        4 => any::<usize>().prop_map(BufArg::Valid),
        2 => (any::<usize>(), 0.0..1.0f64).prop_map(|(i, f)| BufArg::Truncated(i, f)),
        3 => (any::<usize>(), 0.0..1.0f64, 1u8..=255).prop_map(|(i, f, x)| BufArg::Flipped(i, f, x)),
        1 => any::<usize>().prop_map(BufArg::Extended),
        2 => any::<usize>().prop_map(BufArg::ForeignGuid),
        1 => prop::collection::vec(any::<u8>(), 0..64).prop_map(BufArg::Garbage),
        1 => Just(BufArg::Empty),
        1 => prop_oneof![Just(0usize), Just(16usize)].prop_map(BufArg::Null),
    ]
}

fn step_size() -> impl Strategy<Value = f64> {
    prop_oneof![
        20 => Just(1e-3),
        3 => Just(1e-4),
        2 => Just(1e-5),
        3 => Just(5e-3),
        2 => Just(0.02),
        1 => Just(0.1),
        1 => Just(1.0),
        1 => prop_oneof![
            Just(0.0), Just(-0.0), Just(-1e-3), Just(f64::NAN), Just(f64::INFINITY), Just(f64::NEG_INFINITY),
            Just(1e-12), Just(5e-324), Just(2.0), Just(10.0), Just(1e6), Just(1e300), Just(f64::MAX)
        ],
    ]
}

fn time_arg() -> impl Strategy<Value = TimeArg> {
    prop_oneof![
        12 => Just(TimeArg::Current),
        1 => (-3i8..=3).prop_map(TimeArg::Ulps),
        1 => prop_oneof![Just(1e-3), Just(-1e-3), Just(0.5), Just(-2.0), Just(1e6)].prop_map(TimeArg::Offset),
        1 => special_reals().prop_map(TimeArg::Lit),
    ]
}

fn start_time() -> impl Strategy<Value = f64> {
    prop_oneof![
        8 => Just(0.0),
        1 => Just(1.5),
        1 => Just(-10.0),
        1 => Just(1e9),
        1 => prop_oneof![Just(1e15), Just(1e300), Just(-1e300), Just(f64::NAN), Just(f64::INFINITY), Just(f64::NEG_INFINITY), Just(5e-324)],
    ]
}

fn text() -> impl Strategy<Value = String> {
    prop_oneof![
        Just("x".to_string()),
        Just(String::new()),
        Just("100% %s %n %d".to_string()),
        Just("äöü ✓".to_string()),
        "[a-z]{0,40}"
    ]
}

fn category() -> impl Strategy<Value = Option<String>> {
    prop_oneof![
        4 => prop_oneof![Just("logEvents"), Just("logStatusWarning"), Just("logStatusDiscard"), Just("logStatusError"), Just("logStatusFatal"), Just("logAll")]
            .prop_map(|s| Some(s.to_string())),
        1 => Just(Some("logNoSuchThing".to_string())),
        1 => Just(None),
    ]
}

const SIMPLE: [Function; 9] = [
    Function::FreeInstance,
    Function::EnterInitializationMode,
    Function::ExitInitializationMode,
    Function::Terminate,
    Function::Reset,
    Function::CancelStep,
    Function::GetDirectionalDerivative,
    Function::SetRealInputDerivatives,
    Function::GetRealOutputDerivatives,
];

const STATUS: [Function; 5] = [
    Function::GetStatus,
    Function::GetRealStatus,
    Function::GetIntegerStatus,
    Function::GetBooleanStatus,
    Function::GetStringStatus,
];

/// One random call.
pub fn op() -> impl Strategy<Value = Op> {
    let value_type = prop_oneof![4 => Just(ValueType::Real), 1 => Just(ValueType::Integer), 1 => Just(ValueType::Boolean), 1 => Just(ValueType::String)];
    let lifecycle = prop_oneof![
        3 => (slot(), prop_oneof![Just(true), Just(false)]).prop_map(|(s, t)| Op::Setup { slot: s, tol_defined: t, tol: 1e-6, start: 0.0, stop: None }),
        1 => (slot(), any::<bool>(), special_reals(), start_time(), prop::option::of(prop_oneof![Just(0.5), Just(2.0), Just(-1.0), Just(f64::NAN), Just(f64::INFINITY), Just(0.0)]))
            .prop_map(|(s, t, tol, start, stop)| Op::Setup { slot: s, tol_defined: t, tol, start, stop: stop.map(|d| if d.is_finite() && start.is_finite() { start + d } else { d }) }),
        3 => slot().prop_map(|s| Op::Simple { target: Target::Slot(s), f: Function::EnterInitializationMode }),
        3 => slot().prop_map(|s| Op::Simple { target: Target::Slot(s), f: Function::ExitInitializationMode }),
    ];
    prop_oneof![
        2 => (slot(), prop::option::of(text()), prop_oneof![8 => Just(fmi2CoSimulation), 1 => Just(fmi2ModelExchange), 1 => Just(7), 1 => Just(-1)],
              prop_oneof![8 => Just(GuidArg::Right), 1 => Just(GuidArg::Wrong), 1 => Just(GuidArg::Null)],
              prop_oneof![8 => Just(Callbacks::Logger), 1 => Just(Callbacks::NoLogger), 1 => Just(Callbacks::Null)], any::<bool>())
            .prop_map(|(slot, name, fmu_type, guid, callbacks, logging_on)| Op::Instantiate {
                slot, name, fmu_type, guid, callbacks, logging_on }),
        10 => lifecycle,
        3 => (prop_oneof![8 => slot().prop_map(Target::Slot), 1 => Just(Target::Null)], prop::sample::select(&SIMPLE[..]))
            .prop_map(|(target, f)| Op::Simple { target, f }),
        1 => (slot(), any::<bool>(), prop::option::of(prop::collection::vec(category(), 0..3)), 0usize..3)
            .prop_map(|(slot, on, categories, n)| Op::SetDebugLogging { slot, on, categories, n }),
        6 => (slot(), value_type, vrs(), prop::bool::weighted(0.05), prop::bool::weighted(0.05))
            .prop_map(|(slot, ty, vrs, null_vrs, null_out)| Op::Get { slot, ty, vrs, null_vrs, null_out }),
        8 => (slot(), vrs(), prop::collection::vec(real_arg(), 4), prop::bool::weighted(0.05), prop::bool::weighted(0.05))
            .prop_map(|(slot, vrs, values, null_vrs, null_values)| Op::SetReal { slot, vrs, values, null_vrs, null_values }),
        2 => (slot(), vrs(), prop::collection::vec(prop_oneof![any::<i32>(), -2i32..12], 4), prop::bool::weighted(0.05))
            .prop_map(|(slot, vrs, values, null_values)| Op::SetInteger { slot, vrs, values, null_values }),
        3 => (slot(), vrs(), prop::collection::vec(prop_oneof![Just(0), Just(1), Just(2), Just(-1)], 4), prop::bool::weighted(0.05))
            .prop_map(|(slot, vrs, values, null_values)| Op::SetBoolean { slot, vrs, values, null_values }),
        1 => (slot(), vrs(), prop::collection::vec(prop::option::weighted(0.8, text()), 4))
            .prop_map(|(slot, vrs, values)| Op::SetString { slot, vrs, values }),
        3 => (slot(), state_ref(), prop::bool::weighted(0.05)).prop_map(|(slot, target, null_pointer)| Op::GetState { slot, target, null_pointer }),
        3 => (slot(), state_ref()).prop_map(|(slot, which)| Op::SetState { slot, which }),
        1 => (slot(), state_ref(), prop::bool::weighted(0.1)).prop_map(|(slot, which, null_pointer)| Op::FreeState { slot, which, null_pointer }),
        1 => (slot(), state_ref(), prop::bool::weighted(0.1)).prop_map(|(slot, which, null_size)| Op::StateSize { slot, which, null_size }),
        2 => (slot(), state_ref(), prop_oneof![4 => Just(0i64), 1 => Just(-1i64), 1 => Just(1i64), 1 => Just(-1000i64)], prop::bool::weighted(0.1))
            .prop_map(|(slot, which, size_delta, null_buffer)| Op::Serialize { slot, which, size_delta, null_buffer }),
        3 => (slot(), buf_arg(), prop::bool::weighted(0.05)).prop_map(|(slot, buffer, null_state)| Op::Deserialize { slot, buffer, null_state }),
        30 => (slot(), time_arg(), step_size(), any::<bool>()).prop_map(|(slot, t, h, no_set_prior)| Op::DoStep { slot, t, h, no_set_prior }),
        2 => (slot(), prop::sample::select(&STATUS[..]), -1 as c_int..5, prop::bool::weighted(0.1))
            .prop_map(|(slot, f, kind, null_value)| Op::Status { slot, f, kind, null_value }),
        1 => Just(Op::PlatformAndVersion),
    ]
}

fn valid_instantiate(slot: u8) -> Op {
    Op::Instantiate {
        slot,
        name: Some("i".into()),
        fmu_type: fmi2CoSimulation,
        guid: GuidArg::Right,
        callbacks: Callbacks::Logger,
        logging_on: true,
    }
}

/// A random sequence of up to `max_len` calls. Most start from one or two live
/// instances, some already initialized, so the random part reaches every state.
pub fn sequence(max_len: usize) -> impl Strategy<Value = Vec<Op>> {
    (0u8..6, prop::collection::vec(op(), 1..max_len)).prop_map(|(prelude, ops)| {
        let mut all = Vec::with_capacity(ops.len() + 5);
        if prelude > 0 {
            all.push(valid_instantiate(0));
        }
        if prelude % 2 == 0 {
            all.push(valid_instantiate(1));
        }
        if prelude >= 3 {
            all.push(Op::Setup { slot: 0, tol_defined: false, tol: 0.0, start: 0.0, stop: None });
            all.push(Op::Simple { target: Target::Slot(0), f: Function::EnterInitializationMode });
            all.push(Op::Simple { target: Target::Slot(0), f: Function::ExitInitializationMode });
        }
        all.extend(ops);
        all
    })
}

// ---------------------------------------------------------------------------------------
// Checker

/// What the standard and the variable table predict for the instance.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Pred {
    state: State,
    time: f64,
    start: f64,
    stop: Option<f64>,
}

impl Pred {
    fn fresh() -> Self {
        Pred { state: State::Instantiated, time: 0.0, start: 0.0, stop: None }
    }
}

struct Slot {
    c: fmi2Component,
    name: String,
    /// The instance has a logger, so every refusal must be logged.
    logs: bool,
    pred: Pred,
    states: Vec<(fmi2FMUstate, Pred)>,
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Expect {
    Ok,
    /// fmi2Error with a log line naming the function (and containing the needle).
    Error(&'static str),
    Discard,
    /// fmi2OK, or fmi2Error with a log line (a model-level refusal).
    OkOrRefused,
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

struct Run<'a> {
    h: &'a Harness,
    slots: [Option<Slot>; SLOTS],
    stale_states: Vec<fmi2FMUstate>,
    buffers: Vec<(Vec<u8>, Pred)>,
    names: usize,
    stats: Stats,
    panics_at_start: usize,
    bogus: Box<u64>,
    last_log: Vec<super::LogRecord>,
    allow_model_failures: bool,
    history: Vec<String>,
}

fn variable_ok_real(v: &Variable, x: f64) -> bool {
    x.is_finite() && !v.min.is_some_and(|m| x < m) && !v.max.is_some_and(|m| x > m)
}

fn time_tolerance(t: f64) -> f64 {
    1e-9 * t.abs().max(1.0)
}

impl<'a> Run<'a> {
    fn new(h: &'a Harness, allow_model_failures: bool) -> Self {
        h.host.take();
        Run {
            h,
            slots: [None, None],
            stale_states: Vec::new(),
            buffers: Vec::new(),
            names: 0,
            stats: Stats::default(),
            panics_at_start: panic_count(),
            bogus: Box::new(0x5eed),
            last_log: Vec::new(),
            allow_model_failures,
            history: Vec::new(),
        }
    }

    fn vars_of(&self, ty: ValueType, settable: bool) -> Vec<&'static Variable> {
        self.h
            .info()
            .variables
            .iter()
            .filter(|v| v.value_type == ty)
            .filter(|v| {
                !settable
                    || matches!(
                        v.causality,
                        model_description::Causality::Parameter | model_description::Causality::Input
                    )
            })
            .collect()
    }

    fn resolve_vr(&self, ty: ValueType, a: &VrArg) -> u32 {
        let n = self.h.info().variables.len() as u32;
        let pick =
            |list: Vec<&Variable>, i: usize| if list.is_empty() { n + 7 } else { list[i % list.len()].value_reference };
        match a {
            VrArg::OfType(i) => pick(self.vars_of(ty, false), *i),
            VrArg::Settable(i) => pick(self.vars_of(ty, true), *i),
            VrArg::Any(i) => *i % n.max(1),
            VrArg::Unknown(u) => (*u).max(n),
        }
    }

    fn resolve_real(v: Option<&Variable>, a: &RealArg) -> f64 {
        let start = match v.and_then(|v| v.start.clone()) {
            Some(Value::Real(x)) => x,
            _ => 1.0,
        };
        let min = v.and_then(|v| v.min);
        let max = v.and_then(|v| v.max);
        let nudge = |x: f64, dir: f64| x + dir * (x.abs() * 1e-6).max(1e-9);
        match a {
            RealArg::Start => start,
            RealArg::Scaled(f) => start * f,
            RealArg::Min => min.unwrap_or(-1e12),
            RealArg::Max => max.unwrap_or(1e12),
            RealArg::BelowMin => min.map_or(-1e30, |m| nudge(m, -1.0)),
            RealArg::AboveMax => max.map_or(1e30, |m| nudge(m, 1.0)),
            RealArg::Lit(x) => *x,
            RealArg::Bits(b) => f64::from_bits(*b),
        }
    }

    fn fail<T>(&self, message: String) -> Result<T, TestCaseError> {
        Err(TestCaseError::fail(message))
    }

    /// Times one FFI call and checks that no panic happened during it.
    fn call<T>(&mut self, what: &str, f: impl FnOnce() -> T) -> Result<T, TestCaseError> {
        let before = panic_count();
        let t0 = Instant::now();
        *IN_PROGRESS.lock().unwrap_or_else(|p| p.into_inner()) = Some((t0, what.to_string(), self.history.clone()));
        let out = f();
        let elapsed = t0.elapsed();
        *IN_PROGRESS.lock().unwrap_or_else(|p| p.into_inner()) = None;
        self.stats.calls += 1;
        if panic_count() != before {
            return self.fail(format!("{what}: a panic happened inside the call: {:?}", panics_since(before)));
        }
        if elapsed > CALL_TIME_LIMIT {
            return self.fail(format!("{what}: the call took {elapsed:?} (limit {CALL_TIME_LIMIT:?})"));
        }
        Ok(out)
    }

    /// Checks a status against the expectation and the log; returns the status.
    fn verify(
        &mut self,
        slot: Option<usize>,
        f: Function,
        expect: Expect,
        status: fmi2Status,
        what: &str,
    ) -> Result<fmi2Status, TestCaseError> {
        let records = self.h.host.take();
        self.last_log = records.clone();
        for r in &records {
            if r.format != "%s" {
                return self.fail(format!("{what}: log line sent with format {:?}: {r:?}", r.format));
            }
            if r.message.contains("internal error (panic") {
                return self.fail(format!("{what}: the layer caught a panic: {r:?}"));
            }
        }
        let (name, logs) = match slot.and_then(|i| self.slots[i].as_ref()) {
            Some(s) => (s.name.clone(), s.logs),
            None => (String::new(), false),
        };
        let mine: Vec<_> = records.iter().filter(|r| r.instance == name).collect();
        let error_line = |needle: &str| {
            mine.iter().any(|r| r.is_error() && r.message.starts_with(f.name()) && r.message.contains(needle))
        };
        match expect {
            Expect::Ok => {
                if status != fmi2Status::fmi2OK {
                    return self.fail(format!("{what}: expected fmi2OK, got {status:?}; log {records:?}"));
                }
                if let Some(r) = mine.iter().find(|r| r.is_error()) {
                    return self.fail(format!("{what}: fmi2OK but an error was logged: {r:?}"));
                }
                self.stats.ok += 1;
            }
            Expect::Error(needle) => {
                if status != fmi2Status::fmi2Error {
                    return self.fail(format!("{what}: expected fmi2Error, got {status:?}; log {records:?}"));
                }
                if logs && !error_line(needle) {
                    return self.fail(format!(
                        "{what}: fmi2Error without a log line naming {} {needle:?}: {records:?}",
                        f.name()
                    ));
                }
                if needle.contains("illegal") {
                    self.stats.illegal_sequence += 1;
                } else {
                    self.stats.refused += 1;
                }
            }
            Expect::Discard => {
                if status != fmi2Status::fmi2Discard {
                    return self.fail(format!("{what}: expected fmi2Discard, got {status:?}; log {records:?}"));
                }
                self.stats.discard += 1;
            }
            Expect::OkOrRefused => match status {
                fmi2Status::fmi2OK => self.stats.ok += 1,
                fmi2Status::fmi2Error => {
                    if logs && !error_line("") {
                        return self
                            .fail(format!("{what}: fmi2Error without a log line naming {}: {records:?}", f.name()));
                    }
                    self.stats.model_refusals += 1;
                }
                other => {
                    return self.fail(format!("{what}: expected fmi2OK or fmi2Error, got {other:?}; log {records:?}"))
                }
            },
        }
        Ok(status)
    }

    fn check_state(&self, i: usize, what: &str) -> Result<(), TestCaseError> {
        if let Some(s) = &self.slots[i] {
            let actual = unsafe { (self.h.x.state_of)(s.c) };
            if actual != Some(s.pred.state) {
                return self.fail(format!("{what}: instance state {actual:?}, the standard says {:?}", s.pred.state));
            }
        }
        Ok(())
    }

    /// The expectation for a call on a live instance in its current state: illegal, or None.
    fn legality(&self, i: usize, f: Function) -> Option<Expect> {
        let s = self.slots[i].as_ref().unwrap();
        (!standard_allows(f, s.pred.state)).then_some(Expect::Error("illegal call sequence"))
    }

    fn resolve_state(&self, i: usize, r: &StateRef) -> fmi2FMUstate {
        let own = &self.slots[i].as_ref().unwrap().states;
        match r {
            StateRef::Own(k) if !own.is_empty() => own[k % own.len()].0,
            StateRef::Own(_) | StateRef::Null => ptr::null_mut(),
            StateRef::Foreign(k) => match self.slots[1 - i].as_ref() {
                Some(o) if !o.states.is_empty() => o.states[k % o.states.len()].0,
                _ => ptr::null_mut(),
            },
            StateRef::Stale(k) if !self.stale_states.is_empty() => self.stale_states[k % self.stale_states.len()],
            StateRef::Stale(_) => ptr::null_mut(),
            StateRef::Bogus => &*self.bogus as *const u64 as fmi2FMUstate,
        }
    }

    fn owned(&self, i: usize, p: fmi2FMUstate) -> Option<usize> {
        if p.is_null() {
            return None;
        }
        self.slots[i].as_ref().unwrap().states.iter().position(|(q, _)| *q == p)
    }

    fn settable(&self, pred: &Pred, v: &Variable) -> bool {
        match pred.state {
            State::Instantiated | State::InitializationMode => v.settable_before_step_mode(),
            _ => v.settable_in_step_mode(),
        }
    }

    fn apply(&mut self, op: &Op) -> Result<(), TestCaseError> {
        let what = format!("{op:?}");
        let x = self.h.x;
        match op {
            Op::PlatformAndVersion => {
                let (p, v) = self.call(&what, || unsafe { ((x.get_types_platform)(), (x.get_version)()) })?;
                let p = unsafe { CStr::from_ptr(p) }.to_str().unwrap_or("?");
                let v = unsafe { CStr::from_ptr(v) }.to_str().unwrap_or("?");
                if p != "default" || v != "2.0" {
                    return self.fail(format!("platform {p:?}, version {v:?}"));
                }
            }
            Op::Instantiate { slot, name, fmu_type, guid, callbacks, logging_on } => {
                let i = *slot as usize;
                if self.slots[i].is_some() {
                    return Ok(());
                }
                self.names += 1;
                let unique =
                    name.as_ref()
                        .map(|n| if n.is_empty() { String::new() } else { format!("s{i}.{}.{n}", self.names) });
                let name_c = unique.as_ref().map(|n| CString::new(n.as_str()).unwrap());
                let guid_c = match guid {
                    GuidArg::Right => Some(CString::new(self.h.guid()).unwrap()),
                    GuidArg::Wrong => Some(CString::new("{00000000-0000-0000-0000-000000000000}").unwrap()),
                    GuidArg::Null => None,
                };
                let functions = match callbacks {
                    Callbacks::Logger => self.h.host.functions(),
                    Callbacks::NoLogger => self.h.host.functions_without_logger(),
                    Callbacks::Null => ptr::null(),
                };
                let valid = unique.as_ref().is_some_and(|n| !n.is_empty())
                    && *fmu_type == fmi2CoSimulation
                    && matches!(guid, GuidArg::Right)
                    && !functions.is_null();
                let c = self.call(&what, || unsafe {
                    (x.instantiate)(
                        name_c.as_ref().map_or(ptr::null(), |n| n.as_ptr()),
                        *fmu_type,
                        guid_c.as_ref().map_or(ptr::null(), |g| g.as_ptr()),
                        ptr::null(),
                        functions,
                        fmi2False,
                        *logging_on as fmi2Boolean,
                    )
                })?;
                let records = self.h.host.take();
                if valid == c.is_null() {
                    return self.fail(format!(
                        "{what}: fmi2Instantiate returned {c:?}, expected {}: {records:?}",
                        if valid { "an instance" } else { "NULL" }
                    ));
                }
                if c.is_null() {
                    if matches!(callbacks, Callbacks::Logger)
                        && !records.iter().any(|r| r.is_error() && r.message.starts_with("fmi2Instantiate"))
                    {
                        return self.fail(format!("{what}: refused without a log line: {records:?}"));
                    }
                    self.stats.refused += 1;
                } else {
                    self.stats.ok += 1;
                    self.slots[i] = Some(Slot {
                        c,
                        name: unique.unwrap(),
                        logs: matches!(callbacks, Callbacks::Logger),
                        pred: Pred::fresh(),
                        states: Vec::new(),
                    });
                }
            }
            Op::Simple { target, f } => {
                let i = match target {
                    Target::Slot(s) => *s as usize,
                    Target::Null => {
                        let c = ptr::null_mut();
                        let status = self.call(&what, || unsafe { self.h.call_well_formed(c, *f) })?;
                        let records = self.h.host.take();
                        self.stats.null_component += 1;
                        if *f != Function::FreeInstance && status != fmi2Status::fmi2Error {
                            return self.fail(format!("{what}: a NULL component must give fmi2Error, got {status:?}"));
                        }
                        if !records.is_empty() {
                            return self.fail(format!("{what}: a NULL component has no logger, yet {records:?}"));
                        }
                        return Ok(());
                    }
                };
                if self.slots[i].is_none() {
                    return Ok(());
                }
                let c = self.slots[i].as_ref().unwrap().c;
                let expect = self.legality(i, *f).unwrap_or(match f {
                    Function::FreeInstance
                    | Function::EnterInitializationMode
                    | Function::Terminate
                    | Function::Reset => Expect::Ok,
                    Function::ExitInitializationMode => Expect::OkOrRefused,
                    _ => Expect::Error(""),
                });
                if *f == Function::FreeInstance {
                    self.call(&what, || unsafe { (x.free_instance)(c) })?;
                    let records = self.h.host.take();
                    if expect != Expect::Ok {
                        // Not reachable synchronously (FreeInstance is allowed in every state we enter).
                        return self.fail(format!("{what}: FreeInstance in an illegal state: {records:?}"));
                    }
                    let slot = self.slots[i].take().unwrap();
                    self.stale_states.extend(slot.states.iter().map(|(p, _)| *p));
                    return Ok(());
                }
                let status = self.call(&what, || unsafe { self.h.call_well_formed(c, *f) })?;
                let status = self.verify(Some(i), *f, expect, status, &what)?;
                if status == fmi2Status::fmi2OK {
                    let s = self.slots[i].as_mut().unwrap();
                    match f {
                        Function::EnterInitializationMode => s.pred.state = State::InitializationMode,
                        Function::ExitInitializationMode => {
                            s.pred.state = State::StepComplete;
                            s.pred.time = s.pred.start;
                        }
                        Function::Terminate => s.pred.state = State::Terminated,
                        Function::Reset => s.pred = Pred::fresh(),
                        _ => {}
                    }
                }
                self.check_state(i, &what)?;
            }
            Op::SetDebugLogging { slot, on, categories, n } => {
                let i = *slot as usize;
                let Some(s) = &self.slots[i] else { return Ok(()) };
                let c = s.c;
                let owned: Vec<Option<CString>> = categories
                    .iter()
                    .flatten()
                    .map(|c| c.as_ref().map(|c| CString::new(c.as_str()).unwrap()))
                    .collect();
                let ptrs: Vec<fmi2String> =
                    owned.iter().map(|c| c.as_ref().map_or(ptr::null(), |c| c.as_ptr())).collect();
                let (p, count) = match categories {
                    Some(_) => (ptrs.as_ptr(), ptrs.len()),
                    None => (ptr::null(), *n),
                };
                let known = |c: &Option<String>| {
                    c.as_ref().is_some_and(|c| model_description::LOG_CATEGORIES.iter().any(|(n, _)| n == c))
                };
                let expect = self.legality(i, Function::SetDebugLogging).unwrap_or(match categories {
                    None if count > 0 => Expect::Error("NULL"),
                    Some(list) if !list.iter().all(known) => Expect::Error(""),
                    _ => Expect::Ok,
                });
                let status = self.call(&what, || unsafe { (x.set_debug_logging)(c, *on as fmi2Boolean, count, p) })?;
                self.verify(Some(i), Function::SetDebugLogging, expect, status, &what)?;
                self.check_state(i, &what)?;
            }
            Op::Setup { slot, tol_defined, tol, start, stop } => {
                let i = *slot as usize;
                let Some(s) = &self.slots[i] else { return Ok(()) };
                let c = s.c;
                let expect = self.legality(i, Function::SetupExperiment).unwrap_or({
                    if !start.is_finite() || stop.is_some_and(|t| t.is_nan() || t < *start) {
                        Expect::Error("")
                    } else {
                        Expect::Ok
                    }
                });
                let status = self.call(&what, || unsafe {
                    (x.setup_experiment)(
                        c,
                        *tol_defined as fmi2Boolean,
                        *tol,
                        *start,
                        stop.is_some() as fmi2Boolean,
                        stop.unwrap_or(f64::NAN),
                    )
                })?;
                if self.verify(Some(i), Function::SetupExperiment, expect, status, &what)? == fmi2Status::fmi2OK {
                    let s = self.slots[i].as_mut().unwrap();
                    s.pred.start = *start;
                    s.pred.time = *start;
                    s.pred.stop = *stop;
                }
                self.check_state(i, &what)?;
            }
            Op::Get { slot, ty, vrs, null_vrs, null_out } => {
                let i = *slot as usize;
                let Some(s) = &self.slots[i] else { return Ok(()) };
                let c = s.c;
                let refs: Vec<u32> = vrs.iter().map(|a| self.resolve_vr(*ty, a)).collect();
                let n = refs.len();
                let f = match ty {
                    ValueType::Real => Function::GetReal,
                    ValueType::Integer => Function::GetInteger,
                    ValueType::Boolean => Function::GetBoolean,
                    ValueType::String => Function::GetString,
                };
                let table_ok = refs.iter().all(|vr| self.h.info().variable(*vr).is_some_and(|v| v.value_type == *ty));
                let computed = refs.iter().any(|vr| {
                    self.h.info().variable(*vr).is_some_and(|v| {
                        matches!(
                            v.causality,
                            model_description::Causality::Output
                                | model_description::Causality::CalculatedParameter
                                | model_description::Causality::Local
                        )
                    })
                });
                let init_mode = s.pred.state == State::InitializationMode && computed;
                let expect = self.legality(i, f).unwrap_or(if n > 0 && (*null_vrs || *null_out) {
                    Expect::Error("NULL")
                } else if !table_ok {
                    Expect::Error("")
                } else if init_mode {
                    Expect::OkOrRefused
                } else {
                    Expect::Ok
                });
                let vp = if *null_vrs { ptr::null() } else { refs.as_ptr() };
                let mut reals = vec![0.0f64; n];
                let mut ints = vec![0 as fmi2Integer; n];
                let mut strings: Vec<fmi2String> = vec![ptr::null(); n];
                let status = self.call(&what, || unsafe {
                    match ty {
                        ValueType::Real => {
                            (x.get_real)(c, vp, n, if *null_out { ptr::null_mut() } else { reals.as_mut_ptr() })
                        }
                        ValueType::Integer => {
                            (x.get_integer)(c, vp, n, if *null_out { ptr::null_mut() } else { ints.as_mut_ptr() })
                        }
                        ValueType::Boolean => {
                            (x.get_boolean)(c, vp, n, if *null_out { ptr::null_mut() } else { ints.as_mut_ptr() })
                        }
                        ValueType::String => {
                            (x.get_string)(c, vp, n, if *null_out { ptr::null_mut() } else { strings.as_mut_ptr() })
                        }
                    }
                })?;
                if self.verify(Some(i), f, expect, status, &what)? == fmi2Status::fmi2OK {
                    if let Some((k, v)) = reals.iter().enumerate().find(|(_, v)| !v.is_finite()) {
                        return self.fail(format!(
                            "{what}: fmi2GetReal returned {v} for {}",
                            self.h.info().variables[refs[k] as usize].name
                        ));
                    }
                    if *ty == ValueType::Boolean && ints.iter().any(|b| *b != fmi2True && *b != fmi2False) {
                        return self.fail(format!("{what}: fmi2GetBoolean returned {ints:?}"));
                    }
                    if *ty == ValueType::String && strings.iter().any(|p| p.is_null()) {
                        return self.fail(format!("{what}: fmi2GetString returned NULL"));
                    }
                }
                self.check_state(i, &what)?;
            }
            Op::SetReal { slot, vrs, values, null_vrs, null_values } => {
                let i = *slot as usize;
                let Some(s) = &self.slots[i] else { return Ok(()) };
                let (c, pred) = (s.c, s.pred);
                let refs: Vec<u32> = vrs.iter().map(|a| self.resolve_vr(ValueType::Real, a)).collect();
                let n = refs.len();
                let vals: Vec<f64> = refs
                    .iter()
                    .enumerate()
                    .map(|(k, vr)| Self::resolve_real(self.h.info().variable(*vr), &values[k % values.len()]))
                    .collect();
                let accepted = refs.iter().zip(&vals).all(|(vr, x)| {
                    self.h.info().variable(*vr).is_some_and(|v| {
                        v.value_type == ValueType::Real && self.settable(&pred, v) && variable_ok_real(v, *x)
                    })
                });
                let expect = self.legality(i, Function::SetReal).unwrap_or(if n > 0 && (*null_vrs || *null_values) {
                    Expect::Error("NULL")
                } else if accepted {
                    Expect::Ok
                } else {
                    Expect::Error("")
                });
                let status = self.call(&what, || unsafe {
                    (x.set_real)(
                        c,
                        if *null_vrs { ptr::null() } else { refs.as_ptr() },
                        n,
                        if *null_values { ptr::null() } else { vals.as_ptr() },
                    )
                })?;
                self.verify(Some(i), Function::SetReal, expect, status, &format!("{what} -> {refs:?} = {vals:?}"))?;
                self.check_state(i, &what)?;
            }
            Op::SetInteger { slot, vrs, values, null_values } | Op::SetBoolean { slot, vrs, values, null_values } => {
                let boolean = matches!(op, Op::SetBoolean { .. });
                let (ty, f) = if boolean {
                    (ValueType::Boolean, Function::SetBoolean)
                } else {
                    (ValueType::Integer, Function::SetInteger)
                };
                let i = *slot as usize;
                let Some(s) = &self.slots[i] else { return Ok(()) };
                let (c, pred) = (s.c, s.pred);
                let refs: Vec<u32> = vrs.iter().map(|a| self.resolve_vr(ty, a)).collect();
                let n = refs.len();
                let vals: Vec<i32> = (0..n).map(|k| values[k % values.len()]).collect();
                let accepted = refs.iter().zip(&vals).all(|(vr, x)| {
                    self.h.info().variable(*vr).is_some_and(|v| {
                        v.value_type == ty && self.settable(&pred, v) && (boolean || variable_ok_real(v, *x as f64))
                    })
                });
                let expect = self.legality(i, f).unwrap_or(if n > 0 && *null_values {
                    Expect::Error("NULL")
                } else if accepted {
                    Expect::Ok
                } else {
                    Expect::Error("")
                });
                let vp = if *null_values { ptr::null() } else { vals.as_ptr() };
                let status = self.call(&what, || unsafe {
                    if boolean {
                        (x.set_boolean)(c, refs.as_ptr(), n, vp)
                    } else {
                        (x.set_integer)(c, refs.as_ptr(), n, vp)
                    }
                })?;
                self.verify(Some(i), f, expect, status, &format!("{what} -> {refs:?} = {vals:?}"))?;
                self.check_state(i, &what)?;
            }
            Op::SetString { slot, vrs, values } => {
                let i = *slot as usize;
                let Some(s) = &self.slots[i] else { return Ok(()) };
                let (c, pred) = (s.c, s.pred);
                let refs: Vec<u32> = vrs.iter().map(|a| self.resolve_vr(ValueType::String, a)).collect();
                let n = refs.len();
                let owned: Vec<Option<CString>> = (0..n)
                    .map(|k| values[k % values.len()].as_ref().map(|t| CString::new(t.as_str()).unwrap()))
                    .collect();
                let ptrs: Vec<fmi2String> =
                    owned.iter().map(|o| o.as_ref().map_or(ptr::null(), |c| c.as_ptr())).collect();
                let accepted = owned.iter().all(|o| o.is_some())
                    && refs.iter().all(|vr| {
                        self.h
                            .info()
                            .variable(*vr)
                            .is_some_and(|v| v.value_type == ValueType::String && self.settable(&pred, v))
                    });
                let expect = self.legality(i, Function::SetString).unwrap_or(if accepted {
                    Expect::Ok
                } else {
                    Expect::Error("")
                });
                let status = self.call(&what, || unsafe { (x.set_string)(c, refs.as_ptr(), n, ptrs.as_ptr()) })?;
                self.verify(Some(i), Function::SetString, expect, status, &what)?;
                self.check_state(i, &what)?;
            }
            Op::GetState { slot, target, null_pointer } => {
                let i = *slot as usize;
                let Some(s) = &self.slots[i] else { return Ok(()) };
                let (c, pred) = (s.c, s.pred);
                let mut p = self.resolve_state(i, target);
                let in_place = self.owned(i, p);
                let expect = self.legality(i, Function::GetFMUstate).unwrap_or(if *null_pointer {
                    Expect::Error("NULL")
                } else {
                    Expect::Ok
                });
                let status = self.call(&what, || unsafe {
                    (x.get_fmu_state)(c, if *null_pointer { ptr::null_mut() } else { &mut p })
                })?;
                if self.verify(Some(i), Function::GetFMUstate, expect, status, &what)? == fmi2Status::fmi2OK {
                    let s = self.slots[i].as_mut().unwrap();
                    match in_place {
                        Some(k) => {
                            if s.states[k].0 != p {
                                return self.fail(format!("{what}: an existing state was not updated in place"));
                            }
                            s.states[k].1 = pred;
                        }
                        None => {
                            if p.is_null() {
                                return self.fail(format!("{what}: fmi2OK but no state"));
                            }
                            s.states.push((p, pred));
                            self.stale_states.retain(|q| *q != p);
                        }
                    }
                }
                self.check_state(i, &what)?;
            }
            Op::SetState { slot, which } => {
                let i = *slot as usize;
                let Some(s) = &self.slots[i] else { return Ok(()) };
                let c = s.c;
                let p = self.resolve_state(i, which);
                let own = self.owned(i, p);
                let expect = self.legality(i, Function::SetFMUstate).unwrap_or(if own.is_some() {
                    Expect::Ok
                } else {
                    Expect::Error("")
                });
                let status = self.call(&what, || unsafe { (x.set_fmu_state)(c, p) })?;
                if self.verify(Some(i), Function::SetFMUstate, expect, status, &what)? == fmi2Status::fmi2OK {
                    let s = self.slots[i].as_mut().unwrap();
                    s.pred = s.states[own.unwrap()].1;
                }
                self.check_state(i, &what)?;
            }
            Op::FreeState { slot, which, null_pointer } => {
                let i = *slot as usize;
                let Some(s) = &self.slots[i] else { return Ok(()) };
                let c = s.c;
                let mut p = self.resolve_state(i, which);
                let own = self.owned(i, p);
                let expect = self.legality(i, Function::FreeFMUstate).unwrap_or(
                    if *null_pointer || p.is_null() || own.is_some() { Expect::Ok } else { Expect::Error("") },
                );
                let freed = p;
                let status = self.call(&what, || unsafe {
                    (x.free_fmu_state)(c, if *null_pointer { ptr::null_mut() } else { &mut p })
                })?;
                if self.verify(Some(i), Function::FreeFMUstate, expect, status, &what)? == fmi2Status::fmi2OK
                    && !*null_pointer
                {
                    if let Some(k) = own {
                        if !p.is_null() {
                            return self.fail(format!("{what}: fmi2FreeFMUstate must set the state to NULL"));
                        }
                        self.slots[i].as_mut().unwrap().states.remove(k);
                        self.stale_states.push(freed);
                    }
                }
                self.check_state(i, &what)?;
            }
            Op::StateSize { slot, which, null_size } => {
                let i = *slot as usize;
                let Some(s) = &self.slots[i] else { return Ok(()) };
                let c = s.c;
                let p = self.resolve_state(i, which);
                let own = self.owned(i, p);
                let expect = self
                    .legality(i, Function::SerializedFMUstateSize)
                    .unwrap_or(if !*null_size && own.is_some() { Expect::Ok } else { Expect::Error("") });
                let mut size = 0usize;
                let status = self.call(&what, || unsafe {
                    (x.serialized_fmu_state_size)(c, p, if *null_size { ptr::null_mut() } else { &mut size })
                })?;
                if self.verify(Some(i), Function::SerializedFMUstateSize, expect, status, &what)? == fmi2Status::fmi2OK
                    && size == 0
                {
                    return self.fail(format!("{what}: serialized size 0"));
                }
                self.check_state(i, &what)?;
            }
            Op::Serialize { slot, which, size_delta, null_buffer } => {
                let i = *slot as usize;
                let Some(s) = &self.slots[i] else { return Ok(()) };
                let c = s.c;
                let p = self.resolve_state(i, which);
                let own = self.owned(i, p);
                let mut needed = 0usize;
                if own.is_some() && self.legality(i, Function::SerializedFMUstateSize).is_none() {
                    let status = self.call(&what, || unsafe { (x.serialized_fmu_state_size)(c, p, &mut needed) })?;
                    self.verify(Some(i), Function::SerializedFMUstateSize, Expect::Ok, status, &what)?;
                }
                let size = (needed as i64 + size_delta).max(0) as usize;
                let mut buffer = vec![0u8; size.max(needed)];
                let expect = self.legality(i, Function::SerializeFMUstate).unwrap_or(
                    if own.is_some() && size >= needed && !*null_buffer { Expect::Ok } else { Expect::Error("") },
                );
                let bp = if *null_buffer { ptr::null_mut() } else { buffer.as_mut_ptr().cast() };
                let status = self.call(&what, || unsafe { (x.serialize_fmu_state)(c, p, bp, size) })?;
                if self.verify(Some(i), Function::SerializeFMUstate, expect, status, &what)? == fmi2Status::fmi2OK {
                    buffer.truncate(needed);
                    let pred = self.slots[i].as_ref().unwrap().states[own.unwrap()].1;
                    if self.buffers.len() < 16 {
                        self.buffers.push((buffer, pred));
                    }
                }
                self.check_state(i, &what)?;
            }
            Op::Deserialize { slot, buffer, null_state } => {
                let i = *slot as usize;
                let Some(s) = &self.slots[i] else { return Ok(()) };
                let c = s.c;
                let pick = |k: &usize| {
                    if self.buffers.is_empty() {
                        None
                    } else {
                        Some(self.buffers[k % self.buffers.len()].clone())
                    }
                };
                let (bytes, valid_pred, null_bytes): (Vec<u8>, Option<Pred>, bool) = match buffer {
                    BufArg::Valid(k) => match pick(k) {
                        Some((b, p)) => (b, Some(p), false),
                        None => return Ok(()),
                    },
                    BufArg::Truncated(k, f) => match pick(k) {
                        Some((b, _)) => (b[..((b.len() as f64 * f) as usize).min(b.len() - 1)].to_vec(), None, false),
                        None => return Ok(()),
                    },
                    BufArg::Flipped(k, f, v) => match pick(k) {
                        Some((mut b, _)) => {
                            let at = ((b.len() as f64 * f) as usize).min(b.len() - 1);
                            b[at] ^= v;
                            (b, None, false)
                        }
                        None => return Ok(()),
                    },
                    BufArg::Extended(k) => match pick(k) {
                        Some((mut b, _)) => {
                            b.push(0);
                            (b, None, false)
                        }
                        None => return Ok(()),
                    },
                    BufArg::ForeignGuid(k) => match pick(k) {
                        Some((b, _)) => (foreign_guid(&b), None, false),
                        None => return Ok(()),
                    },
                    BufArg::Garbage(g) => (g.clone(), None, false),
                    BufArg::Empty => (Vec::new(), None, false),
                    BufArg::Null(n) => (vec![0; *n], None, true),
                };
                let expect = self
                    .legality(i, Function::DeSerializeFMUstate)
                    .unwrap_or(if valid_pred.is_some() && !*null_state { Expect::Ok } else { Expect::Error("") });
                let mut p: fmi2FMUstate = ptr::null_mut();
                let bp = if null_bytes {
                    ptr::null()
                } else if bytes.is_empty() {
                    [0u8; 1].as_ptr().cast()
                } else {
                    bytes.as_ptr().cast()
                };
                let status = self.call(&what, || unsafe {
                    (x.deserialize_fmu_state)(c, bp, bytes.len(), if *null_state { ptr::null_mut() } else { &mut p })
                })?;
                if self.verify(Some(i), Function::DeSerializeFMUstate, expect, status, &what)? == fmi2Status::fmi2OK {
                    if p.is_null() {
                        return self.fail(format!("{what}: fmi2OK but no state"));
                    }
                    self.stale_states.retain(|q| *q != p);
                    self.slots[i].as_mut().unwrap().states.push((p, valid_pred.unwrap()));
                } else if !p.is_null() {
                    return self.fail(format!("{what}: a refused buffer produced a state"));
                }
                self.check_state(i, &what)?;
            }
            Op::DoStep { slot, t, h, no_set_prior } => {
                let i = *slot as usize;
                let Some(s) = &self.slots[i] else { return Ok(()) };
                let (c, pred) = (s.c, s.pred);
                let t = match t {
                    TimeArg::Current => pred.time,
                    TimeArg::Ulps(k) => f64::from_bits(pred.time.to_bits().wrapping_add(*k as i64 as u64)),
                    TimeArg::Offset(d) => pred.time + d,
                    TimeArg::Lit(v) => *v,
                };
                let h = *h;
                let end = t + h;
                let expect = self.legality(i, Function::DoStep).unwrap_or(
                    if !h.is_finite() || h <= 0.0 || !t.is_finite() || (t - pred.time).abs() > time_tolerance(pred.time)
                    {
                        Expect::Error("")
                    } else if pred.stop.is_some_and(|stop| end > stop + time_tolerance(stop)) {
                        Expect::Error("stopTime")
                    } else {
                        Expect::OkOrRefused
                    },
                );
                let status = self.call(&format!("{what} (t = {t}, h = {h})"), || unsafe {
                    (x.do_step)(c, t, h, *no_set_prior as fmi2Boolean)
                })?;
                let status =
                    self.verify(Some(i), Function::DoStep, expect, status, &format!("{what} (t = {t}, h = {h})"))?;
                let actual = unsafe { (x.state_of)(c) };
                if expect == Expect::OkOrRefused {
                    if status == fmi2Status::fmi2OK {
                        self.stats.steps += 1;
                        self.slots[i].as_mut().unwrap().pred.time = end;
                        // Every Real is finite after a successful step.
                        for v in &self.h.info().variables {
                            if v.value_type == ValueType::Real {
                                let mut y = 0.0;
                                let s = unsafe { (x.get_real)(c, &v.value_reference, 1, &mut y) };
                                if s != fmi2Status::fmi2OK || !y.is_finite() {
                                    return self.fail(format!(
                                        "{what} (t = {t}, h = {h}): afterwards {} = {y} ({s:?})",
                                        v.name
                                    ));
                                }
                            }
                        }
                    } else if actual == Some(State::Error) && self.allow_model_failures {
                        self.stats.model_failures += 1;
                        if self.stats.failure_examples.is_empty() {
                            let log: Vec<_> = self.last_log.iter().map(|r| r.message.clone()).collect();
                            self.stats.failure_examples.push(format!("{log:?} after {:?}", self.history));
                        }
                        self.slots[i].as_mut().unwrap().pred.state = State::Error;
                    } else if actual == Some(State::Error) {
                        return self.fail(format!(
                            "{what} (t = {t}, h = {h}): the model failed inside an accepted step (instance now in Error state): {:?}",
                            self.last_log
                        ));
                    }
                }
                self.check_state(i, &what)?;
            }
            Op::Status { slot, f, kind, null_value } => {
                let i = *slot as usize;
                let Some(s) = &self.slots[i] else { return Ok(()) };
                let c = s.c;
                let answers = (*f == Function::GetRealStatus && *kind == fmi2LastSuccessfulTime)
                    || (*f == Function::GetBooleanStatus && *kind == fmi2Terminated);
                let expect = self.legality(i, *f).unwrap_or(if !answers {
                    Expect::Discard
                } else if *null_value {
                    Expect::Error("NULL")
                } else {
                    Expect::Ok
                });
                let mut real = f64::NAN;
                let mut int: c_int = -7;
                let mut string: fmi2String = ptr::null();
                let status = self.call(&what, || unsafe {
                    match f {
                        Function::GetStatus => {
                            (x.get_status)(c, *kind, if *null_value { ptr::null_mut() } else { &mut int })
                        }
                        Function::GetRealStatus => {
                            (x.get_real_status)(c, *kind, if *null_value { ptr::null_mut() } else { &mut real })
                        }
                        Function::GetIntegerStatus => {
                            (x.get_integer_status)(c, *kind, if *null_value { ptr::null_mut() } else { &mut int })
                        }
                        Function::GetBooleanStatus => {
                            (x.get_boolean_status)(c, *kind, if *null_value { ptr::null_mut() } else { &mut int })
                        }
                        _ => (x.get_string_status)(c, *kind, if *null_value { ptr::null_mut() } else { &mut string }),
                    }
                })?;
                if self.verify(Some(i), *f, expect, status, &what)? == fmi2Status::fmi2OK {
                    let pred = self.slots[i].as_ref().unwrap().pred;
                    if *f == Function::GetRealStatus && real.to_bits() != pred.time.to_bits() {
                        return self.fail(format!("{what}: last successful time {real}, expected {}", pred.time));
                    }
                    if *f == Function::GetBooleanStatus && int != fmi2False {
                        return self.fail(format!("{what}: fmi2Terminated = {int}"));
                    }
                }
                self.check_state(i, &what)?;
            }
        }
        Ok(())
    }

    /// Resets every live instance, runs the legal script and compares with `reference`;
    /// frees everything.
    fn finish(&mut self, script: &Script, reference: &Trace) -> Result<(), TestCaseError> {
        for i in 0..SLOTS {
            let Some(s) = self.slots[i].take() else { continue };
            let instance = super::Instance::from_raw(self.h, s.c);
            let before = panic_count();
            let status = instance.reset();
            if status != fmi2Status::fmi2OK {
                return self.fail(format!("slot {i}: fmi2Reset returned {status:?}: {:?}", self.h.host.take()));
            }
            let trace = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| instance.run(script)));
            let trace = match trace {
                Ok(t) => t,
                Err(_) => {
                    return self
                        .fail(format!("slot {i}: the legal run after fmi2Reset failed: {:?}", panics_since(before)))
                }
            };
            self.stats.resets_checked += 1;
            if &trace != reference {
                let k = trace.0.iter().zip(&reference.0).position(|(a, b)| a != b).unwrap_or(0);
                let v = trace.0[k].iter().zip(&reference.0[k]).position(|(a, b)| a != b).unwrap_or(0);
                return self.fail(format!(
                    "slot {i}: after fmi2Reset the legal run differs from a fresh instance's at entry {k}, variable {}",
                    self.h.info().variables[v].name
                ));
            }
            drop(instance);
        }
        self.h.host.take();
        if panic_count() != self.panics_at_start {
            return self.fail(format!("panics during the sequence: {:?}", panics_since(self.panics_at_start)));
        }
        Ok(())
    }
}

impl Drop for Run<'_> {
    fn drop(&mut self) {
        for s in self.slots.iter_mut().filter_map(Option::take) {
            unsafe { (self.h.x.free_instance)(s.c) };
        }
    }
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
    super::install_panic_recorder();
    start_watchdog();
    let reference = h.instantiate("reference").run(script);
    h.host.take();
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
        let mut run = Run::new(h, allow_model_failures);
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
