//! For the build script of an FMU's shared library: the library crate depends on the
//! model's crate both as a dependency and as a build-dependency, so its build script can
//! evaluate the model's declaration on the build machine, write the model descriptions,
//! hash them and hand the tokens to the library as a constant. Instantiation then only
//! compares strings.
//!
//! ```ignore
//! // build.rs of the library crate
//! fn main() {
//!     fmu::build::library::<plant_fmu::PneumaticActuator>();
//! }
//! ```

use std::path::PathBuf;

use crate::{model_info, Description, FmuModel};

/// Writes `$OUT_DIR/tokens.rs` (a [`crate::Tokens`] expression for
/// [`export_symbols!`](crate::export_symbols)) and prints the linker arguments of an FMU's
/// shared library. Panics, failing the build, if the model's variable table is invalid (a
/// table `fmi2Instantiate` would refuse).
pub fn library<M: FmuModel>() {
    let description = Description::computed(model_info::<M>());
    if let Some(defect) = &description.defect {
        panic!("the variable table of {} is invalid: {defect}", M::ABOUT.model_identifier);
    }
    let out = PathBuf::from(std::env::var_os("OUT_DIR").expect("OUT_DIR is set for build scripts"));
    let tokens = format!(
        "fmu::Tokens {{ guid: {:?}, instantiation_token: {:?} }}\n",
        description.guid, description.instantiation_token
    );
    std::fs::write(out.join("tokens.rs"), tokens).expect("write tokens.rs into OUT_DIR");
    link_arguments();
    // The tokens change only with the model's crate, which is a build-dependency: cargo
    // rebuilds and reruns this script whenever it changes.
    println!("cargo:rerun-if-changed=build.rs");
}

/// ELF: `-z nodelete` keeps the library mapped after dlclose: fmpy and FMIL unload the FMU
/// on free, and Rust's thread-local destructors must never point into unmapped code.
/// PE (win64) has no such flag and MinGW's ld rejects it; there Rust's std registers its
/// thread-local destructors through the loader's TLS callbacks, which run before
/// FreeLibrary unmaps the DLL.
fn link_arguments() {
    let target_os = std::env::var("CARGO_CFG_TARGET_OS").unwrap_or_default();
    if matches!(target_os.as_str(), "linux" | "android" | "freebsd" | "netbsd" | "openbsd" | "dragonfly") {
        println!("cargo:rustc-cdylib-link-arg=-Wl,-z,nodelete");
    }
}
