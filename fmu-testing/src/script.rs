//! Scripted runs: a fixed legal sequence of parameters, inputs and steps, and the bitwise
//! trace of every variable after each step.

use model_description::{ModelInfo, Value, ValueType};

use crate::api::Api;
use crate::harness::Instance;

/// A fixed legal run: parameters set before initialization, then `steps` communication
/// steps of `step` from `start`, with `inputs(k)` set before step k.
pub struct Script<'a> {
    pub start: f64,
    pub step: f64,
    pub steps: usize,
    pub parameters: Vec<(u32, Value)>,
    pub inputs: &'a (dyn Fn(usize) -> Vec<(u32, Value)> + Sync),
}

/// All variables' bits after each step (index 0: after initialization).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Trace(pub Vec<Vec<u64>>);

impl Trace {
    /// FNV-1a over every entry's words (little endian), in order: a fingerprint of the
    /// whole trajectory for regression tests that compare against a committed value.
    pub fn hash(&self) -> u64 {
        let words = self.0.iter().flatten();
        words.fold(0xcbf2_9ce4_8422_2325, |h, w| {
            w.to_le_bytes().iter().fold(h, |h, b| (h ^ u64::from(*b)).wrapping_mul(0x100_0000_01b3))
        })
    }
}

impl Script<'_> {
    /// Communication point k, computed from k (not accumulated).
    pub fn time(&self, k: usize) -> f64 {
        self.start + k as f64 * self.step
    }
}

impl<A: Api> Instance<'_, A> {
    /// Initializes (from Instantiated) and runs the whole script.
    pub fn run(&self, script: &Script) -> Trace {
        self.init(script.start, &script.parameters);
        let mut trace = vec![self.bits()];
        trace.extend(self.continue_run(script, 0, script.steps).0);
        Trace(trace)
    }

    /// Steps `from..to` of an initialized instance whose time is `script.time(from)`;
    /// returns the bits after each step.
    pub fn continue_run(&self, script: &Script, from: usize, to: usize) -> Trace {
        let mut trace = Vec::with_capacity(to.saturating_sub(from));
        for k in from..to {
            for (vr, v) in (script.inputs)(k) {
                let s = self.set_value(vr, &v);
                assert_eq!(s, A::OK, "step {k}: setting {} = {v:?}: {:?}", self.name_of(vr), self.h.host.take());
            }
            let s = self.do_step(script.time(k), script.step);
            assert_eq!(s, A::OK, "step {k} at t = {}: {:?}", script.time(k), self.h.host.take());
            trace.push(self.bits());
        }
        Trace(trace)
    }
}

/// Panics naming the first step and variable at which two traces differ.
pub fn assert_same_trace(info: &ModelInfo, expected: &Trace, actual: &Trace, what: &str) {
    assert_eq!(expected.0.len(), actual.0.len(), "{what}: trace lengths differ");
    for (k, (e, a)) in expected.0.iter().zip(&actual.0).enumerate() {
        if e != a {
            let i = e.iter().zip(a).position(|(x, y)| x != y).unwrap_or(0);
            let v = &info.variables[i];
            let show = |b: u64| {
                if v.value_type == ValueType::Real {
                    format!("{:e}", f64::from_bits(b))
                } else {
                    b.to_string()
                }
            };
            panic!("{what}: first difference at entry {k}, {} expected {} got {}", v.name, show(e[i]), show(a[i]));
        }
    }
}
