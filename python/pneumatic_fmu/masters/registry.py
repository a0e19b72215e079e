"""The masters by name: :data:`MASTERS`, the one table of them, and a closed-loop run on a
fresh master named there."""

from __future__ import annotations

import sys
from functools import cache
from typing import Any, Callable

from pneumatic_fmu.core.coupling import prepare_closed_loop
from pneumatic_fmu.core.results import Result
from pneumatic_fmu.core.scenarios import Scenario
from .base import Master, simulate


def _fmpy(coupling: str, **options) -> Master:
    from .fmpy import FmpyMaster

    return FmpyMaster(coupling, **options)


def _require(library: str, master: str) -> None:
    """A master's co-simulation library, or an error saying how to install it (installed from
    the wheel, libcosimpy and ecospy are the extras "libcosim" and "ecos", pyproject.toml)."""
    import importlib.util

    if importlib.util.find_spec(library) is None:
        raise ModuleNotFoundError(
            f"the {master} master needs the Python package {library}: pip install "
            f"'pneumatic-fmu[{master}]' (installed from the wheel) or -r requirements.txt")


def _libcosim(coupling: str, **_options) -> Master:
    _require("libcosimpy", "libcosim")
    from .libcosim import LibcosimMaster

    return LibcosimMaster(coupling)


def _ecos(coupling: str, **_options) -> Master:
    _require("ecospy", "ecos")
    from .ecos import EcosMaster

    return EcosMaster(coupling)


@cache
def _native_notice(reason: str) -> None:
    print(f"native master unavailable ({reason}): running on fmpy", file=sys.stderr)


def available_master(name: str) -> str:
    """``name``, or "fmpy" for "native" where the native master's library is missing (it runs
    the same runs, slower), with a one-line notice once per process."""
    if name != "native":
        return name
    from . import native

    reason = native.unavailable_reason()
    if reason is None:
        return name
    _native_notice(reason)
    return "fmpy"


def _native(coupling: str, **options) -> Master:
    if available_master("native") != "native":
        return _fmpy(coupling, **options)
    from .native import NativeMaster

    return NativeMaster(coupling, **options)


# master name -> factory(coupling, **options); each imports its co-simulation library only
# when used. Options: echo_level (fmpy and native: the lowest FMU log status printed; the
# other masters take none and ignore it)
MASTERS: dict[str, Callable[[str], Master]] = {"fmpy": _fmpy, "native": _native, "libcosim": _libcosim,
                                               "ecos": _ecos}


def make_master(name: str, coupling: str = "jacobi", **options) -> Master:
    if name not in MASTERS:
        raise ValueError(f"master must be one of {tuple(MASTERS)}, got {name!r}")
    return MASTERS[name](coupling, **options)


def run_closed_loop(scn: Scenario, master: str = "fmpy", plant_path=None, controller_path=None,
                    step: float | None = None, coupling: str = "jacobi", feedback: str = "sensor",
                    overrides: dict[str, Any] | None = None,
                    progress: Callable[[float], None] | None = None) -> Result:
    """One closed-loop scenario (plant + controller) on a fresh master."""
    with make_master(master, coupling) as m:
        loop = prepare_closed_loop(scn, plant_path, controller_path, step, feedback, overrides)
        return simulate(m, loop, progress)
