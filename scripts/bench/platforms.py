"""Speed of the release linux64 libraries (glibc 2.17 symbols, linked by zig cc through
cargo-zigbuild) against the native build (this machine's glibc, GNU ld): fmi2DoStep
through the real .so files, loaded with dlopen by the C importer of tests/platform/.

    bash scripts/build-fmus.sh && bash scripts/build-fmus.sh --all-platforms --out dist/all-platforms
    .venv/bin/python scripts/bench/platforms.py [--rounds 7] [--repeats 21]

Inputs are the recorded EXP12 sequences of the criterion benches (3 s at 1 ms):
plant-fmu/benches/data/exp12_valves.txt (valve commands) and
controller-fmu/benches/data/exp12_inputs.txt (sensor readings, target 130 mm). Each round
runs both builds alternately, each timing --repeats replays on fresh instances (timed:
setting the inputs and fmi2DoStep), and takes their median; the table shows the median
over rounds of those medians, in ns per communication step, and release / native.
"""

from __future__ import annotations

import argparse
import statistics
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]

from pneumatic_fmu.core import paths
from pneumatic_fmu.platforms import harness

EXP12_TARGET = 0.13
STEP_SIZE = 0.001


def _data_lines(path: Path) -> list[list[str]]:
    return [line.split() for line in path.read_text().splitlines() if line.strip() and not line.startswith("#")]


def plant_case(fmu: Path) -> tuple[dict[str, list[int]], str]:
    bools = harness.value_references(fmu, "input", "Boolean")
    lists = {
        "real-in": [harness.value_references(fmu, "input", "Real")["external.F"]],
        "bool-in": [bools["valve1.toExhaust"], bools["valve2.toExhaust"]],
    }
    valves = _data_lines(REPO / "plant-fmu" / "benches" / "data" / "exp12_valves.txt")
    return lists, "".join(f"{harness.bits(0.0)} {v1} {v2}\n" for v1, v2, *_ in valves)


def controller_case(fmu: Path) -> tuple[dict[str, list[int]], str]:
    reals = harness.value_references(fmu, "input", "Real")
    signals = ["target.x", "piston.x", "piston.v", "chamber1.p", "chamber2.p"]
    lists = {"real-in": [reals[s] for s in signals]}
    rows = _data_lines(REPO / "controller-fmu" / "benches" / "data" / "exp12_inputs.txt")
    lines = [" ".join(harness.bits(float(x)) for x in [EXP12_TARGET, *row[:4]]) for row in rows]
    return lists, "\n".join(lines) + "\n"


def median_ns(program: Path, library: Path, args: list[str], stdin: str, repeats: int) -> float:
    out = harness.simulate(program, library, [*args, f"repeat={repeats}"], stdin)
    key, value = out.split()
    assert key == "median-ns-per-step", out
    return float(value)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--rounds", type=int, default=7)
    parser.add_argument("--repeats", type=int, default=21)
    parser.add_argument("--native-dir", type=Path, default=paths.DIST)
    parser.add_argument("--release-dir", type=Path, default=paths.DIST / "all-platforms")
    opts = parser.parse_args()

    program = harness.build(harness.PLATFORM_DIR / "fmi2_cs_harness.c", windows=False)
    print(f"{'FMU':<24}{'native ns/step':>16}{'release ns/step':>17}{'release/native':>16}")
    for name, case in ((paths.PLANT_FMU_NAME, plant_case), (paths.CONTROLLER_FMU_NAME, controller_case)):
        native_fmu, release_fmu = opts.native_dir / name, opts.release_dir / name
        lists, stdin = case(release_fmu)
        args = harness.arguments(release_fmu, STEP_SIZE, lists)
        libraries = {
            "native": harness.extract_binary(native_fmu, "linux64", folder="bench-native"),
            "release": harness.extract_binary(release_fmu, "linux64", folder="bench-release"),
        }
        medians: dict[str, list[float]] = {"native": [], "release": []}
        for _ in range(opts.rounds):
            for build, library in libraries.items():
                medians[build].append(median_ns(program, library, args, stdin, opts.repeats))
        native, release = (statistics.median(medians[b]) for b in ("native", "release"))
        print(f"{Path(name).stem:<24}{native:>16.1f}{release:>17.1f}{release / native:>16.3f}")


if __name__ == "__main__":
    main()
