"""The release pair (``scripts/build-fmus.sh --all-platforms``): linux64 for glibc 2.17
and win64 in each .fmu.

- both .so files need no glibc symbol version above 2.17 (``objdump -T``);
- the FMI 3.0 pair (the same libraries in binaries/x86_64-linux and x86_64-windows) run by
  an FMI 3.0 C importer (tests/platform/fmi3_cs_harness.c) under Wine and natively gives
  bitwise the FMI 2.0 importer's trajectories;
- both DLLs export exactly the FMI 2.0 Co-Simulation functions and every FMI 3.0 function
  (``objdump -p``: one library serves both standards);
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

from pneumatic_fmu.core import paths
from pneumatic_fmu.platforms.harness import (
    MINGW_GCC, PLATFORM_DIR, WORK, arguments, build, controller_lists, controller_stdin, extract_binary,
    from_bits, plant_lists, plant_stdin, run, simulate, value_references,
)

REPO = paths.REPO
HARNESS_SOURCE = PLATFORM_DIR / "fmi2_cs_harness.c"
HARNESS3_SOURCE = PLATFORM_DIR / "fmi3_cs_harness.c"
STANDIN_SOURCE = PLATFORM_DIR / "bcryptprimitives_standin.c"
PROBE_SOURCE = PLATFORM_DIR / "unwind_probe_main.c"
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
# FMI 3.0 section 2.3 (fmi3FunctionTypes.h): every function is exported, including those of
# Model Exchange, Scheduled Execution and clocks, which the FMU refuses when called.
_FMI3_TYPES = ["Float32", "Float64", "Int8", "UInt8", "Int16", "UInt16", "Int32", "UInt32",
               "Int64", "UInt64", "Boolean", "String", "Binary", "Clock"]
FMI3_FUNCTIONS = {
    "fmi3GetVersion", "fmi3SetDebugLogging", "fmi3InstantiateModelExchange",
    "fmi3InstantiateCoSimulation", "fmi3InstantiateScheduledExecution", "fmi3FreeInstance",
    "fmi3EnterInitializationMode", "fmi3ExitInitializationMode", "fmi3EnterEventMode",
    "fmi3Terminate", "fmi3Reset",
    *(f"fmi3{access}{t}" for access in ("Get", "Set") for t in _FMI3_TYPES),
    "fmi3GetNumberOfVariableDependencies", "fmi3GetVariableDependencies",
    "fmi3GetFMUState", "fmi3SetFMUState", "fmi3FreeFMUState", "fmi3SerializedFMUStateSize",
    "fmi3SerializeFMUState", "fmi3DeserializeFMUState",
    "fmi3GetDirectionalDerivative", "fmi3GetAdjointDerivative",
    "fmi3EnterConfigurationMode", "fmi3ExitConfigurationMode",
    "fmi3GetIntervalDecimal", "fmi3GetIntervalFraction", "fmi3GetShiftDecimal",
    "fmi3GetShiftFraction", "fmi3SetIntervalDecimal", "fmi3SetIntervalFraction",
    "fmi3SetShiftDecimal", "fmi3SetShiftFraction",
    "fmi3EvaluateDiscreteStates", "fmi3UpdateDiscreteStates",
    "fmi3EnterContinuousTimeMode", "fmi3CompletedIntegratorStep", "fmi3SetTime",
    "fmi3SetContinuousStates", "fmi3GetContinuousStateDerivatives", "fmi3GetEventIndicators",
    "fmi3GetContinuousStates", "fmi3GetNominalsOfContinuousStates",
    "fmi3GetNumberOfEventIndicators", "fmi3GetNumberOfContinuousStates",
    "fmi3EnterStepMode", "fmi3GetOutputDerivatives", "fmi3DoStep",
    "fmi3ActivateModelPartition",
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
        built = _with_win64(plant) and _with_win64(controller)
        if not built or min(plant.stat().st_mtime, controller.stat().st_mtime) < paths._newest_source_mtime():
            subprocess.run(["bash", str(paths.BUILD_SCRIPT), "--all-platforms", "--out", str(out)],
                           cwd=REPO, check=True)
    return {"plant": plant, "controller": controller}


@pytest.fixture(scope="module")
def harnesses() -> dict[str, dict[str, Path]]:
    """The importers (FMI 2.0 and 3.0) and the unwind probe's loader, each built for Linux (gcc, dlopen) and
    Windows (MinGW, LoadLibrary), and the test-only bcryptprimitives.dll stand-in next to
    the Windows programs (Wine 8 has none)."""
    programs = {source.stem: {"linux": build(source, windows=False), "windows": build(source, windows=True)}
                for source in (HARNESS_SOURCE, HARNESS3_SOURCE, PROBE_SOURCE)}
    run([MINGW_GCC, "-O2", "-Wall", "-Werror", "-shared", "-o", str(WORK / "win" / "bcryptprimitives.dll"),
         str(STANDIN_SOURCE), "-lbcrypt"])
    return programs


@pytest.fixture(scope="module")
def wine_env() -> dict[str, str]:
    assert shutil.which("wine"), "wine is missing (.ci/run installs Debian's wine)"
    env = dict(os.environ, WINEPREFIX=str(WORK / "wineprefix"), WINEDEBUG="-all",
               WINEDLLOVERRIDES="mscoree,mshtml=")
    env.pop("DISPLAY", None)
    run(["wineboot", "--init"], env=env, timeout=300)
    return env


def _plant_case(fmu: Path):
    """Valve 1 on supply and valve 2 on exhaust, switched over at 300 ms and back at 700 ms."""
    switched = [300 <= k < 700 for k in range(STEPS)]
    return plant_lists(fmu), plant_stdin((0.0, s, not s) for s in switched)


def _trajectory(output: str, n_real: int) -> list[list[float]]:
    rows = [line.split() for line in output.splitlines() if line[0].isdigit()]
    assert len(rows) == STEPS and all(row[1] == "0" for row in rows), "a step did not return fmi2OK"
    return [[from_bits(b) for b in row[2:2 + n_real]] for row in rows]


@pytest.fixture(scope="module")
def plant_runs(release_pair, harnesses, wine_env):
    fmu = release_pair["plant"]
    lists, stdin = _plant_case(fmu)
    args = arguments(fmu, STEP_SIZE, lists)
    linux = simulate(harnesses["fmi2_cs_harness"]["linux"], extract_binary(fmu, "linux64"), args, stdin)
    windows = simulate(harnesses["fmi2_cs_harness"]["windows"], extract_binary(fmu, "win64"), args, stdin, env=wine_env)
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
        dynamic = run(["objdump", "-T", str(extract_binary(fmu, "linux64"))]).stdout
        versions = {tuple(map(int, v.split("."))) for v in re.findall(r"\bGLIBC_(\d+(?:\.\d+)+)", dynamic)}
        assert versions, "no GLIBC symbol versions read"
        highest = max(versions)
        print(f"{fmu.name}: highest GLIBC symbol version {'.'.join(map(str, highest))}")
        assert highest <= (2, 17), f"{fmu.name} needs GLIBC_{'.'.join(map(str, highest))}"


def test_dlls_export_exactly_the_fmi2_cs_and_fmi3_functions(release_pair):
    for fmu in release_pair.values():
        table = run([MINGW_OBJDUMP, "-p", str(extract_binary(fmu, "win64"))]).stdout
        exports = table[table.index("[Ordinal/Name Pointer] Table"):].split("\n\n")[0]
        names = set(re.findall(r"^\s*\[\s*\d+\]\s+(\w+)$", exports, flags=re.M))
        print(f"{fmu.name}: win64 exports {len(names)} functions")
        assert len(FMI3_FUNCTIONS) == 75
        expected = FMI2_CS_FUNCTIONS | FMI3_FUNCTIONS
        assert names == expected, names ^ expected
        # panic=unwind: the DLL carries the unwinder that catch_unwind relies on.
        assert "_Unwind_RaiseException" in run([MINGW_OBJDUMP, "-t", str(extract_binary(fmu, "win64"))]).stdout


def test_documentation_names_each_platform_and_its_needs(release_pair):
    for fmu in release_pair.values():
        page = zipfile.ZipFile(fmu).read("documentation/index.html").decode()
        section = page[page.index("<h2>Platforms</h2>"):]
        section = section[:section.index("</table>")]
        assert re.search(r"<td>linux64</td>.*glibc 2\.17 or later", section)
        assert re.search(r"<td>win64</td>.*Windows 10 or later", section)
        # every DLL the binary imports is named
        win64 = re.search(r"<td>win64</td>.*", section).group(0)
        imports = re.findall(r"DLL Name: (\S+)", run([MINGW_OBJDUMP, "-p", str(extract_binary(fmu, "win64"))]).stdout)
        assert imports and all(dll in win64 for dll in imports), (imports, win64)


def test_plant_under_wine_is_bitwise_the_linux_library(plant_runs):
    linux, windows = plant_runs["linux"], plant_runs["windows"]
    n_real = len(plant_runs["lists"]["real-out"])
    trajectory = _trajectory(linux, n_real)
    # The run is not trivial: the piston moves one way, then back after the switch.
    x = [row[0] for row in trajectory]
    assert x[299] - x[0] > 1e-3 and x[699] < x[299] - 1e-3, (x[0], x[299], x[699])
    assert linux.splitlines()[-2:] == [f"nan-input {FMI2_ERROR}", "free ok"]
    assert windows == linux, _first_difference(linux, windows)


def test_plant_under_wine_is_bitwise_the_linux_library_over_20000_random_steps(release_pair, harnesses, wine_env):
    """20 s of random valve pairs held 5-400 ms and a random load force in alternate seconds:
    many more step-size decisions (each a libm pow) than the 1 s case."""
    import random

    rng = random.Random(7)
    commands, held, valves = [], 0, (False, False)
    for k in range(20000):
        if held <= 0:
            valves, held = rng.choice([(False, True), (True, False), (False, False), (True, True)]), rng.randint(5, 400)
        held -= 1
        commands.append((rng.uniform(-300.0, 300.0) if k % 2000 < 1000 else 0.0, *valves))
    fmu = release_pair["plant"]
    args, stdin = arguments(fmu, STEP_SIZE, plant_lists(fmu)), plant_stdin(commands)
    linux = simulate(harnesses["fmi2_cs_harness"]["linux"], extract_binary(fmu, "linux64"), args, stdin)
    windows = simulate(harnesses["fmi2_cs_harness"]["windows"], extract_binary(fmu, "win64"), args, stdin, env=wine_env)
    assert len(linux.splitlines()) == 20000 + 2 and linux.splitlines()[-1] == "free ok"
    assert windows == linux, _first_difference(linux, windows)


def test_controller_under_wine_is_bitwise_the_linux_library(release_pair, plant_runs, harnesses, wine_env):
    """The controller fed the plant's recorded trajectory, with the target below the piston for 500 ms, then above it."""
    fmu = release_pair["controller"]
    _trajectory(plant_runs["linux"], len(value_references(release_pair["plant"], "output", "Real")))
    lists = controller_lists(fmu)
    stdin = controller_stdin(release_pair["plant"], plant_runs["linux"], lambda k: 0.01 if k < 500 else 0.20)
    args = arguments(fmu, STEP_SIZE, lists)
    linux = simulate(harnesses["fmi2_cs_harness"]["linux"], extract_binary(fmu, "linux64"), args, stdin)
    windows = simulate(harnesses["fmi2_cs_harness"]["windows"], extract_binary(fmu, "win64"), args, stdin, env=wine_env)
    rows = [line.split() for line in linux.splitlines() if line[0].isdigit()]
    valve_states = {tuple(row[-len(lists["bool-out"]):]) for row in rows}
    assert len(rows) == STEPS and len(valve_states) > 1, "the controller never switched"
    assert linux.splitlines()[-2:] == [f"nan-input {FMI2_ERROR}", "free ok"]
    assert windows == linux, _first_difference(linux, windows)


def _fmi3_twin(fmu: Path) -> Path:
    """The FMI 3.0 FMU packed beside ``fmu`` (scripts/build-fmus.sh writes DIR/fmi3/)."""
    twin = fmu.parent / "fmi3" / fmu.name
    assert twin.is_file(), f"{twin} is missing: scripts/build-fmus.sh packs the FMI 3.0 pair beside the FMI 2.0 one"
    return twin


@pytest.mark.parametrize("which", ["plant", "controller"])
def test_fmi3_pair_under_wine_and_natively_is_bitwise_the_fmi2_run(which, release_pair, plant_runs, harnesses,
                                                                   wine_env):
    """The FMI 3.0 FMU's two binaries driven through fmi3InstantiateCoSimulation,
    fmi3SetFloat64/fmi3SetBoolean, fmi3DoStep and fmi3GetFloat64/Int32/Boolean give,
    line for line, the FMI 2.0 importer's output on the FMI 2.0 FMU (same value
    references), the NaN probe's fmi3Error included."""
    fmu2 = release_pair[which]
    fmu3 = _fmi3_twin(fmu2)
    md2, md3 = read_model_description(str(fmu2)), read_model_description(str(fmu3))
    assert md3.fmiVersion == "3.0" and md3.guid != md2.guid
    assert {v.name: v.valueReference for v in md3.modelVariables if v.causality != "independent"} == \
        {v.name: v.valueReference for v in md2.modelVariables}
    if which == "plant":
        args2, stdin, expected = plant_runs["args"], plant_runs["stdin"], plant_runs["linux"]
        lists = plant_runs["lists"]
    else:
        lists = controller_lists(fmu2)
        stdin = controller_stdin(release_pair["plant"], plant_runs["linux"], lambda k: 0.01 if k < 500 else 0.20)
        args2 = arguments(fmu2, STEP_SIZE, lists)
        expected = simulate(harnesses["fmi2_cs_harness"]["linux"], extract_binary(fmu2, "linux64"), args2, stdin)
    args3 = arguments(fmu3, STEP_SIZE, lists)
    assert args3[0] == md3.guid and args3[2:] == args2[2:]
    linux = simulate(harnesses["fmi3_cs_harness"]["linux"], extract_binary(fmu3, "linux64"), args3, stdin)
    windows = simulate(harnesses["fmi3_cs_harness"]["windows"], extract_binary(fmu3, "win64"), args3, stdin,
                       env=wine_env)
    assert len(linux.splitlines()) == STEPS + 2 and linux.splitlines()[-2:] == [f"nan-input {FMI2_ERROR}", "free ok"]
    assert linux == expected, _first_difference(expected, linux, ("FMI 2.0", "FMI 3.0"))
    assert windows == linux, _first_difference(linux, windows)
    # the FMI 2.0 importer refuses the FMI 3.0 token and the FMI 3.0 importer the FMI 2.0 GUID
    wrong = subprocess.run([str(harnesses["fmi3_cs_harness"]["linux"]), str(extract_binary(fmu3, "linux64")),
                            md2.guid, *args3[1:]], input=stdin, capture_output=True, text=True)
    assert wrong.returncode == 2 and "returned NULL" in wrong.stderr, wrong.stderr[-500:]


def test_release_linux64_is_bitwise_the_native_build(plant_runs, harnesses):
    """The glibc-2.17 .so gives the trajectory of the native build (dist/, linked against
    this machine's glibc) bit for bit."""
    native_fmu = paths.DIST / paths.PLANT_FMU_NAME
    if not native_fmu.is_file() or paths.fmus_stale():
        subprocess.run(["bash", str(paths.BUILD_SCRIPT)], cwd=REPO, check=True)
    native_lib = extract_binary(native_fmu, "linux64", folder="native")
    release_lib = extract_binary(plant_runs["fmu"], "linux64")
    assert native_lib.read_bytes() != release_lib.read_bytes(), f"{native_fmu} is not the native build"
    native = simulate(harnesses["fmi2_cs_harness"]["linux"], native_lib, plant_runs["args"], plant_runs["stdin"])
    assert native == plant_runs["linux"], _first_difference(native, plant_runs["linux"], ("native", "release"))


def test_a_panic_is_caught_inside_libraries_of_both_routes(harnesses, wine_env):
    """The FMUs turn panics into fmi2Error with catch_unwind; no input makes them panic,
    so a probe library built by the same route (scripts/platform-cargo.sh, the same
    profile) panics eight frames down and must catch it there, running every frame's drop."""
    bash = ["bash", str(REPO / "scripts" / "platform-cargo.sh")]
    build = ["build", "--profile", "fmu", "--locked", "-p", "unwind-probe"]
    run([*bash, "win64", *build], cwd=REPO)
    run([*bash, "linux64", *build], cwd=REPO)
    probe = harnesses["unwind_probe_main"]
    dll = REPO / "target" / "win64" / "x86_64-pc-windows-gnu" / "fmu" / "unwind_probe.dll"
    so = REPO / "target" / "x86_64-unknown-linux-gnu" / "fmu" / "libunwind_probe.so"
    assert simulate(probe["windows"], dll, [], "", env=wine_env) == "caught\n"
    assert simulate(probe["linux"], so, [], "") == "caught\n"


def test_packer_refuses_two_libraries_for_one_platform(release_pair, tmp_path):
    library = extract_binary(release_pair["plant"], "linux64")
    packer = REPO / "target" / "fmu" / "pack-pneumatic-actuator"
    result = subprocess.run([str(packer), str(library), str(library), str(tmp_path)], capture_output=True, text=True)
    assert result.returncode != 0 and "two libraries for the platform linux64" in result.stderr, result.stderr
    assert not list(tmp_path.iterdir())


def _first_difference(a: str, b: str, labels=("linux", "windows")) -> str:
    for k, (x, y) in enumerate(zip(a.splitlines(), b.splitlines())):
        if x != y:
            return f"first difference on output line {k + 1}:\n  {labels[0]}: {x}\n  {labels[1]}: {y}"
    return f"outputs differ in length: {len(a.splitlines())} vs {len(b.splitlines())} lines"
