"""``pneumatic-fmu build-system`` (``scripts/build-system.py``): write the plant and controller
FMUs of dist/ as one system, wired as the co-simulation masters wire them, with a
closed-loop scenario's values:

* dist/PneumaticPositioning.ssp: an SSP 1.0 package (validated against the SSP 1.0 schemas
  fmpy ships before it is written; layout and SSP loaders: :mod:`pneumatic_fmu.systems.ssp`),
  and dist/fmi3/PneumaticPositioning.ssp, the same system on the FMI 3.0 pair;
* dist/PneumaticPositioning.fmu: one FMI 2.0 co-simulation FMU, fmpy's container FMU around
  the pair (interface and coupling: :mod:`pneumatic_fmu.systems.container`).

    pneumatic-fmu build-system [--case EXP12] [--ssp PATH] [--container PATH]

Both are byte-reproducible. scripts/build-fmus.sh runs this after packing the FMUs.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from pneumatic_fmu.core import paths, scenarios
from pneumatic_fmu.core.coupling import prepare_closed_loop
from . import container, ssp


def main(argv: list[str] | None = None, prog: str | None = None) -> int:
    ap = argparse.ArgumentParser(prog=prog, description=__doc__.split("\n\n")[0])
    # beside the FMUs in a checkout; installed from the wheel, not into the package
    where = paths.DIST if paths.CHECKOUT is not None else paths.OUT
    ap.add_argument("--case", default="EXP12", help="closed-loop scenario whose values the packages carry")
    ap.add_argument("--ssp", type=Path, default=where / paths.SSP_NAME,
                    help="SSP file to write; the FMI 3.0 variant goes into the fmi3 folder beside it")
    ap.add_argument("--container", type=Path, default=where / paths.CONTAINER_NAME,
                    help="container FMU to write")
    args = ap.parse_args(argv)
    scn = scenarios.get(args.case)
    if scn.kind != "closed_loop":
        ap.error(f"{scn.id} is an open-loop case; the packages hold the closed loop")
    loop = prepare_closed_loop(scn)
    schemas = " and ".join(ssp.SCHEMAS.values())
    path = ssp.build(loop, args.ssp)
    print(f"wrote {path} ({scn.id}; valid against fmpy's {schemas})")
    loop3 = prepare_closed_loop(scn, paths.plant_fmu(3), paths.controller_fmu(3))
    path3 = ssp.build(loop3, paths.in_version(args.ssp, 3))
    print(f"wrote {path3} ({scn.id}, the FMI 3.0 pair; valid against fmpy's {schemas})")
    print(f"wrote {container.build(loop, args.container)} ({scn.id})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
