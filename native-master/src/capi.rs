//! The C API that `pneumatic_fmu.masters.native` calls through ctypes. Every function
//! catches panics (none is expected: [`Runner::new`] checks every index first) and reports
//! them as [`PANICKED`].
//!
//! ```text
//! native_master_abi_version()                       -> ABI_VERSION
//! native_master_function_name(i)                    -> the C name of Api field i, or NULL
//! native_master_new(plant_api, plant, controller_api, controller, wiring, message, len)
//!                                                   -> a runner, or NULL and why in message
//! native_master_init(runner, plant_params, controller_params, reset, record, rows, error)
//! native_master_steps(runner, k0, k1, h, h_ns, record, rows, error)
//!                                                   -> OK, CALL_FAILED (error says which) or PANICKED
//! native_master_values(runner, side)                -> the side's value slots (read-only)
//! native_master_free(runner)
//! ```
//!
//! A batch list is `n` batches, batch i of type `kinds[i]` (0 Real, 1 Integer, 2 Boolean)
//! with `counts[i]` variables; `vrs` (and `slots` or `values`) hold the batches one after
//! another. `record` is a column-major `f64` array of `rows` rows and one column per
//! recorded slot (NULL: nothing recorded).

use std::os::raw::{c_char, c_int};
use std::panic::{catch_unwind, AssertUnwindSafe};

use fmu::ffi::{fmi2Component, fmi2ValueReference};

use crate::api::{Api, FUNCTION_NAMES};
use crate::runner::{Batch, Coupling, Kind, Parameters, Record, Runner, Side};

/// Changes whenever a signature or struct below changes; the Python side refuses others.
pub const ABI_VERSION: u32 = 1;
pub const OK: c_int = 0;
pub const CALL_FAILED: c_int = 1;
pub const PANICKED: c_int = 2;

#[repr(C)]
pub struct BatchList {
    pub n: usize,
    pub kinds: *const i32,
    pub counts: *const usize,
    pub vrs: *const fmi2ValueReference,
    /// reads and inputs: the slot of each variable (NULL for parameters)
    pub slots: *const usize,
    /// parameters: the value of each variable (NULL for reads and inputs)
    pub values: *const f64,
}

#[repr(C)]
pub struct Wiring {
    pub plant_values: usize,
    pub controller_values: usize,
    pub plant_reads: BatchList,
    pub controller_reads: BatchList,
    /// slots in the controller's buffer
    pub plant_inputs: BatchList,
    /// slots in the plant's buffer
    pub controller_inputs: BatchList,
    /// 0 Jacobi, 1 Gauss-Seidel
    pub coupling: c_int,
    pub record_columns: usize,
    /// 0 plant, 1 controller, per column
    pub record_sides: *const c_int,
    pub record_slots: *const usize,
}

#[repr(C)]
pub struct CallStatus {
    /// 0 plant, 1 controller
    pub side: c_int,
    /// index into the function names
    pub function: c_int,
    pub status: c_int,
}

/// # Safety
/// `p` points at `n` elements, or n is 0.
unsafe fn slice<'a, T>(p: *const T, n: usize) -> &'a [T] {
    if n == 0 {
        &[]
    } else {
        // SAFETY: the caller's contract.
        unsafe { std::slice::from_raw_parts(p, n) }
    }
}

/// (kind, vrs, slots or values) of each batch.
///
/// # Safety
/// `list` describes valid arrays (module doc).
unsafe fn batches<'a>(list: &'a BatchList) -> Result<Vec<(Kind, &'a [u32], &'a [usize], &'a [f64])>, String> {
    // SAFETY: the caller's contract.
    let (kinds, counts) = unsafe { (slice(list.kinds, list.n), slice(list.counts, list.n)) };
    let total = counts.iter().sum::<usize>();
    // SAFETY: the caller's contract.
    let (vrs, slots, values) = unsafe {
        (
            slice(list.vrs, total),
            if list.slots.is_null() { &[][..] } else { slice(list.slots, total) },
            if list.values.is_null() { &[][..] } else { slice(list.values, total) },
        )
    };
    let mut out = Vec::with_capacity(list.n);
    let mut start = 0;
    for (&code, &count) in kinds.iter().zip(counts) {
        let kind = Kind::from_code(code).ok_or_else(|| format!("unknown variable type code {code}"))?;
        let end = start + count;
        let part = |all: &'a [usize]| if all.is_empty() { &[][..] } else { &all[start..end] };
        let values_part = if values.is_empty() { &[][..] } else { &values[start..end] };
        out.push((kind, &vrs[start..end], part(slots), values_part));
        start = end;
    }
    Ok(out)
}

/// # Safety
/// As [`batches`].
unsafe fn slot_batches(list: &BatchList) -> Result<Vec<Batch>, String> {
    if list.n > 0 && list.slots.is_null() {
        return Err("a read or input batch list without slots".into());
    }
    // SAFETY: the caller's contract.
    Ok(unsafe { batches(list)? }
        .into_iter()
        .map(|(kind, vrs, slots, _)| Batch::new(kind, vrs.to_vec(), slots.to_vec()))
        .collect())
}

fn write_message(message: *mut c_char, len: usize, text: &str) {
    if message.is_null() || len == 0 {
        return;
    }
    let n = text.len().min(len - 1);
    // SAFETY: the caller gave a buffer of len bytes.
    unsafe {
        std::ptr::copy_nonoverlapping(text.as_ptr() as *const c_char, message, n);
        *message.add(n) = 0;
    }
}

#[no_mangle]
pub extern "C" fn native_master_abi_version() -> u32 {
    ABI_VERSION
}

#[no_mangle]
pub extern "C" fn native_master_function_name(i: usize) -> *const c_char {
    FUNCTION_NAMES.get(i).map_or(std::ptr::null(), |name| name.as_ptr() as *const c_char)
}

/// # Safety
/// The APIs hold the functions of the libraries the components were instantiated from;
/// `wiring` describes valid arrays; `message` has `len` bytes (or is NULL).
#[no_mangle]
pub unsafe extern "C" fn native_master_new(
    plant_api: *const Api,
    plant: fmi2Component,
    controller_api: *const Api,
    controller: fmi2Component,
    wiring: *const Wiring,
    message: *mut c_char,
    len: usize,
) -> *mut Runner {
    let made = catch_unwind(AssertUnwindSafe(|| -> Result<Runner, String> {
        if plant_api.is_null()
            || controller_api.is_null()
            || wiring.is_null()
            || plant.is_null()
            || controller.is_null()
        {
            return Err("a NULL argument".into());
        }
        // SAFETY: non-null, and the caller's contract.
        let (pa, ca, w) = unsafe { (&*plant_api, &*controller_api, &*wiring) };
        let (pf, cf) = match (pa.complete(), ca.complete()) {
            (Some(p), Some(c)) => (p, c),
            _ => return Err("a function of the API table is NULL".into()),
        };
        let coupling = match w.coupling {
            0 => Coupling::Jacobi,
            1 => Coupling::GaussSeidel,
            c => return Err(format!("unknown coupling {c}")),
        };
        // SAFETY: the caller's contract.
        let (sides, slots) =
            unsafe { (slice(w.record_sides, w.record_columns), slice(w.record_slots, w.record_columns)) };
        let record = sides.iter().zip(slots).map(|(&side, &slot)| (side.clamp(0, 2) as usize, slot)).collect();
        // SAFETY: the caller's contract.
        let sides = unsafe {
            [
                Side::new(pf, plant, w.plant_values, slot_batches(&w.plant_reads)?, slot_batches(&w.plant_inputs)?),
                Side::new(
                    cf,
                    controller,
                    w.controller_values,
                    slot_batches(&w.controller_reads)?,
                    slot_batches(&w.controller_inputs)?,
                ),
            ]
        };
        Runner::new(sides, coupling, record)
    }));
    match made {
        Ok(Ok(runner)) => Box::into_raw(Box::new(runner)),
        Ok(Err(why)) => {
            write_message(message, len, &why);
            std::ptr::null_mut()
        }
        Err(_) => {
            write_message(message, len, "panicked while wiring");
            std::ptr::null_mut()
        }
    }
}

/// # Safety
/// `runner` came from [`native_master_new`] and is not used afterwards.
#[no_mangle]
pub unsafe extern "C" fn native_master_free(runner: *mut Runner) {
    if !runner.is_null() {
        // SAFETY: the caller's contract.
        drop(unsafe { Box::from_raw(runner) });
    }
}

fn report(
    result: Result<Result<(), crate::runner::CallError>, Box<dyn std::any::Any + Send>>,
    error: *mut CallStatus,
) -> c_int {
    match result {
        Ok(Ok(())) => OK,
        Ok(Err(e)) => {
            if !error.is_null() {
                // SAFETY: the caller gave a CallStatus to fill.
                unsafe {
                    *error = CallStatus { side: e.side as c_int, function: e.function as c_int, status: e.status };
                }
            }
            CALL_FAILED
        }
        Err(_) => PANICKED,
    }
}

/// # Safety
/// `record` (unless NULL) has `rows` rows of the runner's columns.
unsafe fn record<'a>(runner: &Runner, data: *mut f64, rows: usize) -> Option<Record<'a>> {
    if data.is_null() {
        return None;
    }
    // SAFETY: the caller's contract.
    Some(Record { data: unsafe { std::slice::from_raw_parts_mut(data, runner.columns() * rows) }, rows })
}

/// # Safety
/// `runner` from [`native_master_new`] with its instances alive; the parameter lists as the
/// module doc says (values, no slots); `record` as [`record`].
#[no_mangle]
pub unsafe extern "C" fn native_master_init(
    runner: *mut Runner,
    plant_params: *const BatchList,
    controller_params: *const BatchList,
    reset: c_int,
    record_data: *mut f64,
    rows: usize,
    error: *mut CallStatus,
) -> c_int {
    let result = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: the caller's contract.
        let runner = unsafe { &mut *runner };
        let lists = [plant_params, controller_params];
        let mut parameters: [Vec<Parameters>; 2] = [Vec::new(), Vec::new()];
        for (list, out) in lists.iter().zip(parameters.iter_mut()) {
            if list.is_null() {
                continue;
            }
            // SAFETY: the caller's contract.
            for (kind, vrs, _, values) in unsafe { batches(&**list) }.expect("parameter batches") {
                assert_eq!(vrs.len(), values.len(), "a parameter batch without values");
                out.push(Parameters { kind, vrs, values });
            }
        }
        // SAFETY: the caller's contract.
        let mut rec = unsafe { record(runner, record_data, rows) };
        unsafe { runner.init([&parameters[0], &parameters[1]], reset != 0, rec.as_mut()) }
    }));
    report(result, error)
}

/// # Safety
/// As [`native_master_init`], after it returned OK.
#[no_mangle]
pub unsafe extern "C" fn native_master_steps(
    runner: *mut Runner,
    k0: i64,
    k1: i64,
    h: f64,
    h_ns: i64,
    record_data: *mut f64,
    rows: usize,
    error: *mut CallStatus,
) -> c_int {
    let result = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: the caller's contract.
        let runner = unsafe { &mut *runner };
        let mut rec = unsafe { record(runner, record_data, rows) };
        unsafe { runner.steps(k0, k1, h, h_ns, rec.as_mut()) }
    }));
    report(result, error)
}

/// # Safety
/// `runner` from [`native_master_new`]; the pointer is valid until the next call on it.
#[no_mangle]
pub unsafe extern "C" fn native_master_values(runner: *const Runner, side: c_int) -> *const f64 {
    if runner.is_null() || !(0..2).contains(&side) {
        return std::ptr::null();
    }
    // SAFETY: the caller's contract.
    unsafe { (*runner).side(side as usize).values().as_ptr() }
}
