// `-z nodelete` keeps the library mapped after dlclose: fmpy and FMIL unload the FMU on
// free, and Rust's thread-local destructors must never point into unmapped code.
fn main() {
    println!("cargo:rustc-cdylib-link-arg=-Wl,-z,nodelete");
}
