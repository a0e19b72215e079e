//! The checker of one random sequence: what the standard predicts for each instance, the
//! checks made after every call, and the final reset-and-replay.

use std::os::raw::c_int;
use std::ptr;
use std::time::Instant;

use model_description::ValueType;
use proptest::test_runner::TestCaseError;

use fmu::ffi::*;
use fmu::{Function, State};

use super::ops::{Op, RealArg, StateRef, VrArg};
use super::{Stats, CALL_TIME_LIMIT, IN_PROGRESS};
use crate::harness::{Harness, Instance};
use crate::host::{panic_count, panics_since, LogRecord};
use crate::script::{Script, Trace};
use crate::standard::{standard_allows, Declared, ModelDescription, Verdict};

pub(super) const SLOTS: usize = 2;

/// What the standard and the variable table predict for the instance.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Pred {
    pub state: State,
    pub time: f64,
    pub start: f64,
    pub stop: Option<f64>,
}

impl Pred {
    pub fn fresh() -> Self {
        Pred { state: State::Instantiated, time: 0.0, start: 0.0, stop: None }
    }
}

pub(super) struct Slot {
    pub c: fmi2Component,
    pub name: String,
    /// The instance has a logger, so every refusal must be logged.
    pub logs: bool,
    pub pred: Pred,
    pub states: Vec<(fmi2FMUstate, Pred)>,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) enum Expect {
    Ok,
    /// fmi2Error with a log line naming the function (and containing the needle).
    Error(&'static str),
    Discard,
    /// fmi2OK, or fmi2Error with a log line (a model-level refusal, or a case the
    /// standard leaves to the FMU).
    OkOrRefused,
}

impl From<Verdict> for Expect {
    fn from(v: Verdict) -> Expect {
        match v {
            Verdict::Accept => Expect::Ok,
            Verdict::Refuse => Expect::Error(""),
            Verdict::Either => Expect::OkOrRefused,
        }
    }
}

/// The combined verdict of a batch: refused if any element is, else open if any is.
pub(super) fn all_of(verdicts: impl IntoIterator<Item = Verdict>) -> Verdict {
    verdicts.into_iter().fold(Verdict::Accept, |all, v| match (all, v) {
        (Verdict::Refuse, _) | (_, Verdict::Refuse) => Verdict::Refuse,
        (Verdict::Either, _) | (_, Verdict::Either) => Verdict::Either,
        _ => Verdict::Accept,
    })
}

pub(super) struct Run<'a> {
    pub h: &'a Harness,
    /// The variables as the FMU's modelDescription.xml declares them.
    pub declared: &'a [Declared],
    /// The log categories it declares.
    pub log_categories: &'a [String],
    pub slots: [Option<Slot>; SLOTS],
    pub stale_states: Vec<fmi2FMUstate>,
    pub buffers: Vec<(Vec<u8>, Pred)>,
    pub names: usize,
    pub stats: Stats,
    pub panics_at_start: usize,
    pub bogus: Box<u64>,
    pub last_log: Vec<LogRecord>,
    pub allow_model_failures: bool,
    pub history: Vec<String>,
}

impl<'a> Run<'a> {
    pub fn new(h: &'a Harness, declared: &'a ModelDescription, allow_model_failures: bool) -> Self {
        h.host.take();
        Run {
            h,
            declared: &declared.0,
            log_categories: &declared.1,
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

    /// The declared variable with value reference `vr`.
    pub fn declared(&self, vr: u32) -> Option<&Declared> {
        self.declared.iter().find(|d| d.value_reference == vr)
    }

    fn vars_of(&self, ty: ValueType, settable: bool) -> Vec<&Declared> {
        self.declared
            .iter()
            .filter(|v| v.value_type == ty)
            .filter(|v| !settable || v.causality == "parameter" || v.causality == "input")
            .collect()
    }

    pub fn resolve_vr(&self, ty: ValueType, a: &VrArg) -> u32 {
        let n = self.declared.len() as u32;
        let pick = |list: Vec<&Declared>, i: usize| {
            if list.is_empty() {
                n + 7
            } else {
                list[i % list.len()].value_reference
            }
        };
        match a {
            VrArg::OfType(i) => pick(self.vars_of(ty, false), *i),
            VrArg::Settable(i) => pick(self.vars_of(ty, true), *i),
            VrArg::Any(i) => *i % n.max(1),
            VrArg::Unknown(u) => (*u).max(n),
        }
    }

    pub fn resolve_real(v: Option<&Declared>, a: &RealArg) -> f64 {
        let start = v.and_then(Declared::start_number).unwrap_or(1.0);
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

    /// Whether a master may set `v` now: what the standard allows; inputs before
    /// initialization are left to the FMU (the standard sets them in initialization
    /// mode, masters such as fmpy already after instantiation).
    pub fn settable(&self, pred: &Pred, v: &Declared) -> Verdict {
        if v.settable_in(pred.state) && v.causality == "parameter" && pred.state == State::StepComplete {
            // a tunable parameter between steps: the FMU may refuse a value that passes
            // min/max but not the model's rules (an open end, a rule across parameters)
            Verdict::Either
        } else if v.settable_in(pred.state) {
            Verdict::Accept
        } else if pred.state == State::Instantiated && v.causality == "input" {
            Verdict::Either
        } else {
            Verdict::Refuse
        }
    }

    /// The verdict on setting `vr` to `number` (None: a boolean or string) in `pred`.
    pub fn set_verdict(&self, pred: &Pred, vr: u32, ty: ValueType, number: Option<f64>) -> Verdict {
        match self.declared(vr) {
            Some(v) if v.value_type == ty => {
                let value_ok = number.is_none_or(|x| (ty != ValueType::Real || x.is_finite()) && v.within_bounds(x));
                if value_ok {
                    self.settable(pred, v)
                } else {
                    Verdict::Refuse
                }
            }
            _ => Verdict::Refuse,
        }
    }

    pub fn fail<T>(&self, message: String) -> Result<T, TestCaseError> {
        Err(TestCaseError::fail(message))
    }

    /// Times one FFI call and checks that no panic happened during it.
    pub fn call<T>(&mut self, what: &str, f: impl FnOnce() -> T) -> Result<T, TestCaseError> {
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
    pub fn verify(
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
        let counter = match (expect, status) {
            (Expect::Ok, fmi2Status::fmi2OK) => {
                if let Some(r) = mine.iter().find(|r| r.is_error()) {
                    return self.fail(format!("{what}: fmi2OK but an error was logged: {r:?}"));
                }
                &mut self.stats.ok
            }
            (Expect::Error(needle), fmi2Status::fmi2Error) => {
                if logs && !error_line(needle) {
                    let f = f.name();
                    return self
                        .fail(format!("{what}: fmi2Error without a log line naming {f} {needle:?}: {records:?}"));
                }
                if needle.contains("illegal") {
                    &mut self.stats.illegal_sequence
                } else {
                    &mut self.stats.refused
                }
            }
            // FMI 2.0 section 2.1.3: fmi2Warning, "the computation can continue", means the
            // FMU passed a message to the logger
            (Expect::Ok | Expect::OkOrRefused, fmi2Status::fmi2Warning) => {
                if !mine.iter().any(|r| r.status == fmi2Status::fmi2Warning as c_int) {
                    return self
                        .fail(format!("{what}: fmi2Warning without a warning passed to the logger: {records:?}"));
                }
                &mut self.stats.ok
            }
            (Expect::Discard, fmi2Status::fmi2Discard) => &mut self.stats.discard,
            (Expect::OkOrRefused, fmi2Status::fmi2OK) => &mut self.stats.ok,
            (Expect::OkOrRefused, fmi2Status::fmi2Error) => {
                if logs && !error_line("") {
                    return self.fail(format!("{what}: fmi2Error without a log line naming {}: {records:?}", f.name()));
                }
                &mut self.stats.model_refusals
            }
            (expect, status) => {
                return self.fail(format!("{what}: expected {expect:?}, got {status:?}; log {records:?}"));
            }
        };
        *counter += 1;
        Ok(status)
    }

    pub fn check_state(&self, i: usize, what: &str) -> Result<(), TestCaseError> {
        if let Some(s) = &self.slots[i] {
            // SAFETY: the slot's instance is live (slots are emptied when freed).
            let actual = unsafe { (self.h.x.state_of)(s.c) };
            if actual != Some(s.pred.state) {
                return self.fail(format!("{what}: instance state {actual:?}, the standard says {:?}", s.pred.state));
            }
        }
        Ok(())
    }

    /// The expectation for a call on a live instance in its current state: illegal, or None.
    pub fn legality(&self, i: usize, f: Function) -> Option<Expect> {
        let s = self.slots[i].as_ref().unwrap();
        (!standard_allows(f, s.pred.state)).then_some(Expect::Error("illegal call sequence"))
    }

    pub fn resolve_state(&self, i: usize, r: &StateRef) -> fmi2FMUstate {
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

    pub fn owned(&self, i: usize, p: fmi2FMUstate) -> Option<usize> {
        if p.is_null() {
            return None;
        }
        self.slots[i].as_ref().unwrap().states.iter().position(|(q, _)| *q == p)
    }

    pub fn apply(&mut self, op: &Op) -> Result<(), TestCaseError> {
        let what = format!("{op:?}");
        match op {
            Op::PlatformAndVersion => self.platform_and_version(&what),
            Op::Instantiate { .. } => self.instantiate(op, &what),
            Op::Simple { target, f } => self.simple(target, *f, &what),
            Op::SetDebugLogging { slot, on, categories, n } => {
                self.set_debug_logging(*slot as usize, *on, categories, *n, &what)
            }
            Op::Setup { slot, tol_defined, tol, start, stop } => {
                self.setup(*slot as usize, *tol_defined, *tol, *start, *stop, &what)
            }
            Op::Get { slot, ty, vrs, null_vrs, null_out } => {
                self.get(*slot as usize, *ty, vrs, *null_vrs, *null_out, &what)
            }
            Op::SetReal { slot, vrs, values, null_vrs, null_values } => {
                self.set_real(*slot as usize, vrs, values, *null_vrs, *null_values, &what)
            }
            Op::SetInteger { slot, vrs, values, null_values } => {
                self.set_integer_or_boolean(*slot as usize, false, vrs, values, *null_values, &what)
            }
            Op::SetBoolean { slot, vrs, values, null_values } => {
                self.set_integer_or_boolean(*slot as usize, true, vrs, values, *null_values, &what)
            }
            Op::SetString { slot, vrs, values } => self.set_string(*slot as usize, vrs, values, &what),
            Op::GetState { slot, target, null_pointer } => self.get_state(*slot as usize, target, *null_pointer, &what),
            Op::SetState { slot, which } => self.set_state(*slot as usize, which, &what),
            Op::FreeState { slot, which, null_pointer } => self.free_state(*slot as usize, which, *null_pointer, &what),
            Op::StateSize { slot, which, null_size } => self.state_size(*slot as usize, which, *null_size, &what),
            Op::Serialize { slot, which, size_delta, null_buffer } => {
                self.serialize(*slot as usize, which, *size_delta, *null_buffer, &what)
            }
            Op::Deserialize { slot, buffer, null_state } => {
                self.deserialize(*slot as usize, buffer, *null_state, &what)
            }
            Op::DoStep { slot, t, h, no_set_prior } => self.do_step(*slot as usize, t, *h, *no_set_prior, &what),
            Op::Status { slot, f, kind, null_value } => self.status(*slot as usize, *f, *kind, *null_value, &what),
        }
    }

    /// Resets every live instance, runs the legal script and compares with `reference`;
    /// frees everything.
    pub fn finish(&mut self, script: &Script, reference: &Trace) -> Result<(), TestCaseError> {
        for i in 0..SLOTS {
            let Some(s) = self.slots[i].take() else { continue };
            // SAFETY: the slot held a live instance, whose ownership passes to the wrapper.
            let instance = unsafe { Instance::from_raw(self.h, s.c) };
            let before = panic_count();
            let status = instance.reset();
            if status != fmi2Status::fmi2OK {
                return self.fail(format!("slot {i}: fmi2Reset returned {status:?}: {:?}", self.h.host.take()));
            }
            let trace = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| instance.run(script)));
            let Ok(trace) = trace else {
                return self
                    .fail(format!("slot {i}: the legal run after fmi2Reset failed: {:?}", panics_since(before)));
            };
            self.stats.resets_checked += 1;
            if &trace != reference {
                let k = trace.0.iter().zip(&reference.0).position(|(a, b)| a != b).unwrap_or(0);
                let v = trace.0[k].iter().zip(&reference.0[k]).position(|(a, b)| a != b).unwrap_or(0);
                return self.fail(format!(
                    "slot {i}: after fmi2Reset the legal run differs from a fresh instance's at entry {k}, variable {}",
                    self.declared[v].name
                ));
            }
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
            // SAFETY: the slot held a live instance that nothing else frees.
            unsafe { (self.h.x.free_instance)(s.c) };
        }
    }
}
