//! Writes PneumaticActuator.fmu: `pack-pneumatic-actuator <libplant_fmu.so | PneumaticActuator.dll>... <out dir>`.
fn main() -> std::process::ExitCode {
    fmu::model_description::package::pack_main(&plant_fmu::fmu_description().info)
}
