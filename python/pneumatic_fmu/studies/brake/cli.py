"""``pneumatic-fmu brake`` (``scripts/brake``): the brake study of docs/brake.md.

    pneumatic-fmu brake [--seed S] [--workers W] [--samples N] [--refine K] [--refine-evals E] [--data DIR] [--doc FILE]
    pneumatic-fmu brake --refine-only | --verify-only | --report-only [--no-figures] [--data DIR] [--doc FILE]

Runs today's brake and every candidate's Sobol points (:data:`pneumatic_fmu.studies.brake.study.CANDIDATES`;
``--samples N`` gives every candidate N points instead of its own count) on EXP22, EXP23,
EXP24 and EXP24T on a LocalCluster of ``W`` workers through ``pneumatic_fmu.studies.sweep.engine.run_points``,
then the brake the scenarios give those cases (phase ``scenario``), writes the records
(``DIR/samples.parquet``, ``DIR/run.json``) and the generated document with its figures.
Then Nelder-Mead (:func:`pneumatic_fmu.studies.brake.study.refine`, one Dask task per start) from the ``K``
best grounded sets in their candidates' boxes, ``E`` evaluations each (``--refine-only``:
that alone, on the records, replacing an earlier refinement). ``--verify-only`` reruns today's brake and the scenarios' on the records (after a change of
the scenarios' material) and writes the document. ``--report-only`` rewrites the document (and, unless ``--no-figures``,
its figures, from a few live runs of the sets it shows) from the records. Defaults: the
recorded study (seed 24, 2 workers, docs/brake/ and docs/brake.md).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from pneumatic_fmu.core import paths
from . import study as B


def _write_records(records: list[dict], data: Path) -> None:
    import pyarrow as pa
    import pyarrow.parquet as pq

    first = ("candidate", "phase", *B.OFF, "sliding_ratio", "misses", "met", "error")
    cols = list(first) + sorted({k for r in records for k in r} - set(first))
    pq.write_table(pa.table({c: [r.get(c) for r in records] for c in cols}), data / "samples.parquet")


def _fixed_phases(client, ref, master: str) -> list[dict]:
    """Today's brake and the scenarios' own, on the study's cases."""
    return (B.run_sets([dict(B.TODAY)], client, ref, "-", "today", master=master)
            + B.run_sets([B.scenario_material()], client, ref, "-", "scenario", master=master))


def verify(args) -> None:
    import pyarrow.parquet as pq

    from pneumatic_fmu.studies.sweep.engine import dask_client

    data = Path(args.data)
    records = [r for r in pq.read_table(data / "samples.parquet").to_pylist() if r["phase"] not in ("today", "scenario")]
    info = json.loads((data / "run.json").read_text())
    with dask_client(workers=args.workers, dashboard_address=None) as client:
        ref = B.reference_metrics(client, args.master)
        records = _fixed_phases(client, ref, args.master) + records
    info.update(reference=B.reference_record(ref), sets=len(records), runs=len(records) * len(B.CASES) + 1)
    (data / "run.json").write_text(json.dumps(info, indent=1) + "\n")
    _write_records(records, data)


def refine(args, client, records: list[dict], info: dict) -> list[dict]:
    """The refinement phase on ``records`` (an earlier one replaced)."""
    records = [r for r in records if r["phase"] != "refine"]
    scored = B.with_outcomes([dict(r) for r in records if r["phase"] == "sobol"], info["reference"])
    starts, seen = [], set()
    for r in sorted((r for r in scored if not r["error"] and r["sliding_ratio"] <= B.GROUNDING_RATIO), key=B.rank):
        if len(starts) == args.refine:
            break
        key = tuple(B.material(r).values())
        if key not in seen:
            seen.add(key)
            starts.append((r["candidate"], B.material(r)))
    t0 = time.perf_counter()
    for k, recs in enumerate(B.refine(client, starts, args.refine_evals, info["reference"], args.master)):
        records += [{**r, "start": k} for r in recs]
    info["refine"] = {"starts": [c for c, _ in starts], "evals": args.refine_evals, "s": round(time.perf_counter() - t0, 1)}
    return records


def refine_only(args) -> None:
    import pyarrow.parquet as pq

    from pneumatic_fmu.studies.sweep.engine import dask_client

    data = Path(args.data)
    info = json.loads((data / "run.json").read_text())
    records = pq.read_table(data / "samples.parquet").to_pylist()
    with dask_client(workers=args.workers, dashboard_address=None) as client:
        records = refine(args, client, records, info)
    info.update(sets=len(records), runs=len(records) * len(B.CASES) + 1)
    (data / "run.json").write_text(json.dumps(info, indent=1) + "\n")
    _write_records(records, data)


def run_study(args) -> dict:
    from pneumatic_fmu.studies.sweep.engine import dask_client

    data = Path(args.data)
    data.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    info: dict = {"seed": args.seed, "workers": args.workers, "cases": list(B.CASES), "candidates": {}}
    records: list[dict] = []
    with dask_client(workers=args.workers, dashboard_address=None) as client:
        ref = B.reference_metrics(client, args.master)
        info["reference"] = B.reference_record(ref)
        records += _fixed_phases(client, ref, args.master)
        for cand in B.CANDIDATES:
            if args.samples:
                cand = B.Candidate(cand.id, cand.title, cand.literature, cand.params, args.samples)
            sets = B.sobol_sets(cand, args.seed)
            recs, secs = B.timed(B.run_sets, sets, client, ref, cand.id, "sobol", master=args.master)
            records += recs
            info["candidates"][cand.id] = {"sets": len(sets), "runs": len(sets) * len(B.CASES), "s": round(secs, 1)}
            print(f"candidate {cand.id}: {len(sets)} sets in {secs:.0f} s, best misses "
                  f"{min(r['misses'] for r in recs if not r['error'])}", flush=True)
            _write_records(records, data)
        if args.refine and args.refine_evals:
            records = refine(args, client, records, info)
    info["sets"] = len(records)
    info["runs"] = len(records) * len(B.CASES) + 1
    info["failed"] = sum(1 for r in records if r["error"])
    info["wall_s"] = round(time.perf_counter() - t0, 1)
    (data / "run.json").write_text(json.dumps(info, indent=1) + "\n")
    _write_records(records, data)
    return info


def main(argv: list[str] | None = None, prog: str | None = None) -> int:
    ap = argparse.ArgumentParser(prog=prog, description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seed", type=int, default=24)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--samples", type=int, default=0, help="Sobol points per candidate (default: its own)")
    ap.add_argument("--master", choices=("native", "fmpy"), default="native",
                    help="the runs: the native master (default; fmpy where its library is missing) or fmpy "
                         "(the same results, slower)")
    ap.add_argument("--data", default=str(paths.DOCS / "brake"))
    ap.add_argument("--doc", default=str(paths.DOCS / "brake.md"))
    ap.add_argument("--refine", type=int, default=3, help="Nelder-Mead starts (the best grounded sets)")
    ap.add_argument("--refine-evals", type=int, default=60, help="evaluations per start")
    ap.add_argument("--refine-only", action="store_true", help="only the refinement, on the records")
    ap.add_argument("--report-only", action="store_true", help="only rewrite the document from the records")
    ap.add_argument("--verify-only", action="store_true", help="rerun today's and the scenarios' brake, then the document")
    ap.add_argument("--no-figures", action="store_true", help="with --report-only: leave the figures")
    args = ap.parse_args(argv)
    if args.workers < 1 or args.samples < 0 or (args.samples and args.samples & (args.samples - 1)):
        ap.error("--workers must be >= 1 and --samples 0 or a power of 2")
    if not (args.report_only and args.no_figures):
        paths.ensure_fmus()
    if args.verify_only:
        verify(args)
    elif args.refine_only:
        refine_only(args)
    elif not args.report_only:
        info = run_study(args)
        print(f"{info['runs']} runs in {info['wall_s']:.0f} s", flush=True)
    from . import report as brake_report

    out = brake_report.write(Path(args.data), Path(args.doc), figures=not args.no_figures)
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
