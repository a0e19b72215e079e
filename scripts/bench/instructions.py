"""Instructions per communication step under callgrind, checked against a committed baseline.

    .venv/bin/python scripts/bench/instructions.py            # check (scripts/test runs this)
    .venv/bin/python scripts/bench/instructions.py --update   # rewrite the baseline
    .venv/bin/python scripts/bench/instructions.py --annotate # also print where they go

Times differ threefold between the machines this project runs on; instruction counts do
not. floor-master (scripts/bench/floor.py: the minimal compiled master, both FMUs of dist/
loaded with dlopen) runs, under ``valgrind --tool=callgrind``, each case twice: for
``SHORT`` and for ``LONG`` communication steps. The difference of the two totals divided by
``LONG - SHORT`` is the cost of a step with every one-off cost (loading, instantiation,
initialisation, process start) cancelled: steps 1000-3000 of EXP12, its limit cycle.

Cases (scheme 3 defaults, 1 ms):
  coupled   EXP12 closed loop, both FMUs, Jacobi: the master's calls and both FMUs' work
  plant     the plant alone replaying EXP12's recorded valve commands
            (plant-fmu/benches/data/exp12_valves.txt; the same trajectory, bit for bit)

The check fails (exit status 1) when a case costs more than ``TOLERANCE`` over the baseline
``scripts/bench/instructions.toml``; it says so (without failing) when one costs more than
``TOLERANCE`` less, so that a saving can be locked in with ``--update``.
"""

from __future__ import annotations

import argparse
import re
import subprocess
import sys
import tempfile
import tomllib
from datetime import date
from pathlib import Path

import floor

BASELINE = Path(__file__).with_name("instructions.toml")
SHORT, LONG = 1000, 3000
TOLERANCE = 0.03
CASES = {"coupled": False, "plant": True}  # name -> plant alone


def total_instructions(args: list[str], out_file: Path, program: Path) -> int:
    subprocess.run(["valgrind", "--tool=callgrind", f"--callgrind-out-file={out_file}", str(program), *args],
                   capture_output=True, text=True, check=True)
    match = re.search(r"^(?:summary|totals):\s*(\d+)", out_file.read_text(), re.MULTILINE)
    if match is None:
        raise RuntimeError(f"no instruction total in {out_file}")
    return int(match.group(1))


def measure(program: Path, workdir: Path, annotate: bool = False) -> dict[str, float]:
    loop = floor.loop_of("EXP12")
    per_step = {}
    for name, plant_alone in CASES.items():
        totals = {}
        for steps in (SHORT, LONG):
            out = workdir / f"callgrind.{name}.{steps}"
            args = floor.arguments(loop, workdir / "fmus", steps=steps, runs=1, plant_alone=plant_alone)
            totals[steps] = total_instructions(args, out, program)
        per_step[name] = (totals[LONG] - totals[SHORT]) / (LONG - SHORT)
        if annotate:
            report = subprocess.run(["callgrind_annotate", "--inclusive=no", str(workdir / f"callgrind.{name}.{LONG}")],
                                    capture_output=True, text=True, check=True).stdout
            print(f"--- {name}, {LONG} steps (callgrind_annotate, self cost) ---")
            print("\n".join(report.splitlines()[:60]))
    return per_step


def read_baseline() -> dict[str, float]:
    data = tomllib.loads(BASELINE.read_text())
    return {name: float(data[name]["instructions_per_step"]) for name in CASES if name in data}


def write_baseline(per_step: dict[str, float]) -> None:
    lines = [
        "# Instructions per 1 ms communication step, EXP12 at the scheme 3 defaults, counted by",
        "# callgrind over steps 1000-3000 (scripts/bench/instructions.py, whose check fails when a",
        f"# case rises more than {TOLERANCE:.0%} above these). Regenerate after a deliberate change:",
        "#   .venv/bin/python scripts/bench/instructions.py --update",
        f"# Written {date.today().isoformat()}.",
    ]
    for name, value in per_step.items():
        lines += ["", f"[{name}]", f"instructions_per_step = {value:.1f}"]
    BASELINE.write_text("\n".join(lines) + "\n")


def check(per_step: dict[str, float], baseline: dict[str, float],
          tolerance: float = TOLERANCE) -> tuple[bool, list[str]]:
    """(failed, one line per case): a case fails when it costs more than ``tolerance`` over
    its baseline, or has no baseline; one more than ``tolerance`` below is reported (so the
    saving can be locked in with --update) without failing."""
    failed, lines = False, []
    for name, value in per_step.items():
        if name not in baseline:
            failed = True
            lines.append(f"{name}: {value:.1f} instructions per step: FAIL: no baseline in {BASELINE.name}")
            continue
        ratio = value / baseline[name]
        verdict = "ok"
        if ratio > 1 + tolerance:
            verdict, failed = f"FAIL: more than {tolerance:.0%} over the baseline", True
        elif ratio < 1 - tolerance:
            verdict = f"ok, and more than {tolerance:.0%} below the baseline: lock it in with --update"
        lines.append(f"{name}: {value:.1f} instructions per step, baseline {baseline[name]:.1f} "
                     f"({(ratio - 1) * 100:+.1f} %): {verdict}")
    return failed, lines


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--update", action="store_true", help="write the measured counts as the new baseline")
    ap.add_argument("--annotate", action="store_true", help="print callgrind_annotate's top functions per case")
    args = ap.parse_args()
    program = floor.build()
    with tempfile.TemporaryDirectory(prefix="instructions-") as tmp:
        per_step = measure(program, Path(tmp), args.annotate)
    if args.update:
        write_baseline(per_step)
        for name, value in per_step.items():
            print(f"{name}: {value:.1f} instructions per step (written to {BASELINE.name})")
        return 0
    failed, lines = check(per_step, read_baseline())
    print("\n".join(lines))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
