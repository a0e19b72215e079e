// Linker arguments for an FMU's cdylib, shared by the FMU crates' build scripts
// (`include!`d by plant-fmu/build.rs and controller-fmu/build.rs).
//
// ELF: `-z nodelete` keeps the library mapped after dlclose: fmpy and FMIL unload the FMU
// on free, and Rust's thread-local destructors must never point into unmapped code.
// PE (win64) has no such flag and MinGW's ld rejects it; there Rust's std registers its
// thread-local destructors through the loader's TLS callbacks, which run before
// FreeLibrary unmaps the DLL.
fn main() {
    let target_os = std::env::var("CARGO_CFG_TARGET_OS").unwrap_or_default();
    if matches!(target_os.as_str(), "linux" | "android" | "freebsd" | "netbsd" | "openbsd" | "dragonfly") {
        println!("cargo:rustc-cdylib-link-arg=-Wl,-z,nodelete");
    }
}
