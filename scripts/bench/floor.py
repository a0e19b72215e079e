"""The compiled floor: ``floor-master`` (native-master/examples/floor_master.rs), the minimal
master that loads the same ``.fmu`` binaries with dlopen and runs the same closed loop with
nothing around it, for scripts/bench/sweep.py (the per-run floor) and
scripts/bench/instructions.py (instructions per step under callgrind).

Its command line is made here from the package's own :class:`ClosedLoop` of the scenario
(parameters, connections, value references from the model descriptions), so the floor runs
exactly the run the sweep engine runs; :func:`run` also returns the last ``piston.x`` bit
for bit, which the benchmark compares with the sweep's.
"""

from __future__ import annotations

import subprocess
from pathlib import Path

from fmpy import extract

from pneumatic_fmu.core import paths
from pneumatic_fmu.core.coupling import ClosedLoop, load_pair
from pneumatic_fmu.core.metrics import COLUMNS_READ
from pneumatic_fmu.core.scenarios import get

REPO = paths.REPO
EXAMPLE = REPO / "target" / "release" / "examples" / "floor-master"
VALVES = REPO / "plant-fmu" / "benches" / "data" / "exp12_valves.txt"
_KIND = {"Real": "real", "Integer": "int", "Enumeration": "int", "Boolean": "bool"}


def build() -> Path:
    """floor-master in the release profile (a no-op when cargo test --release built it)."""
    subprocess.run(["cargo", "build", "--release", "--locked", "--quiet", "-p", "native-master",
                    "--example", "floor-master"], cwd=REPO, check=True)
    return EXAMPLE


def loop_of(case: str = "EXP12", params: dict | None = None, plant_fmu=None, controller_fmu=None) -> ClosedLoop:
    """The closed loop the sweep engine builds for one point of ``case``."""
    plant, controller = load_pair(plant_fmu, controller_fmu)
    return ClosedLoop.build(get(case), plant, controller, overrides=params or {}, record=COLUMNS_READ)


def _unpacked(info, workdir: Path) -> tuple[str, str, str]:
    """(library, GUID, resource URI) of an FMU unpacked under ``workdir``."""
    target = workdir / info.path.stem
    extract(str(info.path), unzipdir=str(target))
    library = target / "binaries" / "linux64" / f"{info.model_identifier}.so"
    return str(library), info.guid, (target / "resources").as_uri()


def arguments(loop: ClosedLoop, workdir: Path, steps: int | None = None, runs: int = 1,
              plant_alone: bool = False) -> list[str]:
    """floor-master's arguments for ``loop``: ``steps`` (default the whole run) Jacobi steps
    of both FMUs, or with ``plant_alone`` the plant replaying EXP12's recorded valve
    commands (plant-fmu/benches/data/exp12_valves.txt)."""
    workdir.mkdir(parents=True, exist_ok=True)
    plant, controller = loop.plant, loop.controller
    feedback = [(c.src_name, c.dst_name) for c in loop.setup.connections if c.src == "plant"]
    valves = [(c.src_name, c.dst_name) for c in loop.setup.connections if c.src == "controller"]
    vr = lambda info, names: ",".join(str(info.var(n).vr) for n in names)  # noqa: E731
    args = ["--plant", *_unpacked(plant, workdir), "--step", repr(loop.step),
            "--steps", str(steps if steps is not None else loop.n_steps), "--runs", str(runs),
            "--plant-reals", vr(plant, ["piston.x", "piston.v", *(s for s, _ in feedback)]),
            "--plant-stuck", vr(plant, ["piston.stuck"]),
            "--plant-valves", vr(plant, [d for _, d in valves])]
    params = [("plant", plant, loop.setup.plant_params)]
    if plant_alone:
        args += ["--replay", str(VALVES)]
    else:
        args += ["--controller", *_unpacked(controller, workdir),
                 "--feedback", vr(controller, [d for _, d in feedback]),
                 "--controller-valves", vr(controller, [s for s, _ in valves])]
        params.append(("controller", controller, loop.setup.controller_params))
    for side, info, values in params:
        for name, value in values.items():
            var = info.var(name)
            args += ["--param", f"{side}:{_KIND[var.type]}:{var.vr}={float(value)!r}"]
    return args


def parse(stdout: str) -> dict[str, float | str]:
    """floor-master's output: median and minimum ns per run, the last piston.x (bits)."""
    out: dict[str, float | str] = {}
    for line in stdout.splitlines():
        key, value = line.split()
        out[key] = value if key == "final-x" else float(value)
    return out


def run(args: list[str], program: Path = EXAMPLE) -> dict[str, float | str]:
    proc = subprocess.run([str(program), *args], capture_output=True, text=True, check=True)
    return parse(proc.stdout)
