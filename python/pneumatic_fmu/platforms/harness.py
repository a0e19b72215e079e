"""Driving an FMU binary through the C importer tests/platform/fmi2_cs_harness.c, for the
platform tests (tests/test_platforms.py) and the platform benchmark
(scripts/bench/platforms.py): a tool of the checkout, whose C sources it compiles.

The importer is built for Linux (gcc, dlopen) and, with MinGW, for Windows (LoadLibrary,
run under Wine). Its inputs and outputs are IEEE 754 bit patterns, so runs on different
platforms can be compared bitwise.
"""

from __future__ import annotations

import shutil
import struct
import subprocess
import zipfile
from pathlib import Path

from fmpy import read_model_description

from pneumatic_fmu.core import paths

PLATFORM_DIR = paths.REPO / "tests" / "platform"
WORK = paths.REPO / "target" / "platform-tests"
MINGW_GCC = "x86_64-w64-mingw32-gcc"
C_FLAGS = ["-O2", "-std=c99", "-Wall", "-Wextra", "-Werror", f"-I{PLATFORM_DIR}"]
EXTENSIONS = {"linux64": "so", "win64": "dll"}


def run(cmd: list[str], **kw) -> subprocess.CompletedProcess:
    return subprocess.run(cmd, capture_output=True, text=True, check=True, **kw)


SANITIZER_FLAGS = ["-fsanitize=address,undefined", "-fno-omit-frame-pointer", "-fno-sanitize-recover=all"]


def build(source: Path, windows: bool, sanitized: bool = False) -> Path:
    """Compiles one C program of tests/platform/ into target/platform-tests/ (Windows
    programs into its win/ folder; Linux programs with AddressSanitizer and
    UndefinedBehaviorSanitizer into its sanitized/ folder)."""
    if not source.is_file():
        raise FileNotFoundError(f"{source}: the platform harness builds the C programs of a checkout's "
                                "tests/platform/")
    if sanitized:
        exe = WORK / "sanitized" / source.stem
        exe.parent.mkdir(parents=True, exist_ok=True)
        run(["gcc", *C_FLAGS, *SANITIZER_FLAGS, "-D_POSIX_C_SOURCE=200809L", "-o", str(exe), str(source), "-ldl"])
    elif windows:
        exe = WORK / "win" / f"{source.stem}.exe"
        exe.parent.mkdir(parents=True, exist_ok=True)
        run([MINGW_GCC, *C_FLAGS, "-o", str(exe), str(source)])
    else:
        exe = WORK / source.stem
        exe.parent.mkdir(parents=True, exist_ok=True)
        run(["gcc", *C_FLAGS, "-D_POSIX_C_SOURCE=200809L", "-o", str(exe), str(source), "-ldl"])
    return exe


# FMI 3.0's names of the two platforms' binaries folders (FMI 3.0 section 2.5.1.1).
FMI3_FOLDERS = {"linux64": "x86_64-linux", "win64": "x86_64-windows"}


def extract_binary(fmu: Path, platform: str, folder: str | None = None) -> Path:
    """The ``platform`` binary (linux64 or win64) of an .fmu of either standard
    (binaries/linux64/ or, in FMI 3.0, binaries/x86_64-linux/ ...), written to
    target/platform-tests/<folder or fmu stem-platform[-fmi3]>/."""
    md = read_model_description(str(fmu))
    fmi3 = md.fmiVersion.startswith("3")
    name = f"{md.coSimulation.modelIdentifier}.{EXTENSIONS[platform]}"
    default_folder = f"{fmu.stem}-{platform}" + ("-fmi3" if fmi3 else "")
    target = WORK / (folder or default_folder) / name
    target.parent.mkdir(parents=True, exist_ok=True)
    target.write_bytes(zipfile.ZipFile(fmu).read(f"binaries/{FMI3_FOLDERS[platform] if fmi3 else platform}/{name}"))
    return target


def value_references(fmu: Path, causality: str, kind: str) -> dict[str, int]:
    """{name: value reference} of the variables of one causality and type, in file order."""
    md = read_model_description(str(fmu))
    return {v.name: v.valueReference for v in md.modelVariables if v.causality == causality and v.type == kind}


def plant_lists(fmu: Path) -> dict[str, list[int]]:
    """The importer's lists for the plant: the force and both valve commands in, every output out."""
    bools = value_references(fmu, "input", "Boolean")
    return {
        "real-in": [value_references(fmu, "input", "Real")["external.F"]],
        "bool-in": [bools["valve1.toExhaust"], bools["valve2.toExhaust"]],
        "real-out": list(value_references(fmu, "output", "Real").values()),
        "bool-out": list(value_references(fmu, "output", "Boolean").values()),
    }


def plant_stdin(commands) -> str:
    """One input line per step from (external.F, valve1.toExhaust, valve2.toExhaust)."""
    return "".join(f"{bits(force)} {int(v1)} {int(v2)}\n" for force, v1, v2 in commands)


CONTROLLER_SIGNALS = ["target.x", "piston.x", "piston.v", "chamber1.p", "chamber2.p"]


def controller_lists(fmu: Path) -> dict[str, list[int]]:
    """The importer's lists for the controller: CONTROLLER_SIGNALS in, every output out."""
    reals = value_references(fmu, "input", "Real")
    if set(CONTROLLER_SIGNALS) != set(reals):
        raise ValueError(f"the controller's real inputs are {sorted(reals)}, not {CONTROLLER_SIGNALS}")
    return {
        "real-in": [reals[s] for s in CONTROLLER_SIGNALS],
        "real-out": list(value_references(fmu, "output", "Real").values()),
        "int-out": list(value_references(fmu, "output", "Integer").values()),
        "bool-out": list(value_references(fmu, "output", "Boolean").values()),
    }


def controller_stdin(plant_fmu: Path, plant_output: str, target) -> str:
    """The controller's input lines from the importer's plant trajectory (``plant_output``,
    the plant run with :func:`plant_lists`), the target at step k being ``target(k)``."""
    plant_out = list(value_references(plant_fmu, "output", "Real"))
    column = {name: i for i, name in enumerate(plant_out)}
    lines = []
    for k, line in enumerate(ln for ln in plant_output.splitlines() if ln[0].isdigit()):
        row = [from_bits(b) for b in line.split()[2:2 + len(plant_out)]]
        lines.append(" ".join(bits(target(k) if s == "target.x" else row[column[s]]) for s in CONTROLLER_SIGNALS))
    return "\n".join(lines) + "\n"


def arguments(fmu: Path, step_size: float, lists: dict[str, list[int]]) -> list[str]:
    """GUID (FMI 3.0: instantiationToken, which fmpy reads as ``guid``), resource URI (FMI
    3.0: resource path), step size and the value reference lists (real-in=..., ...)."""
    md = read_model_description(str(fmu))
    resources = "/" if md.fmiVersion.startswith("3") else "file:///"
    return [md.guid, resources, repr(step_size)] + [
        f"{key}={','.join(map(str, vrs))}" for key, vrs in lists.items() if vrs
    ]


def bits(x: float) -> str:
    return struct.pack(">d", x).hex()


def from_bits(pattern: str) -> float:
    return struct.unpack(">d", bytes.fromhex(pattern))[0]


def simulate(harness: Path, library: Path, args: list[str], stdin: str, env=None, timeout: float = 300) -> str:
    """The importer's stdout; a Windows .exe runs under Wine with the library copied next
    to it, where Wine's loader looks first."""
    cmd = [str(harness), str(library), *args]
    if harness.suffix == ".exe":
        shutil.copy(library, harness.parent / library.name)
        cmd = ["wine", str(harness), library.name, *args]
    result = subprocess.run(cmd, input=stdin, capture_output=True, text=True, env=env, cwd=harness.parent,
                            timeout=timeout)
    if result.returncode != 0:
        raise AssertionError(f"{cmd[0]} failed ({result.returncode}):\n{result.stderr[-3000:]}")
    return result.stdout
