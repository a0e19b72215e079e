"""The PneumaticActuator and DualModeController FMUs (FMI 2.0 and FMI 3.0 Co-Simulation;
binaries for x86-64 Linux with glibc 2.17 or later and x86-64 Windows), their co-simulation
masters and the thesis scenarios, as installed by ``pip install pneumatic-fmu`` (or ``pip
install -e .`` in the checkout, which scripts/ensure-venv.sh does for .venv).

    >>> from pneumatic_fmu import fmu_path, run
    >>> fmu_path("PneumaticActuator")            # the installed .fmu, for any FMI importer
    >>> fmu_path("PneumaticActuator", fmi_version=3)   # the FMI 3.0 one
    >>> result, metrics = run("EXP12")           # the thesis's EXP12 co-simulated with fmpy

Subpackages, in layers (a module imports only from its own subpackage or a lower layer):

0. :mod:`pneumatic_fmu.core` - scenarios, model descriptions, coupling, results, metrics, paths;
1. :mod:`pneumatic_fmu.masters` - the master interface and its fmpy, libcosim and ecos masters;
2. :mod:`pneumatic_fmu.systems` (SSP package, container FMU), :mod:`pneumatic_fmu.studies`
   (reproduction, precision, sensitivity, step scan, sweeps, maps, calibration, the
   generated documents), :mod:`pneumatic_fmu.tuning` (chapter 4's design method for another
   plant) and :mod:`pneumatic_fmu.platforms` (the checkout's platform-test harness);
3. :mod:`pneumatic_fmu.cli` - the ``pneumatic-fmu`` command, one subcommand per feature.
"""

from __future__ import annotations

from pathlib import Path

from .core import paths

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
    :class:`pneumatic_fmu.core.scenarios.Scenario`) with ``master`` ("fmpy", or "libcosim"
    / "ecos" with the extras of those names installed); returns ``(Result, Metrics)``.
    ``options`` are those of :func:`pneumatic_fmu.masters.runner.run`: ``step``,
    ``overrides`` (parameter name -> value), ``plant_path``, ``controller_path``, ...
    """
    from .masters import runner

    return runner.run(case, master=master, **options)
