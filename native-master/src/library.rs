//! An FMU's shared library opened with `dlopen` and its functions found with `dlsym`.

use std::ffi::{CStr, CString};
use std::os::raw::{c_char, c_int, c_void};
use std::path::Path;

use crate::api::Api;

extern "C" {
    fn dlopen(filename: *const c_char, flags: c_int) -> *mut c_void;
    fn dlsym(handle: *mut c_void, symbol: *const c_char) -> *mut c_void;
    fn dlerror() -> *const c_char;
}
const RTLD_NOW: c_int = 2;

/// A loaded library; it stays loaded for the life of the process (FMU instances may outlive
/// any value that owns it).
pub struct Library {
    handle: *mut c_void,
}

impl Library {
    pub fn open(path: &Path) -> Result<Library, String> {
        let name = CString::new(path.as_os_str().as_encoded_bytes()).map_err(|e| e.to_string())?;
        // SAFETY: a NUL-terminated path; RTLD_NOW resolves everything now.
        let handle = unsafe { dlopen(name.as_ptr(), RTLD_NOW) };
        if handle.is_null() {
            // SAFETY: dlerror returns NULL or a NUL-terminated message.
            let why = unsafe { dlerror() };
            let why = if why.is_null() { "unknown".into() } else { unsafe { CStr::from_ptr(why) }.to_string_lossy() };
            return Err(format!("dlopen {}: {why}", path.display()));
        }
        Ok(Library { handle })
    }

    /// The address of `name` (without a NUL), or null.
    pub fn symbol(&self, name: &str) -> *const c_void {
        let Ok(name) = CString::new(name.trim_end_matches('\0')) else { return std::ptr::null() };
        // SAFETY: a handle from dlopen and a NUL-terminated name.
        unsafe { dlsym(self.handle, name.as_ptr()) }
    }

    /// The master's function table of this FMU, or which function is missing.
    pub fn api(&self) -> Result<Api, String> {
        let mut missing = None;
        // SAFETY: the symbols of an FMI 2.0 binary have the standard's signatures.
        let api = unsafe {
            Api::from_symbols(|name| {
                let p = self.symbol(name);
                if p.is_null() {
                    missing = Some(name.trim_end_matches('\0').to_string());
                }
                p as *const c_char
            })
        };
        api.ok_or_else(|| format!("{} is not exported", missing.unwrap_or_default()))
    }
}
