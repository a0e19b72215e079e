//! Computes the GUID of DualModeController's model description from the declaration, so that the
//! library only compares it (fmu::build).
fn main() {
    fmu::build::library::<controller_fmu::DualModeController>();
}
