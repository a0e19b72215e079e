"""The pip-installable distribution (pyproject.toml): build the wheel from the checkout,
install it with the pinned requirements into a fresh venv outside the checkout, and
co-simulate EXP12 through the installed commands and through the API, from a directory
that is not the checkout. All must give what ``scripts/run EXP12`` gives from the checkout:
the same metrics line and checks, the same metrics, the same trajectory (the CSV byte for
byte). The same for ``pip install -e .`` of the checkout into another fresh venv.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
PACKAGE = REPO / "python" / "pneumatic_fmu"

pytestmark = pytest.mark.slow


def _clean_env() -> dict[str, str]:
    """The environment without the checkout's Python path and FMU overrides."""
    env = {k: v for k, v in os.environ.items()
           if k not in ("PYTHONPATH", "VIRTUAL_ENV", "COSIM_PLANT_FMU", "COSIM_CONTROLLER_FMU")}
    env["MPLBACKEND"] = "Agg"
    return env


def _sh(cmd: list, cwd: Path, env: dict | None = None) -> str:
    proc = subprocess.run([str(c) for c in cmd], cwd=cwd, env=env, capture_output=True, text=True)
    assert proc.returncode == 0, f"{cmd} failed ({proc.returncode}):\n{proc.stdout}\n{proc.stderr}"
    return proc.stdout


def _metrics_and_checks(stdout: str) -> list[str]:
    """The lines of a run's output that hold results: the metrics line and the [PASS]/[FAIL]
    checks (not the wall time or the paths written)."""
    return [ln for ln in stdout.splitlines()
            if ln.startswith("EXP12:") or ln.lstrip().startswith(("[PASS]", "[FAIL]"))]


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("wheel")
    _sh([sys.executable, "-m", "pip", "wheel", "--no-deps", "--disable-pip-version-check",
         "--quiet", "-w", out, REPO], cwd=REPO)
    (whl,) = out.glob("pneumatic_fmu-*.whl")
    print(f"\nbuilt {whl.name}: {whl.stat().st_size / 1e6:.2f} MB")
    return whl


@pytest.fixture(scope="module")
def venv(wheel, tmp_path_factory) -> Path:
    """A fresh venv outside the checkout with the wheel and the pinned requirements."""
    return _fresh_venv(tmp_path_factory.mktemp("venv"), f"{wheel}[sweep]")


@pytest.fixture(scope="module")
def editable_venv(tmp_path_factory) -> Path:
    """A fresh venv outside the checkout with the checkout installed editable."""
    return _fresh_venv(tmp_path_factory.mktemp("editable"), "-e", REPO)


def _fresh_venv(root: Path, *install) -> Path:
    assert REPO not in root.parents
    env = _clean_env()
    _sh(["python3", "-m", "venv", root], cwd=root, env=env)
    _sh([root / "bin" / "python", "-m", "pip", "install", "--quiet", "--disable-pip-version-check",
         "-c", REPO / "requirements.txt", *install], cwd=root, env=env)
    return root


def _reference(tmp_path: Path) -> tuple[list[str], Path]:
    """``scripts/run EXP12`` in the checkout (with the FMUs the suite runs; scripts/test: the
    release pair, whose linux64 libraries the wheel holds too; docs/platforms.md: bitwise
    the native's): its metrics and check lines, and the directory of its CSV."""
    ref_dir = tmp_path / "checkout"
    ref = _sh([REPO / "scripts" / "run", "EXP12", "--no-plot", "--out", ref_dir], cwd=REPO)
    ref_lines = _metrics_and_checks(ref)
    assert len(ref_lines) >= 2 and not any("[FAIL]" in ln for ln in ref_lines)
    return ref_lines, ref_dir


def test_wheel_holds_both_fmus_for_every_platform(wheel):
    with zipfile.ZipFile(wheel) as whl:
        names = set(whl.namelist())
        tag = whl.read(next(n for n in names if n.endswith(".dist-info/WHEEL"))).decode()
        entry_points = whl.read(next(n for n in names if n.endswith("entry_points.txt"))).decode()
        fmus = {}
        for model in ("PneumaticActuator", "DualModeController"):
            for folder in ("", "fmi3/"):  # the FMI 2.0 and the FMI 3.0 pair
                with whl.open(f"pneumatic_fmu/fmus/{folder}{model}.fmu") as f, zipfile.ZipFile(f) as fmu:
                    fmus[folder + model] = set(fmu.namelist())
    assert "Tag: py3-none-any" in tag
    assert "pneumatic-fmu = pneumatic_fmu.cli:main" in entry_points
    for alias in ("run", "tune", "sweep"):
        assert f"pneumatic-{alias} = pneumatic_fmu.cli:{alias}" in entry_points
    for model, files in fmus.items():
        # each standard's names of the platforms
        linux, windows = ("x86_64-linux", "x86_64-windows") if model.startswith("fmi3/") else ("linux64", "win64")
        assert "modelDescription.xml" in files, model
        assert any(n.startswith(f"binaries/{linux}/") and n.endswith(".so") for n in files), model
        assert any(n.startswith(f"binaries/{windows}/") and n.endswith(".dll") for n in files), model
    scenarios = {p.relative_to(REPO).as_posix() for p in (REPO / "scenarios").rglob("*.toml")}
    assert {f"pneumatic_fmu/{s}" for s in scenarios} <= names
    assert "pneumatic_fmu/masters/runner.py" in names and "pneumatic_fmu/tuning/tune.py" in names
    assert "pneumatic_fmu/native/linux64/libnative_master.so" in names


def test_wheel_native_master_needs_glibc_2_17_at_most(wheel, tmp_path):
    """The native master is built as the FMUs' .so are (manylinux2014: glibc 2.17)."""
    import re

    with zipfile.ZipFile(wheel) as whl:
        library = Path(whl.extract("pneumatic_fmu/native/linux64/libnative_master.so", tmp_path))
    dynamic = _sh(["objdump", "-T", library], cwd=tmp_path)
    versions = {tuple(map(int, v.split("."))) for v in re.findall(r"\bGLIBC_(\d+(?:\.\d+)+)", dynamic)}
    assert versions, "no GLIBC symbol versions read"
    assert max(versions) <= (2, 17), sorted(versions)[-3:]


def test_installed_package_sweeps_on_its_native_master(venv, tmp_path):
    """The wheel's native master (built for glibc 2.17) is the one the installed package
    loads, so its sweeps run without fmpy in the loop and without the fallback notice."""
    code = ("from pneumatic_fmu.masters import native, registry\n"
            "print(native.unavailable_reason())\n"
            "print(native.library_path())\n"
            "print(type(registry.MASTERS['native']('jacobi')).__name__)\n")
    proc = subprocess.run([venv / "bin" / "python", "-c", code], cwd=tmp_path, env=_clean_env(),
                          capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    reason, path, master = proc.stdout.split("\n")[:3]
    assert reason == "None"
    assert Path(path).is_relative_to(venv) and path.endswith("pneumatic_fmu/native/linux64/libnative_master.so")
    assert master == "NativeMaster"
    assert "native master unavailable" not in proc.stderr


def test_wheel_ships_the_package_as_it_is_in_the_tree(wheel):
    """The wheel's Python modules are python/pneumatic_fmu's, file for file and byte for byte:
    nothing is copied from elsewhere or rewritten when the wheel is built."""
    with zipfile.ZipFile(wheel) as whl:
        shipped = {n: whl.read(n) for n in whl.namelist() if n.startswith("pneumatic_fmu/") and n.endswith(".py")}
    tree = {f"pneumatic_fmu/{p.relative_to(PACKAGE).as_posix()}": p.read_bytes() for p in PACKAGE.rglob("*.py")}
    assert set(shipped) == set(tree)
    assert [n for n in tree if shipped[n] != tree[n]] == []


def test_exp12_installed_matches_the_checkout(venv, run_case, tmp_path):
    from pneumatic_fmu.core import metrics

    ref_lines, ref_dir = _reference(tmp_path)
    env = _clean_env()
    # the installed command and its earlier name, from directories that are not the checkout
    for command in (["pneumatic-fmu", "run"], ["pneumatic-run"]):
        work = tmp_path / command[0]
        work.mkdir()
        cli = _sh([venv / "bin" / command[0], *command[1:], "EXP12"], cwd=work, env=env)
        print(f"\n$ {' '.join(command)} EXP12\n{cli}")
        assert _metrics_and_checks(cli) == ref_lines
        assert (work / "out" / "EXP12.csv").read_bytes() == (ref_dir / "EXP12.csv").read_bytes()
        assert (work / "out" / "EXP12.png").stat().st_size > 10_000

    # the API, with the installed FMUs given explicitly by fmu_path
    api = _sh([venv / "bin" / "python", "-c", """
import json, pneumatic_fmu
from pneumatic_fmu import fmu_path
plant, controller = fmu_path("PneumaticActuator"), fmu_path("DualModeController")
res, m = pneumatic_fmu.run("EXP12", plant_path=plant, controller_path=controller)
print(json.dumps({"files": [pneumatic_fmu.__file__, str(plant), str(controller)],
                  "metrics": m.as_dict()}))
"""], cwd=work, env=env)
    out = json.loads(api)
    assert all(Path(f).is_relative_to(venv) for f in out["files"]), out["files"]
    _, checkout = run_case("EXP12")  # the checkout's package in this process
    assert out["metrics"] == checkout.as_dict()
    assert metrics.fmt(metrics.Metrics(**out["metrics"])) == ref_lines[0]
    print(f"pneumatic_fmu.run('EXP12') == checkout: {ref_lines[0]}")


def test_editable_install_runs_exp12_as_the_checkout(editable_venv, tmp_path):
    """``pip install -e .`` into a fresh venv: ``pneumatic-fmu run EXP12`` from a directory
    that is not the checkout runs the checkout's sources on its FMUs and prints the lines of
    ``scripts/run EXP12`` (and writes its CSV)."""
    ref_lines, ref_dir = _reference(tmp_path)
    work = tmp_path / "elsewhere"
    work.mkdir()
    fmus = {k: os.environ[k] for k in ("COSIM_PLANT_FMU", "COSIM_CONTROLLER_FMU") if k in os.environ}
    env = {**_clean_env(), **fmus}  # the FMUs scripts/run used
    cli = _sh([editable_venv / "bin" / "pneumatic-fmu", "run", "EXP12", "--no-plot"], cwd=work, env=env)
    print(f"\n$ pneumatic-fmu run EXP12   (editable)\n{cli}")
    assert _metrics_and_checks(cli) == ref_lines
    assert (work / "out" / "EXP12.csv").read_bytes() == (ref_dir / "EXP12.csv").read_bytes()
    where = _sh([editable_venv / "bin" / "python", "-c", "import pneumatic_fmu; print(pneumatic_fmu.__file__)"],
                cwd=work, env=env)
    assert Path(where.strip()) == PACKAGE / "__init__.py"


def test_installed_tune_command(venv, tmp_path):
    """pneumatic-tune loads the whole tuning package (scipy, python-control) and names itself."""
    out = _sh([venv / "bin" / "pneumatic-tune", "--help"], cwd=tmp_path, env=_clean_env())
    assert out.startswith("usage: pneumatic-tune ")


def test_installed_sweep_runs_exp12_as_the_checkout(venv, run_case, tmp_path):
    """pneumatic-sweep on a LocalCluster: its run at EXP12's own tau_c (32 ms) has the
    checkout's EXP12 metrics."""
    import csv

    out = _sh([venv / "bin" / "pneumatic-sweep", "EXP12", "--grid", "tau_c=0.032:0.064:2",
               "--workers", "1", "--out", "out/g.csv", "--no-progress"], cwd=tmp_path, env=_clean_env())
    assert "0 failed" in out, out
    with open(tmp_path / "out" / "g.csv") as f:
        rows = {float(r["tau_c"]): r for r in csv.DictReader(f)}
    assert set(rows) == {0.032, 0.064}
    _, checkout = run_case("EXP12")
    expected = checkout.as_dict()
    row = rows[0.032]
    compared = [k for k in expected if k in row and k != "case"]
    assert {"settle_time_s", "overshoot_mm", "final_error_mm", "classification"} <= set(compared)
    for k in compared:
        v = expected[k]
        got = row[k] if isinstance(v, str) else (None if row[k] == "" else float(row[k]))
        assert got == v, (k, row[k], v)


def test_installed_errors_name_the_fix(venv, tmp_path):
    """An unknown FMU name, and a master whose extra is not installed, say what to do."""
    env = _clean_env()
    proc = subprocess.run([venv / "bin" / "python", "-c",
                           "import pneumatic_fmu; pneumatic_fmu.fmu_path('PneumaticActuatr')"],
                          cwd=tmp_path, env=env, capture_output=True, text=True)
    assert proc.returncode != 0
    assert "no FMU named 'PneumaticActuatr'; this package has PneumaticActuator, DualModeController" \
        in proc.stderr
    proc = subprocess.run([venv / "bin" / "pneumatic-run", "EXP12", "--master", "libcosim", "--no-plot"],
                          cwd=tmp_path, env=env, capture_output=True, text=True)
    assert proc.returncode != 0
    assert "pip install 'pneumatic-fmu[libcosim]'" in proc.stderr
