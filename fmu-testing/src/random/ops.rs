//! The random calls: every argument kind the checker knows how to predict, and the
//! proptest strategies that draw them.

use std::os::raw::c_int;

use model_description::ValueType;
use proptest::prelude::*;

use fmu::ffi::*;
use fmu::Function;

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

/// The calls a sequence starts with, chosen by `prelude` (0..6 as the proptest
/// strategy draws it; any byte is taken modulo 6): none, one or two live instances, some
/// with the first one initialized, so the random part reaches every state.
pub fn prelude(prelude: u8) -> Vec<Op> {
    let prelude = prelude % 6;
    let mut all = Vec::with_capacity(5);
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
    all
}

/// A random sequence of up to `max_len` calls after a [`prelude`].
pub fn sequence(max_len: usize) -> impl Strategy<Value = Vec<Op>> {
    (0u8..6, prop::collection::vec(op(), 1..max_len)).prop_map(|(p, ops)| {
        let mut all = prelude(p);
        all.extend(ops);
        all
    })
}
