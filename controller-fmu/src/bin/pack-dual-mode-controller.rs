//! Writes DualModeController.fmu: `pack-dual-mode-controller <libdual_mode_controller.so | dual_mode_controller.dll>... <out dir>`.
fn main() -> std::process::ExitCode {
    fmu::model_description::package::pack_main(&controller_fmu::fmu_description().info)
}
