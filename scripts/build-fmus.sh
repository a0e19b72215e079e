#!/usr/bin/env bash
# Builds both FMUs (Cargo profile "fmu": release without debug info) and writes
# dist/PneumaticActuator.fmu and dist/DualModeController.fmu (packaging is done by the
# crates' own Rust binaries), then the pair as one system with EXP12's values:
# dist/PneumaticPositioning.ssp (SSP 1.0) and dist/PneumaticPositioning.fmu (fmpy container).
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --profile fmu --locked -p plant-fmu -p controller-fmu
target/fmu/pack-pneumatic-actuator target/fmu/libplant_fmu.so dist
target/fmu/pack-dual-mode-controller target/fmu/libcontroller_fmu.so dist
bash scripts/ensure-venv.sh
.venv/bin/python scripts/build-system.py
