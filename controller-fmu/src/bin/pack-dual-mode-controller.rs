//! Writes DualModeController.fmu: `pack-dual-mode-controller <libcontroller_fmu.so> <out dir>`.
fn main() -> std::process::ExitCode {
    use fmu::FmuModel;
    fmu::model_description::package::pack_main(&controller_fmu::DualModeController::model_info())
}
