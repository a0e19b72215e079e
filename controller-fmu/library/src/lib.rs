//! The DualModeController shared library: the FMI functions of [`controller_fmu::DualModeController`] under the
//! names an importer resolves, with the GUID the build script computed.
fmu::export_symbols!(controller_fmu::DualModeController, include!(concat!(env!("OUT_DIR"), "/tokens.rs")));
