//! The FMI 2.0 functions a co-simulation master calls on an instance it did not create, as
//! one table of C function pointers (FMI 2.0.x sections 2.1.4-2.1.7 and 4.2.2). The scalar
//! types are those of `fmu::ffi`; a status comes back as a plain `c_int`, because a value
//! outside the enum from a foreign library must not become an invalid Rust enum.

use std::os::raw::{c_char, c_int};

use fmu::ffi::{fmi2Boolean, fmi2Component, fmi2Integer, fmi2Real, fmi2ValueReference};

/// An fmi2Status as returned by an FMU.
pub type Status = c_int;
pub const OK: Status = 0;
/// The worst status a master goes on after (fmpy raises for anything above it).
pub const WARNING: Status = 1;

type Component = unsafe extern "C" fn(fmi2Component) -> Status;
type SetupExperiment =
    unsafe extern "C" fn(fmi2Component, fmi2Boolean, fmi2Real, fmi2Real, fmi2Boolean, fmi2Real) -> Status;
type SetReal = unsafe extern "C" fn(fmi2Component, *const fmi2ValueReference, usize, *const fmi2Real) -> Status;
type GetReal = unsafe extern "C" fn(fmi2Component, *const fmi2ValueReference, usize, *mut fmi2Real) -> Status;
type SetInteger = unsafe extern "C" fn(fmi2Component, *const fmi2ValueReference, usize, *const fmi2Integer) -> Status;
type GetInteger = unsafe extern "C" fn(fmi2Component, *const fmi2ValueReference, usize, *mut fmi2Integer) -> Status;
type DoStep = unsafe extern "C" fn(fmi2Component, fmi2Real, fmi2Real, fmi2Boolean) -> Status;

/// The functions, in the order of [`FUNCTION_NAMES`] (the caller fills the table by name).
#[repr(C)]
#[derive(Clone, Copy)]
pub struct Api {
    pub reset: Option<Component>,
    pub setup_experiment: Option<SetupExperiment>,
    pub enter_initialization_mode: Option<Component>,
    pub exit_initialization_mode: Option<Component>,
    pub set_real: Option<SetReal>,
    pub set_integer: Option<SetInteger>,
    pub set_boolean: Option<SetInteger>,
    pub get_real: Option<GetReal>,
    pub get_integer: Option<GetInteger>,
    pub get_boolean: Option<GetInteger>,
    pub do_step: Option<DoStep>,
}

/// The C names of [`Api`]'s fields, in field order, NUL-terminated for the C API.
pub const FUNCTION_NAMES: [&str; 11] = [
    "fmi2Reset\0",
    "fmi2SetupExperiment\0",
    "fmi2EnterInitializationMode\0",
    "fmi2ExitInitializationMode\0",
    "fmi2SetReal\0",
    "fmi2SetInteger\0",
    "fmi2SetBoolean\0",
    "fmi2GetReal\0",
    "fmi2GetInteger\0",
    "fmi2GetBoolean\0",
    "fmi2DoStep\0",
];

/// Index of a function in [`FUNCTION_NAMES`], as errors report it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(i32)]
pub enum Function {
    Reset = 0,
    SetupExperiment,
    EnterInitializationMode,
    ExitInitializationMode,
    SetReal,
    SetInteger,
    SetBoolean,
    GetReal,
    GetInteger,
    GetBoolean,
    DoStep,
}

impl Function {
    pub fn name(self) -> &'static str {
        FUNCTION_NAMES[self as usize].trim_end_matches('\0')
    }
}

impl Api {
    /// The table from a symbol lookup (`dlsym`, `GetProcAddress`, ctypes) by C name;
    /// None if a function is missing.
    ///
    /// # Safety
    /// `lookup` returns null or the address of the named FMI 2.0 function, of the
    /// standard's signature.
    pub unsafe fn from_symbols(mut lookup: impl FnMut(&str) -> *const c_char) -> Option<Api> {
        let mut table = [std::ptr::null::<c_char>(); FUNCTION_NAMES.len()];
        for (slot, name) in table.iter_mut().zip(FUNCTION_NAMES) {
            *slot = lookup(name);
            if slot.is_null() {
                return None;
            }
        }
        // SAFETY: Api is repr(C), eleven nullable function pointers in FUNCTION_NAMES order,
        // the same size and layout as the array of non-null addresses.
        let api: Api = unsafe { std::mem::transmute(table) };
        Some(api)
    }

    /// The table with every function present, or None.
    pub fn complete(&self) -> Option<Functions> {
        Some(Functions {
            reset: self.reset?,
            setup_experiment: self.setup_experiment?,
            enter_initialization_mode: self.enter_initialization_mode?,
            exit_initialization_mode: self.exit_initialization_mode?,
            set_real: self.set_real?,
            set_integer: self.set_integer?,
            set_boolean: self.set_boolean?,
            get_real: self.get_real?,
            get_integer: self.get_integer?,
            get_boolean: self.get_boolean?,
            do_step: self.do_step?,
        })
    }
}

/// [`Api`] with every function present: what the runner calls.
#[derive(Clone, Copy)]
pub struct Functions {
    pub reset: Component,
    pub setup_experiment: SetupExperiment,
    pub enter_initialization_mode: Component,
    pub exit_initialization_mode: Component,
    pub set_real: SetReal,
    pub set_integer: SetInteger,
    pub set_boolean: SetInteger,
    pub get_real: GetReal,
    pub get_integer: GetInteger,
    pub get_boolean: GetInteger,
    pub do_step: DoStep,
}
