//! Random fmi2Get* and fmi2Set* calls: right, wrong and unknown value references, values
//! at, beyond and outside the declared bounds, NULL arrays.

use std::ffi::CString;
use std::ptr;

use model_description::ValueType;
use proptest::test_runner::TestCaseError;

use fmu::ffi::*;
use fmu::{Function, State};

use super::ops::{RealArg, VrArg};
use super::run::{all_of, Expect, Run};
use crate::standard::Verdict;

type Outcome = Result<(), TestCaseError>;

fn or_null<T>(null: bool, p: *const T) -> *const T {
    if null {
        ptr::null()
    } else {
        p
    }
}

fn or_null_mut<T>(null: bool, p: *mut T) -> *mut T {
    if null {
        ptr::null_mut()
    } else {
        p
    }
}

impl Run<'_> {
    /// fmi2Get* of `vrs`: what the standard makes readable now (outputs in initialization
    /// mode are computed from parameters that may not fit together yet: either answer).
    pub(super) fn get(
        &mut self,
        i: usize,
        ty: ValueType,
        vrs: &[VrArg],
        null_vrs: bool,
        null_out: bool,
        what: &str,
    ) -> Outcome {
        let Some(s) = &self.slots[i] else { return Ok(()) };
        let (c, state, x) = (s.c, s.pred.state, self.h.x);
        let refs: Vec<u32> = vrs.iter().map(|a| self.resolve_vr(ty, a)).collect();
        let n = refs.len();
        let f = match ty {
            ValueType::Real => Function::GetReal,
            ValueType::Integer => Function::GetInteger,
            ValueType::Boolean => Function::GetBoolean,
            ValueType::String => Function::GetString,
        };
        let table_ok = refs.iter().all(|vr| self.declared(*vr).is_some_and(|v| v.value_type == ty));
        let computed = refs.iter().any(|vr| {
            self.declared(*vr)
                .is_some_and(|v| matches!(v.causality.as_str(), "output" | "calculatedParameter" | "local"))
        });
        let expect = self.legality(i, f).unwrap_or(if n > 0 && (null_vrs || null_out) {
            Expect::Error("NULL")
        } else if !table_ok {
            Expect::Error("")
        } else if state == State::InitializationMode && computed {
            Expect::OkOrRefused
        } else {
            Expect::Ok
        });
        let vp = or_null(null_vrs, refs.as_ptr());
        let mut reals = vec![0.0f64; n];
        let mut ints = vec![0 as fmi2Integer; n];
        let mut strings: Vec<fmi2String> = vec![ptr::null(); n];
        // SAFETY: a live instance; both arrays are NULL or hold `n` elements.
        let status = self.call(what, || unsafe {
            match ty {
                ValueType::Real => (x.get_real)(c, vp, n, or_null_mut(null_out, reals.as_mut_ptr())),
                ValueType::Integer => (x.get_integer)(c, vp, n, or_null_mut(null_out, ints.as_mut_ptr())),
                ValueType::Boolean => (x.get_boolean)(c, vp, n, or_null_mut(null_out, ints.as_mut_ptr())),
                ValueType::String => (x.get_string)(c, vp, n, or_null_mut(null_out, strings.as_mut_ptr())),
            }
        })?;
        if self.verify(Some(i), f, expect, status, what)? == fmi2Status::fmi2OK {
            if let Some((k, v)) = reals.iter().enumerate().find(|(_, v)| !v.is_finite()) {
                let name = self.declared(refs[k]).map_or("?", |d| d.name.as_str());
                return self.fail(format!("{what}: fmi2GetReal returned {v} for {name}"));
            }
            if ty == ValueType::Boolean && ints.iter().any(|b| *b != fmi2True && *b != fmi2False) {
                return self.fail(format!("{what}: fmi2GetBoolean returned {ints:?}"));
            }
            if ty == ValueType::String && strings.iter().any(|p| p.is_null()) {
                return self.fail(format!("{what}: fmi2GetString returned NULL"));
            }
        }
        self.check_state(i, what)
    }

    pub(super) fn set_real(
        &mut self,
        i: usize,
        vrs: &[VrArg],
        values: &[RealArg],
        null_vrs: bool,
        null_values: bool,
        what: &str,
    ) -> Outcome {
        let Some(s) = &self.slots[i] else { return Ok(()) };
        let (c, pred, x) = (s.c, s.pred, self.h.x);
        let refs: Vec<u32> = vrs.iter().map(|a| self.resolve_vr(ValueType::Real, a)).collect();
        let n = refs.len();
        let vals: Vec<f64> =
            (0..n).map(|k| Self::resolve_real(self.declared(refs[k]), &values[k % values.len()])).collect();
        let verdict =
            all_of(refs.iter().zip(&vals).map(|(vr, x)| self.set_verdict(&pred, *vr, ValueType::Real, Some(*x))));
        let expect = self.legality(i, Function::SetReal).unwrap_or(if n > 0 && (null_vrs || null_values) {
            Expect::Error("NULL")
        } else {
            verdict.into()
        });
        let (vp, valp) = (or_null(null_vrs, refs.as_ptr()), or_null(null_values, vals.as_ptr()));
        // SAFETY: a live instance; both arrays are NULL or hold `n` elements.
        let status = self.call(what, || unsafe { (x.set_real)(c, vp, n, valp) })?;
        self.verify(Some(i), Function::SetReal, expect, status, &format!("{what} -> {refs:?} = {vals:?}"))?;
        self.check_state(i, what)
    }

    pub(super) fn set_integer_or_boolean(
        &mut self,
        i: usize,
        boolean: bool,
        vrs: &[VrArg],
        values: &[i32],
        null_values: bool,
        what: &str,
    ) -> Outcome {
        let (ty, f) = if boolean {
            (ValueType::Boolean, Function::SetBoolean)
        } else {
            (ValueType::Integer, Function::SetInteger)
        };
        let Some(s) = &self.slots[i] else { return Ok(()) };
        let (c, pred, x) = (s.c, s.pred, self.h.x);
        let refs: Vec<u32> = vrs.iter().map(|a| self.resolve_vr(ty, a)).collect();
        let n = refs.len();
        let vals: Vec<i32> = (0..n).map(|k| values[k % values.len()]).collect();
        let number = |v: i32| (!boolean).then_some(f64::from(v));
        let verdict = all_of(refs.iter().zip(&vals).map(|(vr, v)| self.set_verdict(&pred, *vr, ty, number(*v))));
        let expect =
            self.legality(i, f).unwrap_or(if n > 0 && null_values { Expect::Error("NULL") } else { verdict.into() });
        let vp = or_null(null_values, vals.as_ptr());
        // SAFETY: a live instance; the value references hold `n` elements, the values are
        // NULL or hold `n`.
        let status = self.call(what, || unsafe {
            if boolean {
                (x.set_boolean)(c, refs.as_ptr(), n, vp)
            } else {
                (x.set_integer)(c, refs.as_ptr(), n, vp)
            }
        })?;
        self.verify(Some(i), f, expect, status, &format!("{what} -> {refs:?} = {vals:?}"))?;
        self.check_state(i, what)
    }

    pub(super) fn set_string(&mut self, i: usize, vrs: &[VrArg], values: &[Option<String>], what: &str) -> Outcome {
        let Some(s) = &self.slots[i] else { return Ok(()) };
        let (c, pred, x) = (s.c, s.pred, self.h.x);
        let refs: Vec<u32> = vrs.iter().map(|a| self.resolve_vr(ValueType::String, a)).collect();
        let n = refs.len();
        let owned: Vec<Option<CString>> =
            (0..n).map(|k| values[k % values.len()].as_ref().map(|t| CString::new(t.as_str()).unwrap())).collect();
        let ptrs: Vec<fmi2String> = owned.iter().map(|o| o.as_ref().map_or(ptr::null(), |c| c.as_ptr())).collect();
        let strings = if owned.iter().all(Option::is_some) { Verdict::Accept } else { Verdict::Refuse };
        let tables = refs.iter().map(|vr| self.set_verdict(&pred, *vr, ValueType::String, None));
        let verdict = all_of(tables.chain([strings]));
        let expect = self.legality(i, Function::SetString).unwrap_or(verdict.into());
        // SAFETY: a live instance; both arrays hold `n` elements (strings may be NULL).
        let status = self.call(what, || unsafe { (x.set_string)(c, refs.as_ptr(), n, ptrs.as_ptr()) })?;
        self.verify(Some(i), Function::SetString, expect, status, what)?;
        self.check_state(i, what)
    }
}
