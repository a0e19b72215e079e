#!/usr/bin/env bash
# Builds both FMUs (Cargo profile "fmu": release without debug info) and writes
# dist/PneumaticActuator.fmu and dist/DualModeController.fmu (packaging is done by the
# crates' own Rust binaries).
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --profile fmu --locked -p plant-fmu -p controller-fmu
target/fmu/pack-pneumatic-actuator target/fmu/libplant_fmu.so dist
target/fmu/pack-dual-mode-controller target/fmu/libcontroller_fmu.so dist
