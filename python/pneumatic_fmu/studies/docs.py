"""``scripts/maps stability|robustness|all``: regenerate docs/stability-map.md and
docs/robustness-map.md (sweeps of EXP12 on local Dask workers; data and plots in docs/maps/)."""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from . import paths


def write_doc(name: str, lines: list[str]) -> Path:
    """docs/``name`` from its lines."""
    out = paths.DOCS / name
    out.write_text("\n".join(lines))
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="scripts/maps", description=__doc__)
    ap.add_argument("which", choices=("stability", "robustness", "all"))
    ap.add_argument("--workers", type=int, default=len(os.sched_getaffinity(0)))
    ap.add_argument("--reuse", action="store_true", help="read the sweeps back from docs/maps/*.csv")
    args = ap.parse_args(argv)
    if args.which in ("stability", "all"):
        from .stability_map import write

        print(f"wrote {write(args.workers, args.reuse)}")
    if args.which in ("robustness", "all"):
        from .robustness_map import write

        print(f"wrote {write(args.workers, args.reuse)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
