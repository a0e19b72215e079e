"""Print the criterion results of the FMU benches as ns per communication step and
real-time factor (1 ms steps): reads target/criterion/<group>/<bench>/new/*.json.

    cargo bench -p plant-fmu --bench plant_step && cargo bench -p controller-fmu --bench controller_step
    python3 scripts/bench/summarize.py
"""

import json
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
STEP = 1e-3  # communication step of every bench, s

TARGETS = {"plant": 5000.0, "controller": None}


def main() -> None:
    root = REPO / "target" / "criterion"
    rows = []
    for est_path in sorted(root.glob("*/*/new/estimates.json")):
        bench_dir = est_path.parent
        meta = json.loads((bench_dir / "benchmark.json").read_text())
        est = json.loads(est_path.read_text())
        median = est["median"]["point_estimate"]
        lo = est["median"]["confidence_interval"]["lower_bound"]
        hi = est["median"]["confidence_interval"]["upper_bound"]
        elements = (meta.get("throughput") or {}).get("Elements")
        name = meta.get("full_id") or f"{meta['group_id']}/{meta.get('function_id')}"
        if elements:
            per = median / elements
            rows.append((name, per, lo / elements, hi / elements, STEP / (per * 1e-9)))
        else:
            rows.append((name, median, lo, hi, None))
    if not rows:
        sys.exit("no criterion results under target/criterion; run cargo bench first")
    print("| bench | median ns per step (call) | 95% CI of the median | x real time at 1 ms |")
    print("|---|---:|---:|---:|")
    for name, per, lo, hi, rt in rows:
        rt_s = f"{rt:,.0f}" if rt is not None else "-"
        print(f"| {name} | {per:,.0f} | {lo:,.0f}-{hi:,.0f} | {rt_s} |")


if __name__ == "__main__":
    main()
