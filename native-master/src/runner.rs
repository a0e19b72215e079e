//! One closed loop of two instantiated FMUs, the plant and the controller, stepped in the
//! fmpy master's order (`pneumatic_fmu.masters.fmpy`, which is libcosim's fixed-step order):
//!
//! * initialisation: (optionally `fmi2Reset` of the plant, then of the controller); for each
//!   FMU, plant first, its parameters in the instantiated state (one set call per type, in
//!   the caller's order), `fmi2SetupExperiment(start 0, no tolerance, no stop time)` and
//!   `fmi2EnterInitializationMode`; two rounds of "write pending inputs of the plant, read
//!   the plant, write pending inputs of the controller, read the controller, transfer"; then
//!   the plant's pending inputs, its `fmi2ExitInitializationMode`, a read, the same for the
//!   controller, and a transfer;
//! * a Jacobi step k over [t_k, t_k+1): plant inputs, plant `fmi2DoStep(t_k, h)`, controller
//!   inputs, controller `fmi2DoStep`, read the plant, read the controller, transfer;
//! * a Gauss-Seidel step: controller inputs, its `fmi2DoStep`, read it, transfer, plant
//!   inputs, its `fmi2DoStep`, read it, transfer.
//!
//! Each FMU's outputs are read into a buffer of `f64` slots (Integers and Booleans exactly:
//! 0 or 1 for a Boolean), one get call per type. "Transfer" makes the other FMU's inputs
//! pending; they are gathered from the source slots when they are written, which gives the
//! values of the transfer because nothing is read between a transfer and the next write.
//! After the initialisation and after each step, the slots the caller asked for are
//! written as one row of a column-major array (column c, row r at `c * rows + r`): row 0
//! is the state after initialisation, row k + 1 the state after step k.

use fmu::ffi::{fmi2Component, fmi2ValueReference};

use crate::api::{Function, Functions, Status, WARNING};

pub const PLANT: usize = 0;
pub const CONTROLLER: usize = 1;

/// The FMI 2.0 access type of a batch of variables.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    Real,
    Integer,
    Boolean,
}

impl Kind {
    /// The codes of the C API: 0 Real, 1 Integer, 2 Boolean.
    pub fn from_code(code: i32) -> Option<Kind> {
        match code {
            0 => Some(Kind::Real),
            1 => Some(Kind::Integer),
            2 => Some(Kind::Boolean),
            _ => None,
        }
    }
}

/// An FMI call that returned Discard, Error, Fatal, Pending or an illegal status.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CallError {
    pub side: usize,
    pub function: Function,
    pub status: Status,
}

fn check(status: Status, function: Function) -> Result<(), (Function, Status)> {
    if (0..=WARNING).contains(&status) {
        Ok(())
    } else {
        Err((function, status))
    }
}

/// One get or set call of variables of one type, and the slots of a value buffer their
/// values go to (get) or come from (set).
pub struct Batch {
    kind: Kind,
    vrs: Vec<fmi2ValueReference>,
    slots: Vec<usize>,
    reals: Vec<f64>,
    ints: Vec<i32>,
}

impl Batch {
    pub fn new(kind: Kind, vrs: Vec<fmi2ValueReference>, slots: Vec<usize>) -> Batch {
        assert_eq!(vrs.len(), slots.len(), "one slot per value reference");
        let n = vrs.len();
        Batch { kind, vrs, slots, reals: vec![0.0; n], ints: vec![0; n] }
    }

    fn largest_slot(&self) -> Option<usize> {
        self.slots.iter().copied().max()
    }

    /// # Safety
    /// `component` is a live instance of the FMU whose functions `fns` are.
    unsafe fn get(
        &mut self,
        fns: &Functions,
        component: fmi2Component,
        values: &mut [f64],
    ) -> Result<(), (Function, Status)> {
        let (vrs, n) = (self.vrs.as_ptr(), self.vrs.len());
        // SAFETY (all three calls): vrs and the value array have n elements; the caller
        // guarantees the instance.
        match self.kind {
            Kind::Real => {
                check(unsafe { (fns.get_real)(component, vrs, n, self.reals.as_mut_ptr()) }, Function::GetReal)?;
                for (&slot, &v) in self.slots.iter().zip(&self.reals) {
                    values[slot] = v;
                }
            }
            Kind::Integer => {
                check(unsafe { (fns.get_integer)(component, vrs, n, self.ints.as_mut_ptr()) }, Function::GetInteger)?;
                for (&slot, &v) in self.slots.iter().zip(&self.ints) {
                    values[slot] = f64::from(v);
                }
            }
            Kind::Boolean => {
                check(unsafe { (fns.get_boolean)(component, vrs, n, self.ints.as_mut_ptr()) }, Function::GetBoolean)?;
                for (&slot, &v) in self.slots.iter().zip(&self.ints) {
                    values[slot] = if v != 0 { 1.0 } else { 0.0 };
                }
            }
        }
        Ok(())
    }

    /// # Safety
    /// As [`Batch::get`].
    unsafe fn set(
        &mut self,
        fns: &Functions,
        component: fmi2Component,
        values: &[f64],
    ) -> Result<(), (Function, Status)> {
        if self.kind == Kind::Real {
            for (&slot, r) in self.slots.iter().zip(self.reals.iter_mut()) {
                *r = values[slot];
            }
        } else {
            for (&slot, i) in self.slots.iter().zip(self.ints.iter_mut()) {
                *i = to_fmi_int(self.kind, values[slot]);
            }
        }
        // SAFETY: as in get.
        unsafe { write(fns, component, self.kind, &self.vrs, &self.reals, &self.ints) }
    }
}

/// An Integer slot value as fmi2Integer (exact: it came from one), a Boolean one as 0 / 1.
fn to_fmi_int(kind: Kind, value: f64) -> i32 {
    match kind {
        Kind::Boolean => i32::from(value != 0.0),
        _ => value as i32,
    }
}

/// One set call: `reals` for a Real batch, `ints` otherwise.
///
/// # Safety
/// As [`Batch::get`]; the used array has `vrs.len()` elements.
unsafe fn write(
    fns: &Functions,
    component: fmi2Component,
    kind: Kind,
    vrs: &[fmi2ValueReference],
    reals: &[f64],
    ints: &[i32],
) -> Result<(), (Function, Status)> {
    let (p, n) = (vrs.as_ptr(), vrs.len());
    // SAFETY: the caller's contract.
    unsafe {
        match kind {
            Kind::Real => check((fns.set_real)(component, p, n, reals.as_ptr()), Function::SetReal),
            Kind::Integer => check((fns.set_integer)(component, p, n, ints.as_ptr()), Function::SetInteger),
            Kind::Boolean => check((fns.set_boolean)(component, p, n, ints.as_ptr()), Function::SetBoolean),
        }
    }
}

/// One FMU of the loop: its instance, its value buffer, what is read from it and which of
/// the other FMU's slots feed its inputs.
pub struct Side {
    fns: Functions,
    component: fmi2Component,
    values: Vec<f64>,
    reads: Vec<Batch>,
    inputs: Vec<Batch>,
}

impl Side {
    /// `reads` write slots of this side's buffer of `n_values`; `inputs` take theirs from
    /// the other side's buffer.
    pub fn new(
        fns: Functions,
        component: fmi2Component,
        n_values: usize,
        reads: Vec<Batch>,
        inputs: Vec<Batch>,
    ) -> Side {
        Side { fns, component, values: vec![0.0; n_values], reads, inputs }
    }

    pub fn values(&self) -> &[f64] {
        &self.values
    }
}

/// The order of the two FMUs within a communication step.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Coupling {
    Jacobi,
    GaussSeidel,
}

/// A parameter batch: one set call of values of one type (Integers and Booleans as f64).
pub struct Parameters<'a> {
    pub kind: Kind,
    pub vrs: &'a [fmi2ValueReference],
    pub values: &'a [f64],
}

/// A column-major record array with `rows` rows and one column per recorded slot.
pub struct Record<'a> {
    pub data: &'a mut [f64],
    pub rows: usize,
}

/// The closed loop (module doc).
pub struct Runner {
    sides: [Side; 2],
    coupling: Coupling,
    record: Vec<(usize, usize)>,
    transferred: bool,
    scratch: Vec<i32>,
}

impl Runner {
    /// Checks that every slot exists (the reads' in their own buffer, the inputs' in the
    /// other one, the record's in its side's), so no index below can fail.
    pub fn new(sides: [Side; 2], coupling: Coupling, record: Vec<(usize, usize)>) -> Result<Runner, String> {
        for (i, side) in sides.iter().enumerate() {
            let other = &sides[1 - i];
            for b in &side.reads {
                if b.largest_slot().is_some_and(|s| s >= side.values.len()) {
                    return Err(format!("a read of side {i} writes beyond its {} values", side.values.len()));
                }
            }
            for b in &side.inputs {
                if b.largest_slot().is_some_and(|s| s >= other.values.len()) {
                    return Err(format!(
                        "an input of side {i} reads beyond the other side's {} values",
                        other.values.len()
                    ));
                }
            }
        }
        for &(side, slot) in &record {
            if side > 1 || slot >= sides[side].values.len() {
                return Err(format!("recorded slot {slot} of side {side} does not exist"));
            }
        }
        Ok(Runner { sides, coupling, record, transferred: false, scratch: Vec::new() })
    }

    pub fn side(&self, side: usize) -> &Side {
        &self.sides[side]
    }

    pub fn columns(&self) -> usize {
        self.record.len()
    }

    /// Reset (if asked), parameters, initialisation and the initial exchange; row 0 of
    /// `record`.
    ///
    /// # Safety
    /// Both components are live instances of the FMUs whose functions the sides hold, in
    /// a state where these calls are allowed (instantiated, or any state with `reset`).
    pub unsafe fn init(
        &mut self,
        parameters: [&[Parameters]; 2],
        reset: bool,
        record: Option<&mut Record>,
    ) -> Result<(), CallError> {
        if reset {
            for side in [PLANT, CONTROLLER] {
                let s = &self.sides[side];
                // SAFETY: the caller's contract.
                self.call(side, Function::Reset, unsafe { (s.fns.reset)(s.component) })?;
            }
        }
        for side in [PLANT, CONTROLLER] {
            for p in parameters[side] {
                if p.vrs.len() != p.values.len() {
                    panic!("parameter batch with {} references and {} values", p.vrs.len(), p.values.len());
                }
                self.scratch.clear();
                self.scratch.extend(p.values.iter().map(|&v| to_fmi_int(p.kind, v)));
                let s = &self.sides[side];
                // SAFETY: the caller's contract; values and scratch have vrs.len() elements.
                unsafe { write(&s.fns, s.component, p.kind, p.vrs, p.values, &self.scratch) }
                    .map_err(|(function, status)| CallError { side, function, status })?;
            }
            let s = &self.sides[side];
            // SAFETY: the caller's contract.
            let status = unsafe { (s.fns.setup_experiment)(s.component, 0, 0.0, 0.0, 0, 0.0) };
            self.call(side, Function::SetupExperiment, status)?;
            // SAFETY: the caller's contract.
            let status = unsafe { (s.fns.enter_initialization_mode)(s.component) };
            self.call(side, Function::EnterInitializationMode, status)?;
        }
        self.transferred = false;
        // SAFETY (below): the caller's contract.
        for _ in 0..2 {
            unsafe {
                self.push(PLANT)?;
                self.read(PLANT)?;
                self.push(CONTROLLER)?;
                self.read(CONTROLLER)?;
            }
            self.transferred = true;
        }
        for side in [PLANT, CONTROLLER] {
            unsafe { self.push(side)? };
            let s = &self.sides[side];
            let status = unsafe { (s.fns.exit_initialization_mode)(s.component) };
            self.call(side, Function::ExitInitializationMode, status)?;
            unsafe { self.read(side)? };
        }
        if let Some(record) = record {
            self.record_row(record, 0);
        }
        Ok(())
    }

    /// Communication steps k0..k1, t_k = (k h_ns) / 1e9 s (libcosim's time, as the Python
    /// masters compute it), of size `h`; row k + 1 of `record` after step k.
    ///
    /// # Safety
    /// As [`Runner::init`], after a successful `init`.
    pub unsafe fn steps(
        &mut self,
        k0: i64,
        k1: i64,
        h: f64,
        h_ns: i64,
        mut record: Option<&mut Record>,
    ) -> Result<(), CallError> {
        for k in k0..k1 {
            let t = (k * h_ns) as f64 / 1e9;
            // SAFETY: the caller's contract.
            unsafe {
                match self.coupling {
                    Coupling::Jacobi => {
                        self.push(PLANT)?;
                        self.do_step(PLANT, t, h)?;
                        self.push(CONTROLLER)?;
                        self.do_step(CONTROLLER, t, h)?;
                        self.read(PLANT)?;
                        self.read(CONTROLLER)?;
                    }
                    Coupling::GaussSeidel => {
                        self.push(CONTROLLER)?;
                        self.do_step(CONTROLLER, t, h)?;
                        self.read(CONTROLLER)?;
                        self.push(PLANT)?;
                        self.do_step(PLANT, t, h)?;
                        self.read(PLANT)?;
                    }
                }
            }
            self.transferred = true;
            if let Some(record) = record.as_deref_mut() {
                self.record_row(record, (k + 1) as usize);
            }
        }
        Ok(())
    }

    fn call(&self, side: usize, function: Function, status: Status) -> Result<(), CallError> {
        check(status, function).map_err(|(function, status)| CallError { side, function, status })
    }

    /// The pending inputs of `side`, once a transfer has made them pending.
    unsafe fn push(&mut self, side: usize) -> Result<(), CallError> {
        if !self.transferred {
            return Ok(());
        }
        let [plant, controller] = &mut self.sides;
        let (dst, src) = if side == PLANT { (plant, &*controller) } else { (controller, &*plant) };
        for b in &mut dst.inputs {
            // SAFETY: the caller's contract.
            unsafe { b.set(&dst.fns, dst.component, &src.values) }.map_err(|(function, status)| CallError {
                side,
                function,
                status,
            })?;
        }
        Ok(())
    }

    unsafe fn read(&mut self, side: usize) -> Result<(), CallError> {
        let s = &mut self.sides[side];
        for b in &mut s.reads {
            // SAFETY: the caller's contract.
            unsafe { b.get(&s.fns, s.component, &mut s.values) }.map_err(|(function, status)| CallError {
                side,
                function,
                status,
            })?;
        }
        Ok(())
    }

    unsafe fn do_step(&mut self, side: usize, t: f64, h: f64) -> Result<(), CallError> {
        let s = &self.sides[side];
        // SAFETY: the caller's contract; noSetFMUStatePriorToCurrentPoint true, as fmpy.
        let status = unsafe { (s.fns.do_step)(s.component, t, h, 1) };
        self.call(side, Function::DoStep, status)
    }

    fn record_row(&self, record: &mut Record, row: usize) {
        if row >= record.rows {
            return;
        }
        for (c, &(side, slot)) in self.record.iter().enumerate() {
            record.data[c * record.rows + row] = self.sides[side].values[slot];
        }
    }
}

#[cfg(test)]
mod tests {
    //! The call order and the values passed, on two mock FMUs: each has one Real output
    //! (its step count plus its Real input), one Boolean output (true, as a C 7, after an odd
    //! number of steps) and one input of each type; every call goes into one shared log.

    use std::cell::RefCell;
    use std::os::raw::c_int;

    use super::*;

    #[derive(Default)]
    struct Mock {
        name: &'static str,
        steps: f64,
        real_in: f64,
    }

    thread_local! { static LOG: RefCell<Vec<String>> = const { RefCell::new(Vec::new()) }; }

    fn mock<'a>(c: fmi2Component) -> &'a mut Mock {
        // SAFETY: the tests pass pointers to live Mocks.
        unsafe { &mut *(c as *mut Mock) }
    }

    fn log(c: fmi2Component, what: String) -> Status {
        let name = mock(c).name;
        LOG.with(|l| l.borrow_mut().push(format!("{name}.{what}")));
        0
    }

    fn taken() -> Vec<String> {
        LOG.with(|l| std::mem::take(&mut *l.borrow_mut()))
    }

    unsafe extern "C" fn reset(c: fmi2Component) -> Status {
        mock(c).steps = 0.0;
        log(c, "reset".into())
    }
    unsafe extern "C" fn setup(c: fmi2Component, _: c_int, _: f64, t: f64, _: c_int, _: f64) -> Status {
        log(c, format!("setup({t})"))
    }
    unsafe extern "C" fn enter(c: fmi2Component) -> Status {
        log(c, "enter".into())
    }
    unsafe extern "C" fn exit(c: fmi2Component) -> Status {
        log(c, "exit".into())
    }
    unsafe extern "C" fn set_real(c: fmi2Component, vr: *const u32, n: usize, v: *const f64) -> Status {
        // SAFETY: n elements.
        let (vr, v) = unsafe { (std::slice::from_raw_parts(vr, n), std::slice::from_raw_parts(v, n)) };
        if vr == [9] && v[0].is_nan() {
            return 3; // a refused value
        }
        if vr == [1] {
            mock(c).real_in = v[0];
        }
        log(c, format!("set_real({vr:?}, {v:?})"))
    }
    unsafe extern "C" fn set_int(c: fmi2Component, vr: *const u32, n: usize, v: *const i32) -> Status {
        // SAFETY: n elements.
        let (vr, v) = unsafe { (std::slice::from_raw_parts(vr, n), std::slice::from_raw_parts(v, n)) };
        log(c, format!("set_int({vr:?}, {v:?})"))
    }
    unsafe extern "C" fn get_real(c: fmi2Component, vr: *const u32, n: usize, v: *mut f64) -> Status {
        let m = mock(c);
        // SAFETY: n elements.
        unsafe { std::slice::from_raw_parts_mut(v, n) }.fill(m.steps + m.real_in);
        log(c, format!("get_real({:?})", unsafe { std::slice::from_raw_parts(vr, n) }))
    }
    unsafe extern "C" fn get_int(c: fmi2Component, vr: *const u32, n: usize, v: *mut i32) -> Status {
        let odd = mock(c).steps as i64 % 2 == 1;
        // SAFETY: n elements.
        unsafe { std::slice::from_raw_parts_mut(v, n) }.fill(if odd { 7 } else { 0 });
        log(c, format!("get_int({:?})", unsafe { std::slice::from_raw_parts(vr, n) }))
    }
    unsafe extern "C" fn do_step(c: fmi2Component, t: f64, h: f64, _: c_int) -> Status {
        mock(c).steps += 1.0;
        log(c, format!("do_step({t}, {h})"))
    }

    fn functions() -> Functions {
        Functions {
            reset,
            setup_experiment: setup,
            enter_initialization_mode: enter,
            exit_initialization_mode: exit,
            set_real,
            set_integer: set_int,
            set_boolean: set_int,
            get_real,
            get_integer: get_int,
            get_boolean: get_int,
            do_step,
        }
    }

    /// Both: outputs Real vr 10 and Boolean vr 11 in slots 0 and 1. The plant's Boolean input
    /// vr 2 comes from the controller's slot 1, the controller's Real input vr 1 from the
    /// plant's slot 0. Recorded: the plant's slot 0, the controller's slots 0 and 1.
    fn runner(plant: &mut Mock, controller: &mut Mock, coupling: Coupling) -> Runner {
        let side = |m: &mut Mock, input: Batch| {
            let reads = vec![Batch::new(Kind::Real, vec![10], vec![0]), Batch::new(Kind::Boolean, vec![11], vec![1])];
            Side::new(functions(), m as *mut Mock as fmi2Component, 2, reads, vec![input])
        };
        let sides = [
            side(plant, Batch::new(Kind::Boolean, vec![2], vec![1])),
            side(controller, Batch::new(Kind::Real, vec![1], vec![0])),
        ];
        Runner::new(sides, coupling, vec![(PLANT, 0), (CONTROLLER, 0), (CONTROLLER, 1)]).unwrap()
    }

    fn pair() -> (Mock, Mock) {
        taken();
        (Mock { name: "p", ..Mock::default() }, Mock { name: "c", ..Mock::default() })
    }

    const INIT: [&str; 27] = [
        "p.reset",
        "c.reset",
        "p.set_real([5], [0.5])",
        "p.setup(0)",
        "p.enter",
        "c.set_int([6], [3])",
        "c.set_int([7], [1])",
        "c.setup(0)",
        "c.enter",
        // round 1: nothing is pending yet
        "p.get_real([10])",
        "p.get_int([11])",
        "c.get_real([10])",
        "c.get_int([11])",
        // round 2
        "p.set_int([2], [0])",
        "p.get_real([10])",
        "p.get_int([11])",
        "c.set_real([1], [0.0])",
        "c.get_real([10])",
        "c.get_int([11])",
        // out of initialisation
        "p.set_int([2], [0])",
        "p.exit",
        "p.get_real([10])",
        "p.get_int([11])",
        "c.set_real([1], [0.0])",
        "c.exit",
        "c.get_real([10])",
        "c.get_int([11])",
    ];

    #[test]
    fn jacobi_and_gauss_seidel_call_in_the_fmpy_masters_order() {
        let jacobi = [
            "p.set_int([2], [0])",
            "p.do_step(0, 0.001)",
            "c.set_real([1], [0.0])",
            "c.do_step(0, 0.001)",
            "p.get_real([10])",
            "p.get_int([11])",
            "c.get_real([10])",
            "c.get_int([11])",
            // the controller's Boolean after one step is a C 7: written on as 1
            "p.set_int([2], [1])",
            "p.do_step(0.001, 0.001)",
            "c.set_real([1], [1.0])",
            "c.do_step(0.001, 0.001)",
            "p.get_real([10])",
            "p.get_int([11])",
            "c.get_real([10])",
            "c.get_int([11])",
        ];
        let gauss_seidel = [
            "c.set_real([1], [0.0])",
            "c.do_step(0, 0.001)",
            "c.get_real([10])",
            "c.get_int([11])",
            "p.set_int([2], [1])",
            "p.do_step(0, 0.001)",
            "p.get_real([10])",
            "p.get_int([11])",
            "c.set_real([1], [1.0])",
            "c.do_step(0.001, 0.001)",
            "c.get_real([10])",
            "c.get_int([11])",
            "p.set_int([2], [0])",
            "p.do_step(0.001, 0.001)",
            "p.get_real([10])",
            "p.get_int([11])",
        ];
        for (coupling, steps) in [(Coupling::Jacobi, &jacobi), (Coupling::GaussSeidel, &gauss_seidel)] {
            let (mut p, mut c) = pair();
            let mut r = runner(&mut p, &mut c, coupling);
            let pp = [Parameters { kind: Kind::Real, vrs: &[5], values: &[0.5] }];
            let cp = [
                Parameters { kind: Kind::Integer, vrs: &[6], values: &[3.0] },
                Parameters { kind: Kind::Boolean, vrs: &[7], values: &[2.0] },
            ];
            let mut data = vec![f64::NAN; 3 * 4];
            let mut record = Record { data: &mut data, rows: 4 };
            // SAFETY: the mocks outlive the runner.
            unsafe {
                r.init([&pp, &cp], true, Some(&mut record)).unwrap();
                r.steps(0, 2, 1e-3, 1_000_000, Some(&mut record)).unwrap();
            }
            let expected: Vec<&str> = INIT.iter().chain(steps).copied().collect();
            assert_eq!(taken(), expected, "{coupling:?}");
            // column-major rows: after initialisation, then after each step; row 3 never written.
            // The controller's Real is its steps plus the plant's Real it was last given.
            assert_eq!(&data[0..3], &[0.0, 1.0, 2.0]);
            assert_eq!(&data[4..7], &[0.0, 1.0, 3.0]);
            assert_eq!(&data[8..11], &[0.0, 1.0, 0.0]);
            assert!(data[3].is_nan() && data[7].is_nan() && data[11].is_nan());
        }
    }

    #[test]
    fn a_refused_call_is_reported_with_its_side_function_and_status() {
        let (mut p, mut c) = pair();
        let mut r = runner(&mut p, &mut c, Coupling::Jacobi);
        let cp = [Parameters { kind: Kind::Real, vrs: &[9], values: &[f64::NAN] }];
        // SAFETY: the mocks outlive the runner.
        let e = unsafe { r.init([&[], &cp], false, None) }.unwrap_err();
        assert_eq!(e, CallError { side: CONTROLLER, function: Function::SetReal, status: 3 });
        assert_eq!(taken(), ["p.setup(0)", "p.enter"]);
    }

    #[test]
    fn slots_outside_the_buffers_are_refused_before_any_call() {
        let (mut p, mut c) = pair();
        let side = |m: &mut Mock, reads: Vec<Batch>, inputs: Vec<Batch>| {
            Side::new(functions(), m as *mut Mock as fmi2Component, 2, reads, inputs)
        };
        let read = || vec![Batch::new(Kind::Real, vec![10], vec![0])];
        let bad_read = Runner::new(
            [side(&mut p, vec![Batch::new(Kind::Real, vec![10], vec![2])], vec![]), side(&mut c, read(), vec![])],
            Coupling::Jacobi,
            vec![],
        );
        assert!(bad_read.err().unwrap().contains("writes beyond"));
        let bad_input = Runner::new(
            [side(&mut p, read(), vec![Batch::new(Kind::Real, vec![1], vec![5])]), side(&mut c, read(), vec![])],
            Coupling::Jacobi,
            vec![],
        );
        assert!(bad_input.err().unwrap().contains("reads beyond"));
        let bad_record =
            Runner::new([side(&mut p, read(), vec![]), side(&mut c, read(), vec![])], Coupling::Jacobi, vec![(1, 2)]);
        assert!(bad_record.err().unwrap().contains("does not exist"));
        assert!(taken().is_empty());
    }
}
