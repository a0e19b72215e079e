#!/usr/bin/env bash
# Builds both FMUs in release mode and writes dist/PneumaticActuator.fmu and
# dist/DualModeController.fmu (packaging is done by the crates' own Rust binaries).
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --locked -p plant-fmu -p controller-fmu
target/release/pack-pneumatic-actuator target/release/libplant_fmu.so dist
target/release/pack-dual-mode-controller target/release/libcontroller_fmu.so dist
