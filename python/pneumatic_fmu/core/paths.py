"""Where the FMUs, the scenarios and the outputs are, and the FMU build step.

The package runs in one of two places, told apart by the files around it (not by how it
was imported):

* in a checkout (``python/pneumatic_fmu`` of the repository, installed editable into
  ``.venv`` by ``scripts/ensure-venv.sh``): the FMUs are built into ``dist/`` from the
  Rust crates beside it (:func:`ensure_fmus`), the scenarios are ``scenarios/``, the
  generated documents go to ``docs/``;
* installed from the wheel: the FMUs and the scenarios are package data of
  ``pneumatic_fmu``, nothing is built, documents go to ``./docs``.

Outputs (CSV, plots, gains) go to ``./out`` below the working directory in both.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1]
_ROOT = PACKAGE.parents[1]  # the repository's root if PACKAGE is its python/pneumatic_fmu
# the repository the package runs from, or None when it is installed from the wheel
CHECKOUT: Path | None = _ROOT if (_ROOT / "scripts" / "build-fmus.sh").is_file() else None
if CHECKOUT is not None:
    REPO = CHECKOUT
    DIST = REPO / "dist"
    SCENARIOS = REPO / "scenarios"
    DOCS = REPO / "docs"
else:
    REPO = PACKAGE
    DIST = PACKAGE / "fmus"
    SCENARIOS = PACKAGE / "scenarios"
    DOCS = Path("docs")
OUT = Path("out")
BUILD_SCRIPT = REPO / "scripts" / "build-fmus.sh"

PLANT_FMU_NAME = "PneumaticActuator.fmu"
CONTROLLER_FMU_NAME = "DualModeController.fmu"
# the FMI 3.0 pair sits in this folder beside the FMI 2.0 one (scripts/build-fmus.sh)
FMI3_DIR = "fmi3"
# the pair as one system, written by scripts/build-system.py
SYSTEM_NAME = "PneumaticPositioning"
SSP_NAME = f"{SYSTEM_NAME}.ssp"
CONTAINER_NAME = f"{SYSTEM_NAME}.fmu"

# Rust sources whose modification makes the packed FMUs stale.
RUST_SOURCE_DIRS = ("fmu", "modelDescription", "pneumatics", "plant-fmu", "controller-fmu")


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
    print(f"building the FMUs with {BUILD_SCRIPT.relative_to(REPO)}", file=sys.stderr)
    subprocess.run(["bash", str(BUILD_SCRIPT)], cwd=REPO, check=True)


def write_doc(name: str, lines: list[str]) -> Path:
    """The generated document ``docs/<name>`` from its lines."""
    out = DOCS / name
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text("\n".join(lines))
    return out
