//! Computes the GUID of PneumaticActuator's model description from the declaration, so that the
//! library only compares it (fmu::build).
fn main() {
    fmu::build::library::<plant_fmu::PneumaticActuator>();
}
