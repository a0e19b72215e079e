#!/usr/bin/env bash
# Runs cargo for one FMI 2.0 platform of the release build, with the toolchain that targets
# it from this Linux machine:
#
#   linux64  rustup's cargo + cargo-zigbuild, target x86_64-unknown-linux-gnu.2.17: zig cc
#            (the ziglang wheel of requirements.txt, in .venv) links against glibc 2.17's
#            symbol versions, so the .so loads on RHEL/CentOS 7 and everything newer.
#            Output: target/x86_64-unknown-linux-gnu/<profile>/
#   win64    Debian's rustc-web/cargo-web (Rust 1.96) and its std sources (rust-web-src):
#            std is built from source for x86_64-pc-windows-gnu (-Zbuild-std, with
#            panic_unwind so catch_unwind keeps working) and linked by MinGW-w64's gcc.
#            Debian's cargo is called by path: rustup's comes first on PATH and has no
#            Windows std to offer (rustup cannot download one here).
#            Output: target/win64/x86_64-pc-windows-gnu/<profile>/
#
#   scripts/platform-cargo.sh --install          install all of the above if missing
#   scripts/platform-cargo.sh PLATFORM build ARGS...   cargo build ARGS for PLATFORM
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
zigbuild_version=0.25.0
apt_packages=(rustc-web cargo-web rust-web-src gcc-mingw-w64-x86-64)

install() {
  local need=() p
  for p in "${apt_packages[@]}"; do dpkg -s "$p" >/dev/null 2>&1 || need+=("$p"); done
  if [ ${#need[@]} -gt 0 ]; then
    echo "platform-cargo: installing ${need[*]}" >&2
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${need[@]}" >/dev/null
  fi
  bash "$root/scripts/ensure-venv.sh"
  if [ "$(cargo zigbuild --version 2>/dev/null)" != "cargo-zigbuild $zigbuild_version" ]; then
    echo "platform-cargo: installing cargo-zigbuild $zigbuild_version" >&2
    cargo install --quiet --locked --version "$zigbuild_version" cargo-zigbuild
  fi
}

case "${1:-}" in
  --install)
    install
    ;;
  linux64)
    shift
    [ "${1:-}" = build ] || { echo "$0: only 'build' is supported" >&2; exit 2; }
    shift
    # cargo-zigbuild runs `python3 -m ziglang` when no zig is on PATH: the venv's python.
    PATH="$root/.venv/bin:$PATH" exec cargo zigbuild --target x86_64-unknown-linux-gnu.2.17 "$@"
    ;;
  win64)
    shift
    export RUSTC=/usr/bin/rustc RUSTC_BOOTSTRAP=1
    export CARGO_TARGET_X86_64_PC_WINDOWS_GNU_LINKER=x86_64-w64-mingw32-gcc
    exec /usr/bin/cargo "$@" --target x86_64-pc-windows-gnu -Zbuild-std=std,panic_unwind \
      --target-dir "${CARGO_TARGET_DIR:-$root/target/win64}"
    ;;
  *)
    echo "usage: $0 --install | linux64 build CARGO-ARGS... | win64 build CARGO-ARGS..." >&2
    exit 2
    ;;
esac
