"""Record the valve commands of a coupled EXP12 run for the open-loop replays of the plant
benchmarks (plant-fmu/benches/) and the accuracy study.

    .venv/bin/python scripts/bench/record_exp12.py [--master fmpy|libcosim]
    .venv/bin/python scripts/bench/record_exp12.py --case EXP24   # valves only, exp24_valves.txt

Runs EXP12 (scenarios/table_5_1.toml: 30 -> 130 mm, scheme 3, 3 s) through the pneumatic_fmu
package at a 1 ms communication step with the plant FMU's default solver.tolerance and
writes
* plant-fmu/benches/data/exp12_valves.txt: one line per communication step k
  (t = k * 1 ms), "v1 v2", the plant inputs valve1.toExhaust / valve2.toExhaust applied
  over [k h, (k+1) h) (0 = supply, 1 = exhaust);
* controller-fmu/benches/data/exp12_inputs.txt: one line per step k, "x v p1 p2 c1 c2",
  the controller's inputs for doStep(k h, h) (the plant's sensor.* outputs at k h) and
  its valve outputs after that step.

With ``--case ID`` another closed-loop scenario is recorded the same way, its valve commands
only, into plant-fmu/benches/data/<id>_valves.txt (the braked EXP24 for the brake-on bench
and allocation test).
"""

from __future__ import annotations

import argparse
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]

from pneumatic_fmu.core import paths
from pneumatic_fmu.masters import runner

OUT = REPO / "plant-fmu" / "benches" / "data" / "exp12_valves.txt"
CTRL_OUT = REPO / "controller-fmu" / "benches" / "data" / "exp12_inputs.txt"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--master", default="fmpy", choices=tuple(runner.MASTERS))
    ap.add_argument("--case", default="EXP12")
    ap.add_argument("--out", type=Path, default=None)
    args = ap.parse_args()
    if args.out is None:
        args.out = OUT if args.case == "EXP12" else OUT.with_name(f"{args.case.lower()}_valves.txt")
    paths.ensure_fmus()
    res, metrics = runner.run(args.case, master=args.master, step=1e-3)
    t = res.t
    v1 = res.get("valve1.toExhaust")
    v2 = res.get("valve2.toExhaust")
    if v1 is None or v2 is None:
        raise SystemExit("the result has no plant valve input columns")
    h = 1e-3
    lines = []
    for k, (tk, a, b) in enumerate(zip(t, v1, v2)):
        if abs(tk - k * h) > 1e-9:
            raise SystemExit(f"row {k} is at t = {tk}, expected {k * h}")
        if k == len(t) - 1:
            break  # the last row is the end time; nothing is applied after it
        lines.append(f"{int(bool(a))} {int(bool(b))}")
    header = [
        f"# {args.case} valve commands (plant inputs valve1.toExhaust valve2.toExhaust), one line per",
        "# 1 ms communication step k, applied over [k ms, (k+1) ms). Recorded from a coupled",
        f"# run ({args.master} master, Jacobi, sensor feedback, plant default solver.tolerance)",
        "# by scripts/bench/record_exp12.py. Final x of that run: "
        f"{float(res.x[-1]):.9f} m; switches: {sum(1 for i in range(1, len(lines)) if lines[i] != lines[i-1])}.",
    ]
    if res.meta.get("plant_params") and args.case != "EXP12":
        header.append("# Plant parameters of that run (scenario overrides): " + ", ".join(
            f"{k} = {v:g}" for k, v in sorted(runner.get(args.case).plant.items())) + ".")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text("\n".join(header + lines) + "\n")
    print(f"wrote {args.out}: {len(lines)} steps; final x = {float(res.x[-1]) * 1e3:.4f} mm")
    if args.case != "EXP12":
        return

    cols = [res.get(n) for n in ("sensor.x", "sensor.v", "sensor.p1", "sensor.p2")]
    c1 = res.get("controller.valve1.toExhaust")
    c2 = res.get("controller.valve2.toExhaust")
    rows = []
    for k in range(len(t) - 1):
        vals = " ".join(repr(float(c[k])) for c in cols)
        rows.append(f"{vals} {int(bool(c1[k + 1]))} {int(bool(c2[k + 1]))}")
    CTRL_OUT.parent.mkdir(parents=True, exist_ok=True)
    CTRL_OUT.write_text("\n".join([
        "# EXP12 controller inputs for doStep(k ms, 1 ms): sensor.x sensor.v sensor.p1 sensor.p2 of",
        "# the plant at k ms, then the controller's valve1.toExhaust valve2.toExhaust after the step.",
        f"# Recorded with the {args.master} master by scripts/bench/record_exp12.py (default parameters = EXP12).",
    ] + rows) + "\n")
    print(f"wrote {CTRL_OUT}: {len(rows)} steps")


if __name__ == "__main__":
    main()
