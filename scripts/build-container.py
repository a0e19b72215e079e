#!/usr/bin/env python3
"""Write dist/PneumaticPositioning.fmu: the plant and controller FMUs of dist/ combined into one
FMI 2.0 co-simulation FMU with fmpy's container (fmpy.container_fmu), wired as the
co-simulation masters wire them, with a scenario's values as start values.

    .venv/bin/python scripts/build-container.py [--case EXP12] [--out dist/PneumaticPositioning.fmu]

Interface and coupling: scripts/cosim/container.py and docs/cosimulation.md.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from cosim import container, paths, scenarios  # noqa: E402
from cosim.coupling import prepare_closed_loop  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--case", default="EXP12", help="closed-loop scenario whose values become the start values")
    ap.add_argument("--out", type=Path, default=paths.DIST / paths.CONTAINER_NAME)
    args = ap.parse_args(argv)
    scn = scenarios.get(args.case)
    if scn.kind != "closed_loop":
        ap.error(f"{scn.id} is an open-loop case; the container holds the closed loop")
    path = container.build(prepare_closed_loop(scn), args.out)
    print(f"wrote {path} ({scn.id})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
