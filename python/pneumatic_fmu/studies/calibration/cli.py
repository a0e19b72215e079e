"""``pneumatic-fmu calibrate`` (``scripts/calibrate``): the calibration study of docs/calibration.md.

    pneumatic-fmu calibrate [--samples N] [--seed S] [--workers W] [--budget-min M]
                            [--refine K] [--refine-keep K2] [--refine-evals E] [--data DIR] [--doc FILE]
    pneumatic-fmu calibrate --resume | --verify-only [--data DIR] [--doc FILE]

Runs the defaults and ``N`` Sobol points (a power of 2; in chunks of 64, stopping at the
first chunk boundary after ``M`` minutes) on every search case on a LocalCluster of ``W``
workers, refines the ``K`` best points with Nelder-Mead (``E`` evaluations each, one Dask
task per start), then ``K2`` more that must keep every statement today's defaults meet
(each one lost costs :data:`pneumatic_fmu.studies.calibration.study.KEEP_PENALTY`), verifies the defaults and the best set on all scenarios, and writes the
records (``DIR/samples.parquet``, ``DIR/verification.json``, ``DIR/run.json``) and the
generated document with its plots (``pneumatic-fmu docs calibration`` regenerates it from the
records alone); ``--verify-only`` reruns the verification of the recorded sets first; ``--resume``
runs the keeping refinement on the records (replacing an earlier one), then verifies.
Defaults: the recorded study (1024 points stopped by a 33 min budget, seed 16, 2 workers,
3 + 2 starts x 60 evaluations, docs/calibration/ and docs/calibration.md).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from dataclasses import asdict
from pathlib import Path

from pneumatic_fmu.core import paths, scenarios
from . import study

CHUNK = 64


def _records_frame(records):
    import pyarrow as pa

    cols = sorted({k for r in records for k in r if not k.startswith("_")}, key=lambda k: (k not in ("phase", "start", *study.PARAM_IDS,
                                                                            "misses", "objective", "error"), k))
    return pa.table({c: [r.get(c) for r in records] for c in cols})


def run_study(args) -> dict:
    from pneumatic_fmu.studies.sweep.engine import dask_client

    data = Path(args.data)
    data.mkdir(parents=True, exist_ok=True)
    records: list[dict] = []
    t0 = time.perf_counter()
    info: dict = {"samples_requested": args.samples, "seed": args.seed, "workers": args.workers,
                  "cases": list(study.SEARCH_CASES), "chunk": CHUNK}
    with dask_client(workers=args.workers, dashboard_address=None) as client:
        base = study.run_sets([dict(study.DEFAULTS)], client, master=args.master)
        records += [{**r, "phase": "default", "start": -1} for r in base]
        sets = study.sobol_sets(args.samples, args.seed)
        t_search = time.perf_counter()
        done = 0
        for i in range(0, len(sets), CHUNK):
            chunk = sets[i:i + CHUNK]
            recs = study.run_sets(chunk, client, master=args.master)
            records += [{**r, "phase": "sobol", "start": -1} for r in recs]
            done += len(chunk)
            best = min((r["objective"] for r in records if r["phase"] == "sobol" and r["error"] == ""),
                       default=math.nan)
            print(f"sobol {done}/{len(sets)} points, {time.perf_counter() - t_search:.0f} s, best objective {best:.3f}",
                  flush=True)
            _records_frame_write(records, data)
            if args.budget_min and time.perf_counter() - t_search > 60 * args.budget_min:
                break
        info["sobol_points"] = done
        info["search_s"] = time.perf_counter() - t_search
        ok = [r for r in records if r["phase"] == "sobol" and r["error"] == ""]
        starts = sorted(ok, key=lambda r: r["objective"])[:args.refine]
        t_ref = time.perf_counter()
        if starts and args.refine_evals > 0:
            for k, recs in enumerate(study.refine(client, [{p: s[p] for p in study.PARAM_IDS} for s in starts],
                                              args.refine_evals, master=args.master)):
                records += [{**r, "phase": "refine", "start": k} for r in recs]
        info["refine_s"] = time.perf_counter() - t_ref
        info["refine_starts"] = len(starts)
        refine_keeping(client, records, args, info)
    _records_frame_write(records, data)
    info["search_runs"] = len(records) * len(study.SEARCH_CASES)
    info.update(verify_records(records, data, args.master))
    info["wall_s"] = time.perf_counter() - t0
    (data / "run.json").write_text(json.dumps(info, indent=1) + "\n")
    return info


def refine_keeping(client, records: list[dict], args, info: dict) -> None:
    """Nelder-Mead from the ``--refine-keep`` sets that lose fewest of the statements today's
    defaults meet (then fewest misses), penalising each such statement lost; appends the
    evaluations to ``records`` as phase ``refine-keep``."""
    from .report import outcomes

    t = time.perf_counter()
    default = next(r for r in records if r["phase"] == "default")
    keep = tuple(o.id for o in outcomes(default) if o.ok)
    ok = [r for r in records if r["error"] == "" and r["phase"] != "default"]

    def rank(r):
        met = {o.id for o in outcomes(r) if o.ok}
        return (sum(k not in met for k in keep), r["misses"], r["objective"])

    starts = sorted(ok, key=rank)[:args.refine_keep]
    if starts and args.refine_evals > 0:
        for k, recs in enumerate(study.refine(client, [{p: s[p] for p in study.PARAM_IDS} for s in starts],
                                          args.refine_evals, keep, master=args.master)):
            records += [{**r, "phase": "refine-keep", "start": k} for r in recs]
    info["refine_keep_s"] = time.perf_counter() - t
    info["refine_keep_starts"] = len(starts)


def resume(args) -> dict:
    """The keeping refinement on recorded data (a study run before it existed), then verification."""
    from .report import load_records
    from pneumatic_fmu.studies.sweep.engine import dask_client

    data = Path(args.data)
    records = [r for r in load_records(data) if r["phase"] != "refine-keep"]
    info = json.loads((data / "run.json").read_text())
    t0 = time.perf_counter()
    with dask_client(workers=args.workers, dashboard_address=None) as client:
        refine_keeping(client, records, args, info)
    _records_frame_write(records, data)
    info["search_runs"] = len(records) * len(study.SEARCH_CASES)
    info.update(verify_records(records, data, args.master))
    info["wall_s"] = info.get("wall_s", 0.0) + time.perf_counter() - t0
    (data / "run.json").write_text(json.dumps(info, indent=1) + "\n")
    return info


def verify_records(records: list[dict], data: Path, master: str = "fmpy") -> dict:
    """Run today's defaults, the best set (fewest misses, then lowest objective) and the best
    set that keeps every statement the defaults meet (if there is one and it is not the best) on all
    scenarios; write ``verification.json``; return the counts and the time taken."""
    from .report import best_adoptable, best_record

    t_ver = time.perf_counter()
    sets = {"default": dict(study.DEFAULTS), "best": {p: best_record(records)[p] for p in study.PARAM_IDS}}
    adoptable = best_adoptable(records)
    if adoptable is not None and any(adoptable[p] != sets["best"][p] for p in study.PARAM_IDS):
        sets["adoptable"] = {p: adoptable[p] for p in study.PARAM_IDS}
    ver = {k: asdict(study.verify(v, master)) for k, v in sets.items()}
    (data / "verification.json").write_text(json.dumps(ver, indent=1) + "\n")
    return {"verify_s": time.perf_counter() - t_ver, "verify_runs": len(sets) * len(scenarios.load_all())}


def _records_frame_write(records, data: Path):
    import pyarrow.parquet as pq

    pq.write_table(_records_frame(records), data / "samples.parquet", compression="zstd")


def main(argv: list[str] | None = None, prog: str | None = None) -> int:
    ap = argparse.ArgumentParser(prog=prog, description=__doc__.split("\n\n")[0])
    ap.add_argument("--samples", type=int, default=1024)
    ap.add_argument("--seed", type=int, default=16)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--master", choices=("native", "fmpy"), default="native",
                    help="the search's and refinements' runs: the native master (default; fmpy where its library "
                         "is missing) or fmpy (the same results, slower)")
    ap.add_argument("--budget-min", type=float, default=33.0, help="stop the Sobol search after this (0: none)")
    ap.add_argument("--refine", type=int, default=3)
    ap.add_argument("--refine-evals", type=int, default=60)
    ap.add_argument("--refine-keep", type=int, default=2,
                    help="further starts that must keep every statement today's defaults meet")
    ap.add_argument("--resume", action="store_true",
                    help="only the keeping refinement on the recorded data, then verification and document")
    ap.add_argument("--data", default=str(paths.DOCS / "calibration"))
    ap.add_argument("--doc", default=str(paths.DOCS / "calibration.md"))
    ap.add_argument("--verify-only", action="store_true",
                    help="only rerun the verification of the recorded sets, then the document")
    args = ap.parse_args(argv)
    if args.samples < 1 or args.workers < 1 or min(args.refine, args.refine_evals, args.refine_keep) < 0:
        print(f"{ap.prog}: --samples and --workers must be >= 1, --refine, --refine-keep and "
              "--refine-evals >= 0",
              file=sys.stderr)
        return 2
    paths.ensure_fmus()
    if args.verify_only:
        from .report import load_records

        data = Path(args.data)
        info = json.loads((data / "run.json").read_text())
        info.update(verify_records(load_records(data), data, args.master))
        (data / "run.json").write_text(json.dumps(info, indent=1) + "\n")
    elif args.resume:
        print(json.dumps(resume(args)))
    else:
        info = run_study(args)
        print(json.dumps(info))
    from .report import write

    print(write(Path(args.data), Path(args.doc)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
