"""The ``pneumatic-fmu`` command: one subcommand per feature, each the ``main`` of that
feature's own command-line module (imported only when it runs).

    pneumatic-fmu run EXP12                 co-simulate a scenario, check it against the thesis
    pneumatic-fmu tune PLANT.fmu            gains for another plant (chapter 4's method)
    pneumatic-fmu sweep EXP12 --grid ...    grids and Monte Carlo samples on Dask
    pneumatic-fmu calibrate                 the calibration study of docs/calibration.md
    pneumatic-fmu brake                     the friction-brake study of docs/brake.md
    pneumatic-fmu docs NAME...              regenerate the generated documents of docs/
    pneumatic-fmu step-scan                 the largest safe communication step
    pneumatic-fmu build-system              the pair as an SSP package and as one container FMU
    pneumatic-fmu COMMAND --help            a command's options

``pneumatic-run``, ``pneumatic-tune`` and ``pneumatic-sweep`` are ``pneumatic-fmu run``,
``tune`` and ``sweep`` under their earlier names.
"""

from __future__ import annotations

import importlib
import sys
from pathlib import Path

# command -> (module whose main(argv, prog) runs it, what it does)
COMMANDS: dict[str, tuple[str, str]] = {
    "run": ("pneumatic_fmu.studies.reproduction.cli", "co-simulate scenarios; CSV, plot, metrics, checks"),
    "tune": ("pneumatic_fmu.tuning.cli", "propose and verify controller gains for a plant FMU"),
    "sweep": ("pneumatic_fmu.studies.sweep.cli", "grids and Monte Carlo samples of a scenario on Dask"),
    "calibrate": ("pneumatic_fmu.studies.calibration.cli", "the calibration study (docs/calibration.md)"),
    "brake": ("pneumatic_fmu.studies.brake.cli", "the friction-brake study of section 5.7 (docs/brake.md)"),
    "docs": ("pneumatic_fmu.studies.docs", "regenerate the generated documents of docs/"),
    "step-scan": ("pneumatic_fmu.studies.step_scan", "the closed loop against the communication step"),
    "build-system": ("pneumatic_fmu.systems.cli", "the pair as an SSP package and a container FMU"),
}


def run_command(name: str, argv: list[str], prog: str) -> int:
    return importlib.import_module(COMMANDS[name][0]).main(argv, prog)


def _usage(prog: str) -> str:
    width = max(map(len, COMMANDS))
    rows = "\n".join(f"  {name:{width}}  {what}" for name, (_, what) in COMMANDS.items())
    return (f"usage: {prog} COMMAND [OPTION]...\n\nThe PneumaticActuator and DualModeController FMUs: "
            f"co-simulation, studies and tuning.\n\ncommands:\n{rows}\n\n"
            f"'{prog} COMMAND --help' shows a command's options.")


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    prog = Path(sys.argv[0]).name if sys.argv and sys.argv[0] else "pneumatic-fmu"
    if prog in ("__main__.py", "-c"):  # python -m pneumatic_fmu
        prog = "pneumatic-fmu"
    if not argv or argv[0] in ("-h", "--help"):
        print(_usage(prog))
        return 0 if argv else 2
    if argv[0] in ("-V", "--version"):
        from pneumatic_fmu import __version__

        print(f"{prog} {__version__}")
        return 0
    if argv[0] not in COMMANDS:
        print(f"{_usage(prog)}\n\n{prog}: unknown command {argv[0]!r}", file=sys.stderr)
        return 2
    return run_command(argv[0], argv[1:], f"{prog} {argv[0]}")


def _alias(name: str) -> int:
    return run_command(name, sys.argv[1:], Path(sys.argv[0]).name)


def run() -> int:
    """``pneumatic-run``: ``pneumatic-fmu run``."""
    return _alias("run")


def tune() -> int:
    """``pneumatic-tune``: ``pneumatic-fmu tune``."""
    return _alias("tune")


def sweep() -> int:
    """``pneumatic-sweep``: ``pneumatic-fmu sweep``."""
    return _alias("sweep")


if __name__ == "__main__":
    sys.exit(main())
