//! Random calls of the instance's life: platform and version, instantiate, the calls
//! without arguments, debug logging, setup, doStep and the status queries.

use std::ffi::{CStr, CString};
use std::os::raw::c_int;
use std::ptr;

use model_description::ValueType;
use proptest::test_runner::TestCaseError;

use fmu::ffi::*;
use fmu::{Function, State};

use super::ops::{Callbacks, GuidArg, Op, Target, TimeArg};
use super::run::{Expect, Pred, Run, Slot};
use crate::standard::{communication_point, passes_stop_time, Verdict};

type Outcome = Result<(), TestCaseError>;

impl Run<'_> {
    pub(super) fn platform_and_version(&mut self, what: &str) -> Outcome {
        let x = self.h.x;
        // SAFETY: the two functions take no arguments and return static strings.
        let (p, v) = self.call(what, || unsafe { ((x.get_types_platform)(), (x.get_version)()) })?;
        // SAFETY: as above.
        let (p, v) = unsafe { (CStr::from_ptr(p), CStr::from_ptr(v)) };
        let (p, v) = (p.to_str().unwrap_or("?"), v.to_str().unwrap_or("?"));
        if p != "default" || v != "2.0" {
            return self.fail(format!("platform {p:?}, version {v:?}"));
        }
        Ok(())
    }

    pub(super) fn instantiate(&mut self, op: &Op, what: &str) -> Outcome {
        let Op::Instantiate { slot, name, fmu_type, guid, callbacks, logging_on } = op else { unreachable!() };
        let (i, x) = (*slot as usize, self.h.x);
        if self.slots[i].is_some() {
            return Ok(());
        }
        self.names += 1;
        let unique =
            name.as_ref().map(|n| if n.is_empty() { String::new() } else { format!("s{i}.{}.{n}", self.names) });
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
        // SAFETY: NULL or valid strings and callbacks, which outlive the instance.
        let c = self.call(what, || unsafe {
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
            let expected = if valid { "an instance" } else { "NULL" };
            return self.fail(format!("{what}: fmi2Instantiate returned {c:?}, expected {expected}: {records:?}"));
        }
        if c.is_null() {
            let logged = records.iter().any(|r| r.is_error() && r.message.starts_with("fmi2Instantiate"));
            if matches!(callbacks, Callbacks::Logger) && !logged {
                return self.fail(format!("{what}: refused without a log line: {records:?}"));
            }
            self.stats.refused += 1;
        } else {
            self.stats.ok += 1;
            let logs = matches!(callbacks, Callbacks::Logger);
            self.slots[i] = Some(Slot { c, name: unique.unwrap(), logs, pred: Pred::fresh(), states: Vec::new() });
        }
        Ok(())
    }

    /// A call without arguments of its own (or with well-formed ones), on a slot or NULL.
    pub(super) fn simple(&mut self, target: &Target, f: Function, what: &str) -> Outcome {
        let i = match target {
            Target::Slot(s) => *s as usize,
            Target::Null => return self.on_null_component(f, what),
        };
        let Some(s) = &self.slots[i] else { return Ok(()) };
        let c = s.c;
        let expect = self.legality(i, f).unwrap_or(match f {
            Function::FreeInstance | Function::EnterInitializationMode | Function::Terminate | Function::Reset => {
                Expect::Ok
            }
            Function::ExitInitializationMode => Expect::OkOrRefused,
            _ => Expect::Error(""),
        });
        if f == Function::FreeInstance {
            let free = self.h.x.free_instance;
            // SAFETY: a live instance of this slot, which is emptied right after.
            self.call(what, || unsafe { free(c) })?;
            let records = self.h.host.take();
            if expect != Expect::Ok {
                // Not reachable synchronously (FreeInstance is allowed in every state we enter).
                return self.fail(format!("{what}: FreeInstance in an illegal state: {records:?}"));
            }
            let slot = self.slots[i].take().unwrap();
            self.stale_states.extend(slot.states.iter().map(|(p, _)| *p));
            return Ok(());
        }
        let h = self.h;
        // SAFETY: a live instance of this FMU.
        let status = self.call(what, || unsafe { h.call_well_formed(c, f) })?;
        if self.verify(Some(i), f, expect, status, what)? == fmi2Status::fmi2OK {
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
        self.check_state(i, what)
    }

    fn on_null_component(&mut self, f: Function, what: &str) -> Outcome {
        let h = self.h;
        // SAFETY: NULL is a legal (refused) component for every function.
        let status = self.call(what, || unsafe { h.call_well_formed(ptr::null_mut(), f) })?;
        let records = self.h.host.take();
        self.stats.null_component += 1;
        if f != Function::FreeInstance && status != fmi2Status::fmi2Error {
            return self.fail(format!("{what}: a NULL component must give fmi2Error, got {status:?}"));
        }
        if !records.is_empty() {
            return self.fail(format!("{what}: a NULL component has no logger, yet {records:?}"));
        }
        Ok(())
    }

    pub(super) fn set_debug_logging(
        &mut self,
        i: usize,
        on: bool,
        categories: &Option<Vec<Option<String>>>,
        n: usize,
        what: &str,
    ) -> Outcome {
        let Some(s) = &self.slots[i] else { return Ok(()) };
        let (c, x) = (s.c, self.h.x);
        let owned: Vec<Option<CString>> =
            categories.iter().flatten().map(|c| c.as_ref().map(|c| CString::new(c.as_str()).unwrap())).collect();
        let ptrs: Vec<fmi2String> = owned.iter().map(|c| c.as_ref().map_or(ptr::null(), |c| c.as_ptr())).collect();
        let (p, count) = match categories {
            Some(_) => (ptrs.as_ptr(), ptrs.len()),
            None => (ptr::null(), n),
        };
        let known = |c: &Option<String>| c.as_ref().is_some_and(|c| self.log_categories.contains(c));
        let expect = self.legality(i, Function::SetDebugLogging).unwrap_or(match categories {
            None if count > 0 => Expect::Error("NULL"),
            Some(list) if !list.iter().all(known) => Expect::Error(""),
            _ => Expect::Ok,
        });
        // SAFETY: a live instance; `p` is NULL or `count` strings that outlive the call.
        let status = self.call(what, || unsafe { (x.set_debug_logging)(c, on as fmi2Boolean, count, p) })?;
        self.verify(Some(i), Function::SetDebugLogging, expect, status, what)?;
        self.check_state(i, what)
    }

    pub(super) fn setup(
        &mut self,
        i: usize,
        tol_defined: bool,
        tol: f64,
        start: f64,
        stop: Option<f64>,
        what: &str,
    ) -> Outcome {
        let Some(s) = &self.slots[i] else { return Ok(()) };
        let (c, x) = (s.c, self.h.x);
        let bad = !start.is_finite() || stop.is_some_and(|t| t.is_nan() || t < start);
        // A relative tolerance that is not a number > 0 means nothing; the standard does not
        // say whether the FMU refuses it.
        let meaningless_tolerance = tol_defined && !(tol.is_finite() && tol > 0.0);
        let expect = self.legality(i, Function::SetupExperiment).unwrap_or(if bad {
            Expect::Error("")
        } else if meaningless_tolerance {
            Expect::OkOrRefused
        } else {
            Expect::Ok
        });
        let (stop_defined, stop_time) = (stop.is_some() as fmi2Boolean, stop.unwrap_or(f64::NAN));
        // SAFETY: a live instance of this FMU.
        let status = self.call(what, || unsafe {
            (x.setup_experiment)(c, tol_defined as fmi2Boolean, tol, start, stop_defined, stop_time)
        })?;
        if self.verify(Some(i), Function::SetupExperiment, expect, status, what)? == fmi2Status::fmi2OK {
            let s = self.slots[i].as_mut().unwrap();
            s.pred.start = start;
            s.pred.time = start;
            s.pred.stop = stop;
        }
        self.check_state(i, what)
    }

    /// What the standard says of fmi2DoStep(t, h) on an instance at `pred` (before the
    /// model has its say).
    fn do_step_expectation(pred: &Pred, t: f64, h: f64) -> Expect {
        if !h.is_finite() || h <= 0.0 {
            return Expect::Error("");
        }
        let point = communication_point(t, pred.time);
        let stop = pred.stop.map_or(Verdict::Accept, |stop| passes_stop_time(t + h, stop));
        match (point, stop) {
            (Verdict::Refuse, _) => Expect::Error(""),
            (Verdict::Accept, Verdict::Refuse) => Expect::Error("stopTime"),
            (Verdict::Either, Verdict::Refuse) => Expect::Error(""),
            _ => Expect::OkOrRefused,
        }
    }

    pub(super) fn do_step(&mut self, i: usize, t: &TimeArg, h: f64, no_set_prior: bool, what: &str) -> Outcome {
        let Some(s) = &self.slots[i] else { return Ok(()) };
        let (c, pred, x) = (s.c, s.pred, self.h.x);
        let t = match t {
            TimeArg::Current => pred.time,
            TimeArg::Ulps(k) => f64::from_bits(pred.time.to_bits().wrapping_add(*k as i64 as u64)),
            TimeArg::Offset(d) => pred.time + d,
            TimeArg::Lit(v) => *v,
        };
        let end = t + h;
        let expect = self.legality(i, Function::DoStep).unwrap_or(Self::do_step_expectation(&pred, t, h));
        let what = format!("{what} (t = {t}, h = {h})");
        // SAFETY: a live instance of this FMU.
        let status = self.call(&what, || unsafe { (x.do_step)(c, t, h, no_set_prior as fmi2Boolean) })?;
        let status = self.verify(Some(i), Function::DoStep, expect, status, &what)?;
        // SAFETY: as above.
        let actual = unsafe { (x.state_of)(c) };
        if expect == Expect::OkOrRefused {
            if matches!(status, fmi2Status::fmi2OK | fmi2Status::fmi2Warning) {
                self.stats.steps += 1;
                // The step ends at t + h, or, if that lies before the instance's time (a
                // step shorter than the master's round-off lag), where the instance is:
                // time never goes backward.
                let time = end.max(pred.time);
                self.slots[i].as_mut().unwrap().pred.time = time;
                self.check_reals_finite(c, &what)?;
                self.check_last_successful_time(c, time, &what)?;
            } else if actual == Some(State::Error) && self.allow_model_failures {
                self.stats.model_failures += 1;
                if self.stats.failure_examples.is_empty() {
                    let log: Vec<_> = self.last_log.iter().map(|r| r.message.clone()).collect();
                    self.stats.failure_examples.push(format!("{log:?} after {:?}", self.history));
                }
                self.slots[i].as_mut().unwrap().pred.state = State::Error;
            } else if actual == Some(State::Error) {
                return self.fail(format!(
                    "{what}: the model failed inside an accepted step (instance now in Error state): {:?}",
                    self.last_log
                ));
            }
        }
        self.check_state(i, &what)
    }

    /// fmi2LastSuccessfulTime after a successful step is the step's end, bitwise.
    fn check_last_successful_time(&self, c: fmi2Component, time: f64, what: &str) -> Outcome {
        let mut t = f64::NAN;
        // SAFETY: a live instance; one output slot.
        let s = unsafe { (self.h.x.get_real_status)(c, fmi2LastSuccessfulTime, &mut t) };
        if s != fmi2Status::fmi2OK || t.to_bits() != time.to_bits() {
            return self.fail(format!("{what}: fmi2LastSuccessfulTime = {t} ({s:?}), expected {time}"));
        }
        Ok(())
    }

    /// Every Real is finite after a successful step.
    fn check_reals_finite(&self, c: fmi2Component, what: &str) -> Outcome {
        for v in self.declared.iter().filter(|v| v.value_type == ValueType::Real) {
            let mut y = 0.0;
            // SAFETY: a live instance; one value reference, one output slot.
            let s = unsafe { (self.h.x.get_real)(c, &v.value_reference, 1, &mut y) };
            if s != fmi2Status::fmi2OK || !y.is_finite() {
                return self.fail(format!("{what}: afterwards {} = {y} ({s:?})", v.name));
            }
        }
        Ok(())
    }

    pub(super) fn status(&mut self, i: usize, f: Function, kind: c_int, null_value: bool, what: &str) -> Outcome {
        let Some(s) = &self.slots[i] else { return Ok(()) };
        let (c, x) = (s.c, self.h.x);
        let answers = (f == Function::GetRealStatus && kind == fmi2LastSuccessfulTime)
            || (f == Function::GetBooleanStatus && kind == fmi2Terminated);
        let expect = self.legality(i, f).unwrap_or(if !answers {
            Expect::Discard
        } else if null_value {
            Expect::Error("NULL")
        } else {
            Expect::Ok
        });
        let (mut real, mut int, mut string): (f64, c_int, fmi2String) = (f64::NAN, -7, ptr::null());
        fn or_null<T>(null: bool, p: *mut T) -> *mut T {
            if null {
                ptr::null_mut()
            } else {
                p
            }
        }
        // SAFETY: a live instance; each output pointer is NULL or a local.
        let status = self.call(what, || unsafe {
            match f {
                Function::GetStatus => (x.get_status)(c, kind, or_null(null_value, &mut int)),
                Function::GetRealStatus => (x.get_real_status)(c, kind, or_null(null_value, &mut real)),
                Function::GetIntegerStatus => (x.get_integer_status)(c, kind, or_null(null_value, &mut int)),
                Function::GetBooleanStatus => (x.get_boolean_status)(c, kind, or_null(null_value, &mut int)),
                _ => (x.get_string_status)(c, kind, or_null(null_value, &mut string)),
            }
        })?;
        if self.verify(Some(i), f, expect, status, what)? == fmi2Status::fmi2OK {
            let pred = self.slots[i].as_ref().unwrap().pred;
            if f == Function::GetRealStatus && real.to_bits() != pred.time.to_bits() {
                return self.fail(format!("{what}: last successful time {real}, expected {}", pred.time));
            }
            if f == Function::GetBooleanStatus && int != fmi2False {
                return self.fail(format!("{what}: fmi2Terminated = {int}"));
            }
        }
        self.check_state(i, what)
    }
}
