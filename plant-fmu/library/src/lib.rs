//! The PneumaticActuator shared library: the FMI functions of [`plant_fmu::PneumaticActuator`] under the
//! names an importer resolves, with the GUID the build script computed.
fmu::export_symbols!(plant_fmu::PneumaticActuator, include!(concat!(env!("OUT_DIR"), "/tokens.rs")));
