"""The PneumaticActuator and DualModeController FMUs (FMI 2.0 and FMI 3.0 Co-Simulation;
binaries for x86-64 Linux with glibc 2.17 or later and x86-64 Windows), their co-simulation
masters and the thesis scenarios, as installed by ``pip install pneumatic-fmu``.

    >>> from pneumatic_fmu import fmu_path, run
    >>> fmu_path("PneumaticActuator")            # the installed .fmu, for any FMI importer
    >>> fmu_path("PneumaticActuator", fmi_version=3)   # the FMI 3.0 one
    >>> result, metrics = run("EXP12")           # the thesis's EXP12 co-simulated with fmpy

Subpackages (the checkout's ``scripts/cosim`` and ``scripts/tuning``, mapped in when the
wheel is built): :mod:`pneumatic_fmu.cosim` (masters, scenarios, metrics, plots; the
``pneumatic-run`` command) and :mod:`pneumatic_fmu.tuning` (chapter 4's design method for
another plant; ``pneumatic-tune``).
"""

from __future__ import annotations

from pathlib import Path

from .cosim import paths

__all__ = ["fmu_path", "run", "__version__"]

try:
    from importlib.metadata import PackageNotFoundError, version

    __version__ = version("pneumatic-fmu")
except PackageNotFoundError:  # imported from a build tree, not installed
    __version__ = "unknown"

# name without ".fmu" -> file in paths.DIST
_FMUS = {Path(f).stem: f for f in (paths.PLANT_FMU_NAME, paths.CONTROLLER_FMU_NAME)}


def fmu_path(name: str, fmi_version: int = 2) -> Path:
    """Path of an installed .fmu: ``"PneumaticActuator"`` (the plant) or
    ``"DualModeController"``, as FMI 2.0 (``fmi_version=2``, the default) or FMI 3.0
    (``fmi_version=3``) Co-Simulation FMU; both run the same model."""
    try:
        path = paths.in_version(paths.DIST / _FMUS[name], fmi_version)
    except KeyError:
        raise ValueError(f"no FMU named {name!r}; this package has {', '.join(_FMUS)}") from None
    if not path.is_file():
        raise FileNotFoundError(f"{path} is missing: reinstall pneumatic-fmu")
    return path


def run(case, master: str = "fmpy", **options):
    """Co-simulate a scenario (an id such as ``"EXP12"`` or a
    :class:`pneumatic_fmu.cosim.scenarios.Scenario`) with ``master`` ("fmpy", or "libcosim"
    / "ecos" with the extras of those names installed); returns ``(Result, Metrics)``.
    ``options`` are those of :func:`pneumatic_fmu.cosim.runner.run`: ``step``,
    ``overrides`` (parameter name -> value), ``plant_path``, ``controller_path``, ...
    """
    from .cosim import runner

    return runner.run(case, master=master, **options)
