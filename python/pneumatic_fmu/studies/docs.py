"""``pneumatic-fmu docs NAME...``: the one command that regenerates the generated documents of
``docs/`` (each from its study; ``all`` for every one, in the order below).

    pneumatic-fmu docs reproduction       docs/reproduction.md and docs/reproduction/*.png: every case
    pneumatic-fmu docs sensitivity        docs/sensitivity.md: EXP12 with each undetermined default halved, doubled
    pneumatic-fmu docs precision          docs/precision.md: scheme 3 against scheme 4
    pneumatic-fmu docs stability-map      docs/stability-map.md: sweeps of schemes 2 and 3 (--reuse: the CSVs of docs/maps/)
    pneumatic-fmu docs robustness-map     docs/robustness-map.md: Monte Carlo of EXP12 (--reuse: the CSV of docs/maps/)
    pneumatic-fmu docs calibration        docs/calibration.md from the records of ``pneumatic-fmu calibrate``
    pneumatic-fmu docs brake              docs/brake.md and its figures from the records of ``pneumatic-fmu brake``

The calibration's records come from its study (``pneumatic-fmu calibrate``, about 40 minutes),
the brake's from ``pneumatic-fmu brake`` (about 17 minutes); each writes its document from
them at its end as this command does.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path
from typing import Callable

from pneumatic_fmu.core import paths
from pneumatic_fmu.core.coupling import parse_params
from pneumatic_fmu.masters.registry import MASTERS


def _reproduction(args) -> Path:
    from .reproduction.report import write_report

    return write_report(master=args.master or "fmpy", step=args.step, overrides=parse_params(args.param) or None)


def _sensitivity(args) -> Path:
    from .sensitivity import write

    return write(master=args.master or "fmpy")


def _precision(args) -> Path:
    from .precision import write

    return write(master=args.master or "fmpy")


def _stability_map(args) -> Path:
    from .maps.stability import write

    return write(args.workers, args.reuse, args.master or "native")


def _robustness_map(args) -> Path:
    from .maps.robustness import write

    return write(args.workers, args.reuse, args.master or "native")


def _calibration(args) -> Path:
    from .calibration.report import write

    return write(paths.DOCS / "calibration", paths.DOCS / "calibration.md")


def _brake(args) -> Path:
    from .brake.report import write

    return write(paths.DOCS / "brake", paths.DOCS / "brake.md")


# document name -> its generator (each imports its study only when it runs)
DOCUMENTS: dict[str, Callable[[argparse.Namespace], Path]] = {
    "reproduction": _reproduction,
    "sensitivity": _sensitivity,
    "precision": _precision,
    "stability-map": _stability_map,
    "robustness-map": _robustness_map,
    "calibration": _calibration,
    "brake": _brake,
}


def main(argv: list[str] | None = None, prog: str | None = None) -> int:
    ap = argparse.ArgumentParser(prog=prog, description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("names", nargs="+", choices=(*DOCUMENTS, "all"), metavar="NAME",
                    help=f"{', '.join(DOCUMENTS)} or all")
    ap.add_argument("--master", choices=tuple(MASTERS), default=None,
                    help="the master (default: fmpy for reproduction, sensitivity and precision; native, "
                         "or fmpy where its library is missing, for the maps' sweeps)")
    ap.add_argument("--step", type=float, default=None, help="reproduction: communication step, s")
    ap.add_argument("--param", action="append", default=[], metavar="NAME=VALUE",
                    help="reproduction: a parameter override for every case (repeatable)")
    ap.add_argument("--workers", type=int, default=len(os.sched_getaffinity(0)),
                    help="the maps: local Dask worker processes (default: the CPUs this process may use)")
    ap.add_argument("--reuse", action="store_true", help="the maps: read the sweeps back from docs/maps/*.csv")
    args = ap.parse_args(argv)
    try:
        parse_params(args.param)
    except ValueError as e:
        ap.error(str(e))
    if args.workers < 1:
        ap.error("--workers must be at least 1")
    names = list(DOCUMENTS) if "all" in args.names else list(dict.fromkeys(args.names))
    paths.ensure_fmus()
    for name in names:
        print(f"wrote {DOCUMENTS[name](args)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
