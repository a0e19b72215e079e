//! Crafted FMU states: the fuzzer writes the payload (postcard-encoded snapshot) of a
//! serialized state; the envelope (magic, version, GUID, lengths) and the CRC-32 are made
//! valid around it, so every mutation reaches the decoder and the FMU's own checks.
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

use fmu::ffi::fmi2Status;
use fmu::model_description::ValueType;
use fmu::State;
use fmu_testing::hostile::reseal;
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
}

impl StateTarget {
    pub fn new(h: &'static Harness, script: Script<'static>, drive: Drive) -> Self {
        let i = h.initialized("template", 0.0);
        let mut s = i.get_fmu_state();
        let template = i.serialize(s);
        ok(i.free_fmu_state(&mut s));
        let reference = h.instantiate("reference").run(&script);
        h.host.take();
        StateTarget { h, template, script, reference, drive }
    }

    /// Serialized states of this FMU taken along `script` after each of `points` steps,
    /// and in the states before and after stepping, as seed inputs (`[0, 0, payload]`).
    pub fn seeds(&self, points: &[usize]) -> Vec<Vec<u8>> {
        let h = self.h;
        let seed = |i: &Instance| {
            let mut s = i.get_fmu_state();
            let bytes = i.serialize(s);
            ok(i.free_fmu_state(&mut s));
            [vec![0u8, 0u8], fmu_testing::hostile::payload(&bytes)].concat()
        };
        let mut out = vec![];
        let i = h.instantiate("seed");
        out.push(seed(&i));
        ok(i.setup(0.0, Some(10.0)));
        ok(i.enter());
        out.push(seed(&i));
        ok(i.exit());
        let mut done = 0;
        for &k in points {
            i.continue_run(&self.script, done, k);
            done = k;
            out.push(seed(&i));
        }
        ok(i.terminate());
        out.push(seed(&i));
        h.host.take();
        out
    }

    pub fn run(&self, data: &[u8]) {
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
