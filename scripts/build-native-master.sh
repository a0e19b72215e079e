#!/usr/bin/env bash
# Builds the native master (native-master/: the cdylib pneumatic_fmu.masters.native loads with
# ctypes to run whole sweep runs without Python per step) into DIR/native/linux64/:
#
#   scripts/build-native-master.sh                  this machine's build (Cargo profile "fmu"),
#                                                   into dist/ (the checkout's package finds it there)
#   scripts/build-native-master.sh --all-platforms [--out DIR]
#                                                   linux64 for glibc 2.17 or later, linked by zig cc
#                                                   through cargo-zigbuild as the FMUs' .so
#                                                   (scripts/platform-cargo.sh), for the wheel
#
# Only x86_64 Linux gets a native master; elsewhere the package runs sweeps on fmpy.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
all_platforms=false
out=dist
while [ $# -gt 0 ]; do
  case "$1" in
    --all-platforms) all_platforms=true ;;
    --out) out="$2"; shift ;;
    *) echo "usage: $0 [--all-platforms] [--out DIR]" >&2; exit 2 ;;
  esac
  shift
done
if $all_platforms; then
  bash scripts/platform-cargo.sh --install
  bash scripts/platform-cargo.sh linux64 build --profile fmu --locked -p native-master
  built=target/x86_64-unknown-linux-gnu/fmu/libnative_master.so
else
  cargo build --profile fmu --locked -p native-master
  built=target/fmu/libnative_master.so
fi
mkdir -p "$out/native/linux64"
# copied, then renamed: a process that has the old library loaded keeps its file
cp "$built" "$out/native/linux64/.libnative_master.so.$$"
mv "$out/native/linux64/.libnative_master.so.$$" "$out/native/linux64/libnative_master.so"
echo "wrote $out/native/linux64/libnative_master.so"
