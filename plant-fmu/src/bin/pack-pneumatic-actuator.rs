//! Writes PneumaticActuator.fmu: `pack-pneumatic-actuator <libplant_fmu.so> <out dir>`.
fn main() -> std::process::ExitCode {
    use fmu::FmuModel;
    fmu::model_description::package::pack_main(&plant_fmu::PneumaticActuator::model_info())
}
