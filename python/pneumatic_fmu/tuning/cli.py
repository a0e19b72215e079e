"""``pneumatic-fmu tune PLANT.fmu [--scheme 4] [--param NAME=VALUE]... [--out FILE.toml] [--report DIR]``
(``scripts/tune``, ``pneumatic-tune``)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from pneumatic_fmu.core import paths
from pneumatic_fmu.core.coupling import parse_params
from . import report
from .design import DesignError
from .identify import IdentificationError
from .plant import PlantError
from .tune import Options, TuneError, tune


def _progress_factory(enabled: bool):
    from tqdm import tqdm

    def bar(desc: str, total: int):
        return tqdm(total=total, desc=desc, file=sys.stderr, disable=not enabled, leave=True,
                    dynamic_ncols=True)

    return bar


def main(argv: list[str] | None = None, prog: str | None = None) -> int:
    ap = argparse.ArgumentParser(
        prog=prog,
        description="Identify a plant FMU through its coupling interface (valve1/2.toExhaust in; piston.x, "
        "piston.v, chamber1/2.p out) as chapter 4 of the thesis does, propose DualModeController gains, "
        "verify them in closed-loop co-simulation and refine them if needed.")
    ap.add_argument("plant", type=Path, help="plant FMU (FMI 2.0 Co-Simulation)")
    ap.add_argument("--scheme", type=int, choices=(4,), default=None,
                    help="4: identify scheme 4's internal model (scheme4.model.*, scheme4.valve.*) and verify "
                    "it; default: the gains of schemes 1-3 (chapter 4)")
    ap.add_argument("--param", action="append", default=[], metavar="NAME=VALUE",
                    help="plant parameter for every test and the verification (repeatable)")
    ap.add_argument("--out", type=Path, default=None,
                    help="TOML of the gains and figures (default out/<plant>-gains.toml, "
                    "out/<plant>-scheme4.toml with --scheme 4)")
    ap.add_argument("--report", type=Path, default=None, metavar="DIR",
                    help="write figures and index.md to DIR (schemes 1-3)")
    ap.add_argument("--target", type=float, default=None,
                    help="target position of the verified step, m (default: the plant's start + 0.1 m)")
    ap.add_argument("--duration", type=float, default=3.0, help="length of the verified step, s (default 3)")
    ap.add_argument("--strokes", type=int, default=5,
                    help="reversal strokes of Table 4.1 (2-5, default 5)")
    ap.add_argument("--max-evaluations", type=int, default=30,
                    help="co-simulations the refinement may spend (default 30; 0: no refinement)")
    known = ap.add_mutually_exclusive_group()
    known.add_argument("--area", type=float, default=None,
                       help="piston area A_p, m^2, if known: reports the mass (only A_p/m is observable)")
    known.add_argument("--mass", type=float, default=None, help="moving mass, kg, if known: reports A_p")
    ap.add_argument("--controller", type=Path, default=None,
                    help="DualModeController FMU (default dist/DualModeController.fmu)")
    ap.add_argument("--no-progress", action="store_true", help="no progress bars")
    args = ap.parse_args(argv)

    if args.duration <= 0 or not (2 <= args.strokes <= 5) or args.max_evaluations < 0:
        ap.error("--duration must be > 0, --strokes in 2..5, --max-evaluations >= 0")
    for name, val in (("--area", args.area), ("--mass", args.mass)):
        if val is not None and not val > 0:
            ap.error(f"{name} must be > 0")
    try:
        params = parse_params(args.param)
    except ValueError as e:
        ap.error(str(e))
    if args.controller is None:
        paths.ensure_fmus()
    controller = args.controller or paths.controller_fmu()
    opts = Options(params=params, target=args.target, duration=args.duration,
                   strokes=args.strokes, area=args.area, mass=args.mass,
                   max_evaluations=args.max_evaluations)
    if args.scheme == 4:
        return _scheme4(ap, args, controller, opts)
    try:
        result = tune(args.plant, controller, opts, _progress_factory(not args.no_progress))
    except (PlantError, IdentificationError, DesignError, TuneError, KeyError, ValueError,
            FileNotFoundError) as e:
        msg = e.args[0] if isinstance(e, KeyError) and e.args else e
        print(f"{ap.prog}: {msg}", file=sys.stderr)
        return 2
    out = args.out or (paths.OUT / f"{args.plant.stem}-gains.toml")
    report.write_toml(result, out)
    print(report.summary(result))
    print(f"gains: {out}")
    if args.report is not None:
        index = report.write_report(result, args.report, out)
        print(f"report: {index}")
    return 0 if result.final.assessment.meets else 1


def _scheme4(ap: argparse.ArgumentParser, args: argparse.Namespace, controller: Path, opts: Options) -> int:
    from . import report4
    from .tune4 import tune4

    if args.report is not None:
        ap.error("--report is for schemes 1-3; --scheme 4 writes its figures to the TOML")
    try:
        result = tune4(args.plant, controller, opts, _progress_factory(not args.no_progress))
    except (PlantError, IdentificationError, TuneError, KeyError, ValueError, FileNotFoundError) as e:
        msg = e.args[0] if isinstance(e, KeyError) and e.args else e
        print(f"{ap.prog}: {msg}", file=sys.stderr)
        return 2
    out = args.out or (paths.OUT / f"{args.plant.stem}-scheme4.toml")
    report4.write_toml(result, out)
    print(report4.summary(result))
    print(f"scheme 4 model: {out}")
    return 0 if result.final.meets else 1


if __name__ == "__main__":
    sys.exit(main())
