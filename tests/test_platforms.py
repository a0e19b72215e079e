"""The release pair (``scripts/build-fmus.sh --all-platforms``): linux64 for glibc 2.17
and win64 in each .fmu.

- both .so files need no glibc symbol version above 2.17 (``objdump -T``);
- both DLLs export exactly the FMI 2.0 Co-Simulation functions (``objdump -p``);
- a C importer (tests/platform/fmi2_cs_harness.c) built with MinGW runs each DLL under
  Wine and built with gcc runs the .so, and the printed trajectories are bitwise the same;
  the release .so also gives bitwise the trajectory of today's native build;
- fmpy validates both archives, and their documentation names each platform's needs.

The files tested are those of COSIM_PLANT_FMU / COSIM_CONTROLLER_FMU when they hold a
win64 binary (scripts/test sets them), otherwise dist/all-platforms/, built when missing.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import zipfile
from pathlib import Path

import pytest
from fmpy import read_model_description
from fmpy.validation import validate_fmu

from cosim import paths

REPO = paths.REPO
PLATFORM_DIR = REPO / "tests" / "platform"
HARNESS_SOURCE = PLATFORM_DIR / "fmi2_cs_harness.c"
STANDIN_SOURCE = PLATFORM_DIR / "bcryptprimitives_standin.c"
PROBE_SOURCE = PLATFORM_DIR / "unwind_probe_main.c"
PROBE_MANIFEST = PLATFORM_DIR / "unwind-probe" / "Cargo.toml"
WORK = REPO / "target" / "platform-tests"
MINGW_GCC = "x86_64-w64-mingw32-gcc"
MINGW_OBJDUMP = "x86_64-w64-mingw32-objdump"

# FMI 2.0 section 2.1 (common functions) and 4.2 (Co-Simulation): 25 + 9.
FMI2_CS_FUNCTIONS = {
    "fmi2GetTypesPlatform", "fmi2GetVersion", "fmi2SetDebugLogging", "fmi2Instantiate",
    "fmi2FreeInstance", "fmi2SetupExperiment", "fmi2EnterInitializationMode",
    "fmi2ExitInitializationMode", "fmi2Terminate", "fmi2Reset", "fmi2GetReal",
    "fmi2GetInteger", "fmi2GetBoolean", "fmi2GetString", "fmi2SetReal", "fmi2SetInteger",
    "fmi2SetBoolean", "fmi2SetString", "fmi2GetFMUstate", "fmi2SetFMUstate",
    "fmi2FreeFMUstate", "fmi2SerializedFMUstateSize", "fmi2SerializeFMUstate",
    "fmi2DeSerializeFMUstate", "fmi2GetDirectionalDerivative",
    "fmi2SetRealInputDerivatives", "fmi2GetRealOutputDerivatives", "fmi2DoStep",
    "fmi2CancelStep", "fmi2GetStatus", "fmi2GetRealStatus", "fmi2GetIntegerStatus",
    "fmi2GetBooleanStatus", "fmi2GetStringStatus",
}
FMI2_ERROR = 3
STEPS = 1000
STEP_SIZE = 0.001


def _with_win64(path: Path) -> bool:
    return path.is_file() and any(n.startswith("binaries/win64/") for n in zipfile.ZipFile(path).namelist())


@pytest.fixture(scope="module")
def release_pair() -> dict[str, Path]:
    """{"plant": .fmu, "controller": .fmu} of the two-platform release build."""
    plant, controller = paths.plant_fmu(), paths.controller_fmu()
    if not (_with_win64(plant) and _with_win64(controller)):
        out = paths.DIST / "all-platforms"
        plant, controller = out / paths.PLANT_FMU_NAME, out / paths.CONTROLLER_FMU_NAME
        if not (_with_win64(plant) and _with_win64(controller)) or paths.fmus_stale():
            subprocess.run(["bash", str(paths.BUILD_SCRIPT), "--all-platforms", "--out", str(out)],
                           cwd=REPO, check=True)
    return {"plant": plant, "controller": controller}


def _extract(fmu: Path, member: str, name: str) -> Path:
    target = WORK / name
    target.parent.mkdir(parents=True, exist_ok=True)
    target.write_bytes(zipfile.ZipFile(fmu).read(member))
    return target


def _binary(fmu: Path, platform: str) -> Path:
    identifier = read_model_description(str(fmu)).coSimulation.modelIdentifier
    ext = {"linux64": "so", "win64": "dll"}[platform]
    return _extract(fmu, f"binaries/{platform}/{identifier}.{ext}", f"{fmu.stem}-{platform}/{identifier}.{ext}")


def _run(cmd: list[str], **kw) -> subprocess.CompletedProcess:
    return subprocess.run(cmd, capture_output=True, text=True, check=True, **kw)


@pytest.fixture(scope="module")
def harnesses() -> dict[str, Path]:
    """The importer and the unwind probe's loader, each built for Linux (gcc, dlopen) and
    Windows (MinGW, LoadLibrary), and the test-only bcryptprimitives.dll stand-in next to
    the Windows programs (Wine 8 has none)."""
    WORK.mkdir(parents=True, exist_ok=True)
    (WORK / "win").mkdir(exist_ok=True)
    flags = ["-O2", "-std=c99", "-Wall", "-Wextra", "-Werror", f"-I{PLATFORM_DIR}"]
    programs = {}
    for source in (HARNESS_SOURCE, PROBE_SOURCE):
        linux, windows = WORK / source.stem, WORK / "win" / f"{source.stem}.exe"
        _run(["gcc", *flags, "-D_POSIX_C_SOURCE=200809L", "-o", str(linux), str(source), "-ldl"])
        _run([MINGW_GCC, *flags, "-o", str(windows), str(source)])
        programs[source.stem] = {"linux": linux, "windows": windows}
    _run([MINGW_GCC, "-O2", "-Wall", "-Werror", "-shared", "-o", str(WORK / "win" / "bcryptprimitives.dll"),
          str(STANDIN_SOURCE), "-lbcrypt"])
    return programs


@pytest.fixture(scope="module")
def wine_env() -> dict[str, str]:
    assert shutil.which("wine"), "wine is missing (.ci/run installs Debian's wine)"
    env = dict(os.environ, WINEPREFIX=str(WORK / "wineprefix"), WINEDEBUG="-all",
               WINEDLLOVERRIDES="mscoree,mshtml=")
    env.pop("DISPLAY", None)
    _run(["wineboot", "--init"], env=env, timeout=300)
    return env


def _vrs(fmu: Path, causality: str, kind: str) -> dict[str, int]:
    md = read_model_description(str(fmu))
    return {v.name: v.valueReference for v in md.modelVariables if v.causality == causality and v.type == kind}


def _harness_args(fmu: Path, lists: dict[str, list[int]]) -> list[str]:
    md = read_model_description(str(fmu))
    args = [md.guid, "file:///", repr(STEP_SIZE)]
    return args + [f"{key}={','.join(map(str, vrs))}" for key, vrs in lists.items() if vrs]


def _bits(x: float) -> str:
    import struct

    return struct.pack(">d", x).hex()


def _float(bits: str) -> float:
    import struct

    return struct.unpack(">d", bytes.fromhex(bits))[0]


def _simulate(harness: Path, library: Path, args: list[str], stdin: str, env=None) -> str:
    cmd = [str(harness), str(library), *args]
    if harness.suffix == ".exe":
        # Wine's loader looks in the program's folder first: the DLL and the stand-in.
        shutil.copy(library, harness.parent / library.name)
        cmd = ["wine", str(harness), library.name, *args]
    result = subprocess.run(cmd, input=stdin, capture_output=True, text=True, env=env, cwd=harness.parent,
                            timeout=300)
    assert result.returncode == 0, f"{cmd[0]} failed ({result.returncode}):\n{result.stderr[-3000:]}"
    return result.stdout


def _plant_case(fmu: Path):
    """Valve 1 on supply and valve 2 on exhaust, switched over at 300 ms and back at 700 ms."""
    bools = _vrs(fmu, "input", "Boolean")
    lists = {
        "real-in": [_vrs(fmu, "input", "Real")["load.F"]],
        "bool-in": [bools["valve1.toExhaust"], bools["valve2.toExhaust"]],
        "real-out": list(_vrs(fmu, "output", "Real").values()),
        "bool-out": list(_vrs(fmu, "output", "Boolean").values()),
    }
    lines = []
    for k in range(STEPS):
        switched = 300 <= k < 700
        lines.append(f"{_bits(0.0)} {int(switched)} {int(not switched)}")
    return lists, "\n".join(lines) + "\n"


def _trajectory(output: str, n_real: int) -> list[list[float]]:
    rows = [line.split() for line in output.splitlines() if line[0].isdigit()]
    assert len(rows) == STEPS and all(row[1] == "0" for row in rows), "a step did not return fmi2OK"
    return [[_float(b) for b in row[2:2 + n_real]] for row in rows]


@pytest.fixture(scope="module")
def plant_runs(release_pair, harnesses, wine_env):
    fmu = release_pair["plant"]
    lists, stdin = _plant_case(fmu)
    args = _harness_args(fmu, lists)
    linux = _simulate(harnesses["fmi2_cs_harness"]["linux"], _binary(fmu, "linux64"), args, stdin)
    windows = _simulate(harnesses["fmi2_cs_harness"]["windows"], _binary(fmu, "win64"), args, stdin, env=wine_env)
    return {"fmu": fmu, "lists": lists, "linux": linux, "windows": windows, "args": args, "stdin": stdin}


def test_both_archives_hold_linux64_and_win64_and_validate(release_pair):
    for fmu in release_pair.values():
        identifier = read_model_description(str(fmu)).coSimulation.modelIdentifier
        names = zipfile.ZipFile(fmu).namelist()
        assert f"binaries/linux64/{identifier}.so" in names
        assert f"binaries/win64/{identifier}.dll" in names
        assert validate_fmu(str(fmu)) == [], fmu


def test_so_needs_no_glibc_symbol_above_2_17(release_pair):
    for fmu in release_pair.values():
        dynamic = _run(["objdump", "-T", str(_binary(fmu, "linux64"))]).stdout
        versions = {tuple(map(int, v.split("."))) for v in re.findall(r"\bGLIBC_(\d+(?:\.\d+)+)", dynamic)}
        assert versions, "no GLIBC symbol versions read"
        highest = max(versions)
        print(f"{fmu.name}: highest GLIBC symbol version {'.'.join(map(str, highest))}")
        assert highest <= (2, 17), f"{fmu.name} needs GLIBC_{'.'.join(map(str, highest))}"


def test_dlls_export_exactly_the_fmi2_cs_functions(release_pair):
    for fmu in release_pair.values():
        table = _run([MINGW_OBJDUMP, "-p", str(_binary(fmu, "win64"))]).stdout
        exports = table[table.index("[Ordinal/Name Pointer] Table"):].split("\n\n")[0]
        names = set(re.findall(r"^\s*\[\s*\d+\]\s+(\w+)$", exports, flags=re.M))
        print(f"{fmu.name}: win64 exports {len(names)} functions")
        assert names == FMI2_CS_FUNCTIONS, names ^ FMI2_CS_FUNCTIONS
        # panic=unwind: the DLL carries the unwinder that catch_unwind relies on.
        assert "_Unwind_RaiseException" in _run([MINGW_OBJDUMP, "-t", str(_binary(fmu, "win64"))]).stdout


def test_documentation_names_each_platform_and_its_needs(release_pair):
    for fmu in release_pair.values():
        page = zipfile.ZipFile(fmu).read("documentation/index.html").decode()
        section = page[page.index("<h2>Platforms</h2>"):]
        section = section[:section.index("</table>")]
        assert re.search(r"<td>linux64</td>.*glibc 2\.17 or later", section)
        assert re.search(r"<td>win64</td>.*Windows 10 or later.*bcryptprimitives\.dll", section)


def test_plant_under_wine_is_bitwise_the_linux_library(plant_runs):
    linux, windows = plant_runs["linux"], plant_runs["windows"]
    n_real = len(plant_runs["lists"]["real-out"])
    trajectory = _trajectory(linux, n_real)
    # The run is not trivial: the piston moves one way, then back after the switch.
    x = [row[0] for row in trajectory]
    assert x[299] - x[0] > 1e-3 and x[699] < x[299] - 1e-3, (x[0], x[299], x[699])
    assert linux.splitlines()[-2:] == [f"nan-input {FMI2_ERROR}", "free ok"]
    assert windows == linux, _first_difference(linux, windows)


def test_controller_under_wine_is_bitwise_the_linux_library(release_pair, plant_runs, harnesses, wine_env):
    """The controller fed the plant's recorded trajectory, with the target below the piston for 500 ms, then above it."""
    fmu = release_pair["controller"]
    plant = release_pair["plant"]
    plant_out = list(_vrs(plant, "output", "Real"))
    trajectory = _trajectory(plant_runs["linux"], len(plant_out))
    column = {name: i for i, name in enumerate(plant_out)}
    reals = _vrs(fmu, "input", "Real")
    signals = ["target.x", "piston.x", "piston.v", "chamber1.p", "chamber2.p"]
    assert set(signals) == set(reals), reals
    lines = []
    for k, row in enumerate(trajectory):
        target = 0.01 if k < 500 else 0.20
        lines.append(" ".join(_bits(target if s == "target.x" else row[column[s]]) for s in signals))
    lists = {
        "real-in": [reals[s] for s in signals],
        "real-out": list(_vrs(fmu, "output", "Real").values()),
        "int-out": list(_vrs(fmu, "output", "Integer").values()),
        "bool-out": list(_vrs(fmu, "output", "Boolean").values()),
    }
    args, stdin = _harness_args(fmu, lists), "\n".join(lines) + "\n"
    linux = _simulate(harnesses["fmi2_cs_harness"]["linux"], _binary(fmu, "linux64"), args, stdin)
    windows = _simulate(harnesses["fmi2_cs_harness"]["windows"], _binary(fmu, "win64"), args, stdin, env=wine_env)
    rows = [line.split() for line in linux.splitlines() if line[0].isdigit()]
    valve_states = {tuple(row[-len(lists["bool-out"]):]) for row in rows}
    assert len(rows) == STEPS and len(valve_states) > 1, "the controller never switched"
    assert linux.splitlines()[-2:] == [f"nan-input {FMI2_ERROR}", "free ok"]
    assert windows == linux, _first_difference(linux, windows)


def test_release_linux64_is_bitwise_the_native_build(plant_runs, harnesses):
    """The glibc-2.17 .so gives the trajectory of the native build (dist/, linked against
    this machine's glibc) bit for bit."""
    native_fmu = paths.DIST / paths.PLANT_FMU_NAME
    if not native_fmu.is_file() or paths.fmus_stale():
        subprocess.run(["bash", str(paths.BUILD_SCRIPT)], cwd=REPO, check=True)
    native_lib = _extract(native_fmu, f"binaries/linux64/{native_fmu.stem}.so", f"native/{native_fmu.stem}.so")
    release_lib = _binary(plant_runs["fmu"], "linux64")
    assert native_lib.read_bytes() != release_lib.read_bytes(), f"{native_fmu} is not the native build"
    native = _simulate(harnesses["fmi2_cs_harness"]["linux"], native_lib, plant_runs["args"], plant_runs["stdin"])
    assert native == plant_runs["linux"], _first_difference(native, plant_runs["linux"], ("native", "release"))


def test_a_panic_is_caught_inside_libraries_of_both_routes(harnesses, wine_env):
    """The FMUs turn panics into fmi2Error with catch_unwind; no input makes them panic,
    so a probe library built by the same route (scripts/platform-cargo.sh, the same
    profile) panics eight frames down and must catch it there, running every frame's drop."""
    bash = ["bash", str(REPO / "scripts" / "platform-cargo.sh")]
    build = ["build", "--profile", "fmu", "--locked", "--manifest-path", str(PROBE_MANIFEST)]
    _run([*bash, "win64", *build], cwd=REPO)
    _run([*bash, "linux64", *build], cwd=REPO, env=dict(os.environ, CARGO_TARGET_DIR=str(REPO / "target")))
    probe = harnesses["unwind_probe_main"]
    dll = REPO / "target" / "win64" / "x86_64-pc-windows-gnu" / "fmu" / "unwind_probe.dll"
    so = REPO / "target" / "x86_64-unknown-linux-gnu" / "fmu" / "libunwind_probe.so"
    assert _simulate(probe["windows"], dll, [], "", env=wine_env) == "caught\n"
    assert _simulate(probe["linux"], so, [], "") == "caught\n"


def test_packer_refuses_two_libraries_for_one_platform(release_pair, tmp_path):
    library = _binary(release_pair["plant"], "linux64")
    packer = REPO / "target" / "fmu" / "pack-pneumatic-actuator"
    result = subprocess.run([str(packer), str(library), str(library), str(tmp_path)], capture_output=True, text=True)
    assert result.returncode != 0 and "two libraries for the platform linux64" in result.stderr, result.stderr
    assert not list(tmp_path.iterdir())


def _first_difference(a: str, b: str, labels=("linux", "windows")) -> str:
    for k, (x, y) in enumerate(zip(a.splitlines(), b.splitlines())):
        if x != y:
            return f"first difference on output line {k + 1}:\n  {labels[0]}: {x}\n  {labels[1]}: {y}"
    return f"outputs differ in length: {len(a.splitlines())} vs {len(b.splitlines())} lines"
