"""System integration: ecos as a master, the SSP package in three SSP loaders, the container FMU.

The SSP and the container are written by scripts/build-system.py into a temporary directory
from the FMUs of the session. EXP12's values are the FMU defaults, so both packages are also
built for EXP21 (start 0.1 m, target 0.2 m): a loader that dropped the file's values would
end at 0.13 m there.
"""

from __future__ import annotations

import subprocess
import sys
import zipfile

import numpy as np
import pytest
from lxml import etree

from pneumatic_fmu.core import paths
from pneumatic_fmu.core.coupling import prepare_closed_loop
from pneumatic_fmu.core.fmu_model import FmuInfo
from pneumatic_fmu.core.paths import REPO
from pneumatic_fmu.masters.fmpy import FmuCallError
from pneumatic_fmu.systems import container, ssp

CASES = ("EXP12", "EXP21")
TOLERANCE = 1e-3  # the bound: each run ends within 1 mm of the target
SAME_TRAJECTORY = 0.1e-3  # bound between two runs of the same coupling


@pytest.fixture(scope="session")
def packages(fmus, tmp_path_factory):
    """packages(case) -> (SSP path, container FMU path) written by scripts/build-system.py."""
    out = tmp_path_factory.mktemp("system")
    built = {}

    def build(case: str):
        if case not in built:
            ssp_path, container_path = out / f"{case}.ssp", out / f"{case}.fmu"
            proc = subprocess.run([sys.executable, str(REPO / "scripts" / "build-system.py"), "--case", case,
                                   "--ssp", str(ssp_path), "--container", str(container_path)],
                                  capture_output=True, text=True, timeout=300)
            assert proc.returncode == 0, proc.stderr[-3000:]
            print(proc.stdout.strip())
            built[case] = ssp_path, container_path
        return built[case]

    return build


def _ssp(packages, case):
    return packages(case)[0]


def _container(packages, case):
    return packages(case)[1]


def _reference(run_case, case):
    """The fmpy master's run of ``case`` (scripts/run): the trajectory every package must match."""
    return run_case(case, master="fmpy")[0]


def _deviation(ref, t, x) -> float:
    idx = np.searchsorted(ref.t, t - 1e-9)
    assert np.allclose(ref.t[idx], t, atol=1e-9)
    return float(np.max(np.abs(ref.x[idx] - x)))


# ------------------------------------------------------------------------------------- ecos
def test_ecos_master_reports_a_refused_parameter(fmus):
    """ecos ignores FMI status codes; the ecos master still names the bad value and its range."""
    from pneumatic_fmu.masters import runner

    with pytest.raises(FmuCallError, match=r"load\.m = -1 is outside the allowed range"):
        runner.run("EXP12", master="ecos", overrides={"load.m": "-1"})


def test_scripts_run_master_ecos(fmus, tmp_path):
    proc = subprocess.run(["bash", str(REPO / "scripts" / "run"), "EXP12", "--master", "ecos",
                           "--no-plot", "--out", str(tmp_path)],
                          cwd=REPO, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "master ecos" in proc.stdout and "[FAIL]" not in proc.stdout, proc.stdout
    assert (tmp_path / "EXP12.csv").is_file()


# -------------------------------------------------------------------------------------- SSP
def test_ssp_is_valid_ssp_1_0(packages):
    """fmpy's own reader validates SystemStructure.ssd and every bound .ssv against the SSP 1.0
    schema files fmpy ships; the same schemas give no error on any XML document of the file."""
    from fmpy.ssp.ssd import read_ssd

    path = _ssp(packages, "EXP12")
    ssd = read_ssd(str(path), validate=True)
    assert ssd.version == "1.0" and ssd.name == paths.SYSTEM_NAME
    with zipfile.ZipFile(path) as zf:
        documents = {n: zf.read(n) for n in zf.namelist() if n.endswith((".ssd", ".ssv"))}
    assert ssp.SSD_FILE in documents and sum(n.endswith(".ssv") for n in documents) == 2
    for name, data in documents.items():
        kind = "ssd" if name.endswith(".ssd") else "ssv"
        errors = ssp.schema_errors(etree.fromstring(data), kind)
        print(f"{name}: {ssp.SCHEMAS[kind]}: {'valid' if not errors else errors}")
        assert errors == [], name


def test_ssp_schema_check_catches_an_invalid_document(packages):
    path = _ssp(packages, "EXP12")
    with zipfile.ZipFile(path) as zf:
        root = etree.fromstring(zf.read(ssp.SSD_FILE))
    connector = root.find(".//ssd:Connector", ssp.NS)
    del connector.attrib["kind"]  # required by the schema
    connector.set("kind", "sideways")
    errors = ssp.schema_errors(root, "ssd")
    assert errors and any("kind" in e for e in errors), errors


def test_ssp_holds_the_loop_of_the_masters(packages, all_scenarios):
    """Resources, connections and parameter values are those scripts/run uses for the case."""
    path = _ssp(packages, "EXP21")
    loop = prepare_closed_loop(all_scenarios["EXP21"])
    with zipfile.ZipFile(path) as zf:
        names = set(zf.namelist())
        for info in loop.fmus.values():
            assert zf.read(f"resources/{info.path.name}") == info.path.read_bytes()
        root = etree.fromstring(zf.read(ssp.SSD_FILE))
    assert all(n == ssp.SSD_FILE or n.startswith("resources/") for n in names)
    wired = {(c.get("startElement"), c.get("startConnector"), c.get("endElement"), c.get("endConnector"))
             for c in root.iterfind(".//ssd:Connection", ssp.NS)}
    assert wired == {(c.src, c.src_name, c.dst, c.dst_name) for c in loop.setup.connections}
    for role, values in ssp.parameters(path).items():
        info: FmuInfo = loop.fmus[role]
        written = {n: info.var(n).coerce(ssp.ssv_value(t, v)) for n, (t, v) in values.items()}
        assert written == loop.parameters(role)
    ex = ssp.experiment(path)
    assert (ex.start, ex.stop, ex.step, ex.parameter_set) == (0.0, loop.scenario.duration, loop.step, "EXP21")


@pytest.mark.parametrize("case", CASES)
@pytest.mark.parametrize("loader", list(ssp.LOADERS))
def test_ssp_runs_to_the_target(packages, run_case, all_scenarios, loader, case):
    path = _ssp(packages, case)
    run = ssp.simulate(path, loader)
    target = all_scenarios[case].target
    error = run.x[-1] - target
    dev = _deviation(_reference(run_case, case), run.t, run.x)
    print(f"SSP {case} in {loader}: t = {run.t[-1]:.3f} s, piston.x = {run.x[-1]:.6f} m, "
          f"error vs target {error * 1e3:+.4f} mm; max difference from scripts/run {dev:.3g} m")
    assert run.t[-1] == pytest.approx(all_scenarios[case].duration)
    assert abs(error) <= TOLERANCE
    assert dev <= SAME_TRAJECTORY
    if run.applied is not None:  # what the loader holds after initialisation is the file's values
        for role, values in ssp.parameters(path).items():
            assert run.applied[role] == {n: ssp.ssv_value(t, v) for n, (t, v) in values.items()}


# -------------------------------------------------------------------------------- container
def _simulate_container(path, **kw):
    from fmpy import simulate_fmu

    return simulate_fmu(str(path), output_interval=1e-3, output=["plant.piston.x", "controller.mode"], **kw)


def test_container_fmu_is_valid(packages, all_scenarios):
    from fmpy import read_model_description
    from fmpy.validation import validate_fmu

    path = _container(packages, "EXP12")
    problems = validate_fmu(str(path))
    print(f"fmpy validate_fmu({path.name}): {problems}")
    assert problems == []
    md = read_model_description(str(path))
    names = {v.name for v in md.modelVariables}
    loop = prepare_closed_loop(all_scenarios["EXP12"])
    for role, info in loop.fmus.items():  # every output of both FMUs is visible, prefixed
        assert {f"{role}.{v.name}" for v in info.outputs()} <= names
    # container binaries only for the platforms every FMU inside has a binary for
    assert container.platforms(path) == set.intersection(*(container.platforms(i.path) for i in loop.fmus.values()))
    assert container.platforms(path)


@pytest.mark.parametrize("case", CASES)
def test_container_fmu_runs_to_the_target(packages, run_case, all_scenarios, case):
    path = _container(packages, case)
    rows = _simulate_container(path)
    t, x = rows["time"][1:], rows["plant.piston.x"][1:]
    target = all_scenarios[case].target
    error = x[-1] - target
    dev = _deviation(_reference(run_case, case), t, x)
    print(f"container {case} in fmpy simulate_fmu: t = {t[-1]:.3f} s, plant.piston.x = {x[-1]:.6f} m, "
          f"error vs target {error * 1e3:+.4f} mm; max difference from scripts/run {dev:.3g} m")
    assert t[-1] == pytest.approx(all_scenarios[case].duration)
    assert abs(error) <= TOLERANCE
    assert dev <= SAME_TRAJECTORY


def test_container_parameters_are_live(packages, all_scenarios):
    """The EXP12 container set to EXP21's values through its own start values reaches EXP21's target."""
    other = prepare_closed_loop(all_scenarios["EXP21"])
    start_values = {f"{role}.{n}": v for role in other.fmus for n, v in other.parameters(role).items()}
    rows = _simulate_container(_container(packages, "EXP12"), start_values=start_values)
    assert rows["plant.piston.x"][0] == pytest.approx(other.scenario.start)
    assert abs(rows["plant.piston.x"][-1] - other.scenario.target) <= TOLERANCE
