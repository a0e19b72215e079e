#!/usr/bin/env bash
# Builds both FMUs and writes the FMI 2.0 pair PneumaticActuator.fmu and
# DualModeController.fmu, and the FMI 3.0 pair fmi3/PneumaticActuator.fmu and
# fmi3/DualModeController.fmu (packaging is done by the crates' own Rust binaries, which
# read each library's platform and needs from its headers and write them into
# documentation/index.html; one library serves both standards, so each pair holds the same
# binaries), then the pair as one system with EXP12's values: PneumaticPositioning.ssp
# (SSP 1.0), fmi3/PneumaticPositioning.ssp (the same system on the FMI 3.0 pair) and
# PneumaticPositioning.fmu (fmpy container), by scripts/build-system.py.
#
#   scripts/build-fmus.sh                 the fast native pair in dist/: binaries/linux64 only,
#                                         linked against this machine's glibc (scripts/run)
#   scripts/build-fmus.sh --all-platforms [--out DIR]
#                                         the release pair in DIR (default dist/): linux64 for
#                                         glibc 2.17 or later and win64 in each .fmu; installs
#                                         what the cross builds need on a fresh machine
#                                         (scripts/platform-cargo.sh --install)
#
# Both use the Cargo profile "fmu" (release without debug info).
set -euo pipefail
cd "$(dirname "$0")/.."
all_platforms=false
out=dist
while [ $# -gt 0 ]; do
  case "$1" in
    --all-platforms) all_platforms=true ;;
    --out) out="$2"; shift ;;
    *) echo "usage: $0 [--all-platforms [--out DIR]]" >&2; exit 2 ;;
  esac
  shift
done

# generationDateAndTime of both model descriptions: the commit time of their sources
# (scripts/source-date-epoch), so a build of one commit is byte-identical whenever it runs;
# a given SOURCE_DATE_EPOCH wins, and without git and without it the descriptions carry no date.
if [[ -z "${SOURCE_DATE_EPOCH:-}" ]] && commit_time="$(bash scripts/source-date-epoch)"; then
    export SOURCE_DATE_EPOCH="$commit_time"
fi

# The shared libraries (crates pneumatic-actuator and dual-mode-controller, whose build
# scripts fix the GUIDs) and the packers (binaries of the model crates).
libraries=(-p pneumatic-actuator -p dual-mode-controller)
cargo build --profile fmu --locked "${libraries[@]}" -p plant-fmu -p controller-fmu
if $all_platforms; then
  bash scripts/platform-cargo.sh --install
  bash scripts/platform-cargo.sh linux64 build --profile fmu --locked "${libraries[@]}"
  bash scripts/platform-cargo.sh win64 build --profile fmu --locked "${libraries[@]}"
  linux=target/x86_64-unknown-linux-gnu/fmu
  win=target/win64/x86_64-pc-windows-gnu/fmu
  plant=("$linux/libpneumatic_actuator.so" "$win/pneumatic_actuator.dll")
  controller=("$linux/libdual_mode_controller.so" "$win/dual_mode_controller.dll")
else
  plant=(target/fmu/libpneumatic_actuator.so)
  controller=(target/fmu/libdual_mode_controller.so)
fi
for version in 2 3; do
  dir="$out"; [ "$version" = 3 ] && dir="$out/fmi3"
  target/fmu/pack-pneumatic-actuator --fmi-version "$version" "${plant[@]}" "$dir"
  target/fmu/pack-dual-mode-controller --fmi-version "$version" "${controller[@]}" "$dir"
done
bash scripts/ensure-venv.sh
COSIM_PLANT_FMU="$out/PneumaticActuator.fmu" COSIM_CONTROLLER_FMU="$out/DualModeController.fmu" \
  .venv/bin/python scripts/build-system.py --ssp "$out/PneumaticPositioning.ssp" \
  --container "$out/PneumaticPositioning.fmu"
