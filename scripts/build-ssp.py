#!/usr/bin/env python3
"""Write dist/PneumaticPositioning.ssp: the plant and controller FMUs of dist/ as one SSP 1.0
system, wired as the co-simulation masters wire them, with a scenario's parameter values.

    .venv/bin/python scripts/build-ssp.py [--case EXP12] [--out dist/PneumaticPositioning.ssp]

The file is validated against the SSP 1.0 schema fmpy ships before it is written
(see scripts/cosim/ssp.py for the layout and what each SSP loader reads).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from cosim import paths, scenarios, ssp  # noqa: E402
from cosim.coupling import prepare_closed_loop  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--case", default="EXP12", help="closed-loop scenario whose values the SSP carries")
    ap.add_argument("--out", type=Path, default=paths.DIST / paths.SSP_NAME)
    args = ap.parse_args(argv)
    scn = scenarios.get(args.case)
    if scn.kind != "closed_loop":
        ap.error(f"{scn.id} is an open-loop case; an SSP holds the closed loop")
    path = ssp.build(prepare_closed_loop(scn), args.out)
    print(f"wrote {path} ({scn.id}, valid against fmpy's {ssp.SCHEMAS['ssd']} and {ssp.SCHEMAS['ssv']})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
