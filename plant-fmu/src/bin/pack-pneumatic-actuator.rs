//! Writes PneumaticActuator.fmu: `pack-pneumatic-actuator <libpneumatic_actuator.so | pneumatic_actuator.dll>... <out dir>`.
fn main() -> std::process::ExitCode {
    fmu::model_description::package::pack_main(&plant_fmu::fmu_description().info)
}
