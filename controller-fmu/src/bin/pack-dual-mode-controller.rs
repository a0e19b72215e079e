//! Writes DualModeController.fmu: `pack-dual-mode-controller <libcontroller_fmu.so | DualModeController.dll>... <out dir>`.
fn main() -> std::process::ExitCode {
    fmu::model_description::package::pack_main(&controller_fmu::fmu_description().info)
}
