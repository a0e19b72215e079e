"""``pneumatic-fmu run CASE... | --all | --list`` (``scripts/run``, ``pneumatic-run``): co-simulate
scenarios, write each run's CSV and plot, print its metrics and its checks against the thesis."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from pneumatic_fmu.core import metrics, paths, scenarios
from pneumatic_fmu.core.coupling import COUPLINGS, FEEDBACKS, parse_params
from pneumatic_fmu.masters import runner
from . import checks


def main(argv: list[str] | None = None, prog: str | None = None) -> int:
    ap = argparse.ArgumentParser(
        prog=prog,
        description="Co-simulate the thesis experiments (scenarios/*.toml) with the "
        "PneumaticActuator and DualModeController FMUs; writes out/<CASE>.csv and .png.")
    ap.add_argument("cases", nargs="*", help="scenario ids, e.g. EXP12 SIM16")
    ap.add_argument("--all", action="store_true", help="run every scenario")
    ap.add_argument("--list", action="store_true", help="list the scenarios and exit")
    ap.add_argument("--master", choices=tuple(runner.MASTERS), default="fmpy",
                    help="co-simulation master for closed-loop cases (open-loop cases use fmpy)")
    ap.add_argument("--step", type=float, default=None,
                    help="communication step, s (default: the scenario's, else 1e-3)")
    ap.add_argument("--param", action="append", default=[], metavar="NAME=VALUE",
                    help="override a plant or controller parameter (applied to whichever FMU "
                    "has it; prefix plant: or controller: if both do). Repeatable.")
    ap.add_argument("--coupling", choices=COUPLINGS, default="jacobi",
                    help="fmpy master coupling order (libcosim and ecos: jacobi only)")
    ap.add_argument("--feedback", choices=FEEDBACKS, default="sensor",
                    help="controller fed from the plant's sensor.* outputs or the true states")
    ap.add_argument("--duration", type=float, default=None, help="override the record length, s")
    ap.add_argument("--out", type=Path, default=paths.OUT, help="output directory (default out/)")
    ap.add_argument("--no-plot", action="store_true", help="skip the PNGs")
    ap.add_argument("--no-build", action="store_true", help="do not (re)build the FMUs")
    args = ap.parse_args(argv)

    allc = scenarios.load_all()
    if args.list:
        for cid, s in allc.items():
            print(f"{cid:6s} {s.kind:11s} Table {s.table:4s} {s.title}")
        return 0
    if not args.no_build:
        paths.ensure_fmus()
    try:
        overrides = parse_params(args.param)
    except ValueError as e:
        ap.error(str(e))

    ids = list(allc) if args.all else [c.upper() for c in args.cases]
    if not ids:
        ap.error("give scenario ids, --all or --list")
    for cid in ids:
        if cid not in allc:
            ap.error(f"unknown scenario {cid}; known: {', '.join(allc)}")

    kw = {}
    if args.coupling != "jacobi":
        kw["coupling"] = args.coupling
    if args.feedback != "sensor":
        kw["feedback"] = args.feedback

    def scn_for(cid: str) -> scenarios.Scenario:
        s = allc[cid]
        if args.duration is not None:
            s = s.with_overrides()
            s.duration = args.duration
        return s

    def other(cid: str):
        return runner.run(scn_for(cid), master=args.master, step=args.step,
                          overrides=overrides or None, cache=True, **kw)

    failures = 0
    args.out.mkdir(parents=True, exist_ok=True)
    for cid in ids:
        s = scn_for(cid)
        try:
            res, m = runner.run(s, master=args.master, step=args.step,
                                overrides=overrides or None, cache=True, **kw)
        except KeyError as e:  # unknown --param name
            print(f"error: {e.args[0]}", file=sys.stderr)
            return 2
        csv = res.write_csv(args.out / f"{cid}.csv")
        line = metrics.fmt(m)
        print(line)
        print(f"  master {res.meta['master']}, step {res.meta['step'] * 1e3:g} ms, "
              f"{res.meta['wall_time']:.2f} s wall; wrote {csv}")
        if not args.no_plot:
            from pneumatic_fmu.core.plot import plot_result

            png = plot_result(res, args.out / f"{cid}.png", f"{cid}: {s.title}", m)
            print(f"  wrote {png}")
        for c in checks.check(s, res, m, other):
            print(f"  {c}")
            failures += 0 if c.ok else 1
    if failures:
        print(f"{failures} expectation(s) not met (see [FAIL] lines)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
