"""Repository paths and the FMU build step."""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
DIST = REPO / "dist"
OUT = REPO / "out"
DOCS = REPO / "docs"
SCENARIOS = REPO / "scenarios"
BUILD_SCRIPT = REPO / "scripts" / "build-fmus.sh"

PLANT_FMU_NAME = "PneumaticActuator.fmu"
CONTROLLER_FMU_NAME = "DualModeController.fmu"
# the FMI 3.0 pair sits in this folder beside the FMI 2.0 one (scripts/build-fmus.sh)
FMI3_DIR = "fmi3"
# the pair as one system, written by scripts/build-system.py
SYSTEM_NAME = "PneumaticPositioning"
SSP_NAME = f"{SYSTEM_NAME}.ssp"
CONTAINER_NAME = f"{SYSTEM_NAME}.fmu"

# Installed from the wheel (pyproject.toml), this package is pneumatic_fmu.cosim: the FMUs and
# the scenarios are package data of pneumatic_fmu, outputs go below the working directory,
# and there is nothing to build (REPO is the installed package: no Rust sources, no
# scripts/build-fmus.sh in it).
INSTALLED = __package__ != "cosim"
if INSTALLED:
    REPO = Path(__file__).resolve().parents[1]
    DIST = REPO / "fmus"
    SCENARIOS = REPO / "scenarios"
    BUILD_SCRIPT = REPO / "scripts" / "build-fmus.sh"
    OUT = Path("out")
    DOCS = Path("docs")

# Rust sources whose modification makes the packed FMUs stale.
RUST_SOURCE_DIRS = ("fmu", "modelDescription", "plant-fmu", "controller-fmu")


def in_version(path: Path, fmi_version: int) -> Path:
    """The FMU of FMI version ``fmi_version`` (2 or 3) beside the FMI 2.0 one at ``path``."""
    if fmi_version not in (2, 3):
        raise ValueError(f"fmi_version must be 2 or 3, got {fmi_version!r}")
    return path if fmi_version == 2 else path.parent / FMI3_DIR / path.name


def plant_fmu(fmi_version: int = 2) -> Path:
    """Path of the plant FMU (environment variable COSIM_PLANT_FMU overrides the FMI 2.0 one;
    the FMI 3.0 one is in the ``fmi3`` folder beside it)."""
    return in_version(Path(os.environ.get("COSIM_PLANT_FMU", DIST / PLANT_FMU_NAME)), fmi_version)


def controller_fmu(fmi_version: int = 2) -> Path:
    """Path of the controller FMU (environment variable COSIM_CONTROLLER_FMU overrides the
    FMI 2.0 one; the FMI 3.0 one is in the ``fmi3`` folder beside it)."""
    return in_version(Path(os.environ.get("COSIM_CONTROLLER_FMU", DIST / CONTROLLER_FMU_NAME)), fmi_version)


def sources_commit_time() -> int | None:
    """The commit time (s since 1970) of the FMUs' sources, as scripts/build-fmus.sh writes it
    into generationDateAndTime; None outside a git checkout."""
    proc = subprocess.run(["bash", str(REPO / "scripts" / "source-date-epoch")], capture_output=True, text=True)
    return int(proc.stdout) if proc.returncode == 0 and proc.stdout.strip() else None


def _newest_source_mtime() -> float:
    newest = 0.0
    candidates = [REPO / "Cargo.toml", REPO / "Cargo.lock", REPO / "LICENSE-MIT", REPO / "LICENSE-APACHE"]
    for d in RUST_SOURCE_DIRS:
        root = REPO / d
        if root.is_dir():
            candidates.extend(p for p in root.rglob("*") if p.is_file())
    for p in candidates:
        try:
            newest = max(newest, p.stat().st_mtime)
        except OSError:
            pass
    return newest


def fmus_stale() -> bool:
    """True if a packed FMU is missing or older than the newest Rust source file."""
    fmus = [f(v) for f in (plant_fmu, controller_fmu) for v in (2, 3)]
    if not all(p.is_file() for p in fmus):
        return True
    if "COSIM_PLANT_FMU" in os.environ or "COSIM_CONTROLLER_FMU" in os.environ:
        return False  # explicitly supplied FMUs are never rebuilt
    oldest_fmu = min(p.stat().st_mtime for p in fmus)
    return _newest_source_mtime() > oldest_fmu


def ensure_fmus(force: bool = False) -> None:
    """Build the FMUs with scripts/build-fmus.sh if they are missing or stale."""
    if not force and not fmus_stale():
        return
    if not BUILD_SCRIPT.is_file():
        missing = [str(p) for p in (plant_fmu(), controller_fmu()) if not p.is_file()]
        if missing:
            raise FileNotFoundError(
                f"FMUs missing ({', '.join(missing)}) and {BUILD_SCRIPT} does not exist yet"
            )
        return
    subprocess.run(["bash", str(BUILD_SCRIPT)], cwd=REPO, check=True)
