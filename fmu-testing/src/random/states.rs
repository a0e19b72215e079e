//! Random FMU-state calls: states of the instance, of the other instance, freed or bogus;
//! serialized buffers intact, truncated, corrupted, extended or of another FMU.

use std::ptr;

use proptest::test_runner::TestCaseError;

use fmu::ffi::*;
use fmu::Function;

use super::foreign_guid;
use super::ops::{BufArg, StateRef};
use super::run::{Expect, Pred, Run};

type Outcome = Result<(), TestCaseError>;

impl Run<'_> {
    pub(super) fn get_state(&mut self, i: usize, target: &StateRef, null_pointer: bool, what: &str) -> Outcome {
        let Some(s) = &self.slots[i] else { return Ok(()) };
        let (c, pred, x) = (s.c, s.pred, self.h.x);
        let mut p = self.resolve_state(i, target);
        let in_place = self.owned(i, p);
        let expect = self.legality(i, Function::GetFMUstate).unwrap_or(if null_pointer {
            Expect::Error("NULL")
        } else {
            Expect::Ok
        });
        let slot: *mut fmi2FMUstate = if null_pointer { ptr::null_mut() } else { &mut p };
        // SAFETY: a live instance; the slot is NULL or a local (holding one of the
        // instance's states, another's, a freed one, NULL or a bogus pointer, none of which
        // the layer may dereference unless it owns it).
        let status = self.call(what, || unsafe { (x.get_fmu_state)(c, slot) })?;
        if self.verify(Some(i), Function::GetFMUstate, expect, status, what)? == fmi2Status::fmi2OK {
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
        self.check_state(i, what)
    }

    pub(super) fn set_state(&mut self, i: usize, which: &StateRef, what: &str) -> Outcome {
        let Some(s) = &self.slots[i] else { return Ok(()) };
        let (c, x) = (s.c, self.h.x);
        let p = self.resolve_state(i, which);
        let own = self.owned(i, p);
        let expect = self.legality(i, Function::SetFMUstate).unwrap_or(if own.is_some() {
            Expect::Ok
        } else {
            Expect::Error("")
        });
        // SAFETY: a live instance; the state is only dereferenced if the instance owns it.
        let status = self.call(what, || unsafe { (x.set_fmu_state)(c, p) })?;
        if self.verify(Some(i), Function::SetFMUstate, expect, status, what)? == fmi2Status::fmi2OK {
            let s = self.slots[i].as_mut().unwrap();
            s.pred = s.states[own.unwrap()].1;
        }
        self.check_state(i, what)
    }

    pub(super) fn free_state(&mut self, i: usize, which: &StateRef, null_pointer: bool, what: &str) -> Outcome {
        let Some(s) = &self.slots[i] else { return Ok(()) };
        let (c, x) = (s.c, self.h.x);
        let mut p = self.resolve_state(i, which);
        let own = self.owned(i, p);
        let expect = self
            .legality(i, Function::FreeFMUstate)
            .unwrap_or(if null_pointer || p.is_null() || own.is_some() { Expect::Ok } else { Expect::Error("") });
        let freed = p;
        let slot: *mut fmi2FMUstate = if null_pointer { ptr::null_mut() } else { &mut p };
        // SAFETY: a live instance; the slot is NULL or a local.
        let status = self.call(what, || unsafe { (x.free_fmu_state)(c, slot) })?;
        let ok = self.verify(Some(i), Function::FreeFMUstate, expect, status, what)? == fmi2Status::fmi2OK;
        if let (true, false, Some(k)) = (ok, null_pointer, own) {
            if !p.is_null() {
                return self.fail(format!("{what}: fmi2FreeFMUstate must set the state to NULL"));
            }
            self.slots[i].as_mut().unwrap().states.remove(k);
            self.stale_states.push(freed);
        }
        self.check_state(i, what)
    }

    pub(super) fn state_size(&mut self, i: usize, which: &StateRef, null_size: bool, what: &str) -> Outcome {
        let Some(s) = &self.slots[i] else { return Ok(()) };
        let (c, x) = (s.c, self.h.x);
        let p = self.resolve_state(i, which);
        let own = self.owned(i, p);
        let expect = self.legality(i, Function::SerializedFMUstateSize).unwrap_or(if !null_size && own.is_some() {
            Expect::Ok
        } else {
            Expect::Error("")
        });
        let mut size = 0usize;
        let size_slot: *mut usize = if null_size { ptr::null_mut() } else { &mut size };
        // SAFETY: a live instance; the size slot is NULL or a local.
        let status = self.call(what, || unsafe { (x.serialized_fmu_state_size)(c, p, size_slot) })?;
        if self.verify(Some(i), Function::SerializedFMUstateSize, expect, status, what)? == fmi2Status::fmi2OK
            && size == 0
        {
            return self.fail(format!("{what}: serialized size 0"));
        }
        self.check_state(i, what)
    }

    pub(super) fn serialize(
        &mut self,
        i: usize,
        which: &StateRef,
        size_delta: i64,
        null_buffer: bool,
        what: &str,
    ) -> Outcome {
        let Some(s) = &self.slots[i] else { return Ok(()) };
        let (c, x) = (s.c, self.h.x);
        let p = self.resolve_state(i, which);
        let own = self.owned(i, p);
        let mut needed = 0usize;
        if own.is_some() && self.legality(i, Function::SerializedFMUstateSize).is_none() {
            // SAFETY: a live instance and one of its states; the size slot is a local.
            let status = self.call(what, || unsafe { (x.serialized_fmu_state_size)(c, p, &mut needed) })?;
            self.verify(Some(i), Function::SerializedFMUstateSize, Expect::Ok, status, what)?;
        }
        let size = (needed as i64 + size_delta).max(0) as usize;
        let mut buffer = vec![0u8; size.max(needed)];
        let expect = self
            .legality(i, Function::SerializeFMUstate)
            .unwrap_or(if own.is_some() && size >= needed && !null_buffer { Expect::Ok } else { Expect::Error("") });
        let bp: *mut fmi2Byte = if null_buffer { ptr::null_mut() } else { buffer.as_mut_ptr().cast() };
        // SAFETY: a live instance; the buffer is NULL or holds at least `size` bytes.
        let status = self.call(what, || unsafe { (x.serialize_fmu_state)(c, p, bp, size) })?;
        if self.verify(Some(i), Function::SerializeFMUstate, expect, status, what)? == fmi2Status::fmi2OK {
            buffer.truncate(needed);
            let pred = self.slots[i].as_ref().unwrap().states[own.unwrap()].1;
            if self.buffers.len() < 16 {
                self.buffers.push((buffer, pred));
            }
        }
        self.check_state(i, what)
    }

    /// The bytes a [`BufArg`] stands for, the prediction they restore if they are an intact
    /// buffer, and whether the pointer is to be NULL; None when there is no buffer yet.
    fn buffer_of(&self, arg: &BufArg) -> Option<(Vec<u8>, Option<Pred>, bool)> {
        let pick = |k: &usize| (!self.buffers.is_empty()).then(|| self.buffers[k % self.buffers.len()].clone());
        let at = |b: &[u8], f: f64| ((b.len() as f64 * f) as usize).min(b.len() - 1);
        Some(match arg {
            BufArg::Valid(k) => pick(k).map(|(b, p)| (b, Some(p), false))?,
            BufArg::Truncated(k, f) => pick(k).map(|(b, _)| (b[..at(&b, *f)].to_vec(), None, false))?,
            BufArg::Flipped(k, f, v) => pick(k).map(|(mut b, _)| {
                let i = at(&b, *f);
                b[i] ^= v;
                (b, None, false)
            })?,
            BufArg::Extended(k) => pick(k).map(|(mut b, _)| {
                b.push(0);
                (b, None, false)
            })?,
            BufArg::ForeignGuid(k) => pick(k).map(|(b, _)| (foreign_guid(&b), None, false))?,
            BufArg::Garbage(g) => (g.clone(), None, false),
            BufArg::Empty => (Vec::new(), None, false),
            BufArg::Null(n) => (vec![0; *n], None, true),
        })
    }

    pub(super) fn deserialize(&mut self, i: usize, buffer: &BufArg, null_state: bool, what: &str) -> Outcome {
        let Some(s) = &self.slots[i] else { return Ok(()) };
        let (c, x) = (s.c, self.h.x);
        let Some((bytes, valid_pred, null_bytes)) = self.buffer_of(buffer) else { return Ok(()) };
        let expect = self
            .legality(i, Function::DeSerializeFMUstate)
            .unwrap_or(if valid_pred.is_some() && !null_state { Expect::Ok } else { Expect::Error("") });
        let mut p: fmi2FMUstate = ptr::null_mut();
        let bp: *const fmi2Byte = if null_bytes {
            ptr::null()
        } else if bytes.is_empty() {
            [0u8; 1].as_ptr().cast()
        } else {
            bytes.as_ptr().cast()
        };
        let slot: *mut fmi2FMUstate = if null_state { ptr::null_mut() } else { &mut p };
        // SAFETY: a live instance; the bytes are NULL (with a length the layer must not
        // read) or hold `bytes.len()` bytes; the slot is NULL or a local.
        let status = self.call(what, || unsafe { (x.deserialize_fmu_state)(c, bp, bytes.len(), slot) })?;
        if self.verify(Some(i), Function::DeSerializeFMUstate, expect, status, what)? == fmi2Status::fmi2OK {
            if p.is_null() {
                return self.fail(format!("{what}: fmi2OK but no state"));
            }
            self.stale_states.retain(|q| *q != p);
            self.slots[i].as_mut().unwrap().states.push((p, valid_pred.unwrap()));
        } else if !p.is_null() {
            return self.fail(format!("{what}: a refused buffer produced a state"));
        }
        self.check_state(i, what)
    }
}
