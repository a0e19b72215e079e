"""The largest safe communication step: the closed loop against the step size.

A step is *safe* when each of EXP12 and EXP16-21 (the scheme-3 moves of Table 5.1 with the
best gains, 3 s records) stays within +-1 mm of its target over the final second. The
controller FMU warns through its logger when a master steps it with a longer step than the
largest safe one it documents (``LARGEST_SAFE_STEP`` in controller-fmu/src/fmi.rs), and its
documentation/index.html carries the table this module prints.

    pneumatic-fmu step-scan            # the documented grid, a Markdown table on stdout
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass

import numpy as np

from pneumatic_fmu.core import paths
from pneumatic_fmu.masters import runner

CASES = ("EXP12", "EXP16", "EXP17", "EXP18", "EXP19", "EXP20", "EXP21")
BAND = 1e-3  # m: the thesis's +-1 mm
FINAL_WINDOW = 1.0  # s: "settled" means inside the band over the last second of the record
STEPS = (0.5e-3, 1e-3, 2e-3, 2.5e-3, 3e-3, 3.5e-3, 3.6e-3, 4e-3, 5e-3, 10e-3)


@dataclass(frozen=True)
class CaseAtStep:
    case: str
    step: float
    max_error: float  # m, max |x_d - x| over the final second
    peak_to_peak: float  # m, over the final second
    classification: str

    @property
    def within_band(self) -> bool:
        return self.max_error <= BAND


def run(case: str, step: float, master: str = "fmpy") -> CaseAtStep:
    res, m = runner.run(case, master=master, step=step)
    target = res.meta["controller_params"]["target.x"]
    late = res.t >= res.t[-1] - FINAL_WINDOW - 1e-9
    return CaseAtStep(case, step, float(np.max(np.abs(res.x[late] - target))), float(np.ptp(res.x[late])),
                      m.classification)


def scan(steps=STEPS, cases=CASES, master: str = "fmpy") -> dict[float, list[CaseAtStep]]:
    return {h: [run(c, h, master) for c in cases] for h in steps}


def largest_safe(results: dict[float, list[CaseAtStep]]) -> float | None:
    """The largest step of the scan up to which every step keeps every case in the band."""
    safe = None
    for h in sorted(results):
        if not all(r.within_band for r in results[h]):
            break
        safe = h
    return safe


def table(results: dict[float, list[CaseAtStep]]) -> str:
    lines = ["| step | max \\|x_d - x\\|, final second | max peak-to-peak | within +-1 mm | settled (p-p < 1 mm) |",
             "|---|---|---|---|---|"]
    for h, rows in sorted(results.items()):
        inside = sum(r.within_band for r in rows)
        settled = sum(r.classification == "settled" for r in rows)
        lines.append(f"| {h * 1e3:g} ms | {max(r.max_error for r in rows) * 1e3:.2f} mm | "
                     f"{max(r.peak_to_peak for r in rows) * 1e3:.2f} mm | {inside} of {len(rows)} | "
                     f"{settled} of {len(rows)} |")
    return "\n".join(lines)


def main(argv: list[str] | None = None, prog: str | None = None) -> int:
    ap = argparse.ArgumentParser(prog=prog, description=__doc__.split("\n\n")[0])
    ap.add_argument("--master", choices=tuple(runner.MASTERS), default="fmpy")
    master = ap.parse_args(argv).master
    paths.ensure_fmus()
    results = scan(master=master)
    print(table(results))
    safe = largest_safe(results)
    print(f"\nlargest safe step of the grid: {'none' if safe is None else f'{safe * 1e3:g} ms'} (master {master})")
    return 0
