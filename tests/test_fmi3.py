"""The FMI 3.0 pair (``fmi3/`` beside the FMI 2.0 pair): the same model, declaration and
binaries as the FMI 2.0 FMUs, through FMI 3.0's functions, checked as importers see it:

* fmpy's FMI 3.0 validation (schema, variables, units, ModelStructure) reports nothing;
* the description is the FMI 2.0 one in FMI 3.0's terms: every variable with the same
  name, value reference, causality, variability, start and range, Real as Float64 and
  Integer as Int32, the independent variable ``time`` after them, an instantiationToken
  that is not the GUID, ModelStructure by value reference;
* fmusim, the Reference FMUs' simulator (where it is installed: ``$FMUSIM`` or
  ``~/.cache/fmusim/fmusim``), loads and runs both without a message;
* EXP12 and the brake cases (EXP22-EXP24) co-simulated with the FMI 3.0 pair in fmpy give
  trajectories bitwise equal to the FMI 2.0 pair's; ecos agrees (bitwise with its own FMI
  2.0 run, within round-off of fmpy), and so does the SSP package of the FMI 3.0 pair in
  ecos;
* fmi3InstantiateCoSimulation refuses Event Mode and early return with a message, and an
  error leaves the instance in Terminated, from which fmi3Reset recovers it.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import zipfile
from ctypes import CFUNCTYPE, c_char_p, c_int, c_void_p
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi3 import FMU3Slave
from fmpy.validation import validate_fmu

from pneumatic_fmu.core import paths, scenarios
from pneumatic_fmu.core.coupling import prepare_closed_loop
from pneumatic_fmu.core.fmu_model import FmuInfo
from pneumatic_fmu.masters.registry import run_closed_loop
from pneumatic_fmu.systems import ssp

WHICH = ["plant", "controller"]
BRAKE_CASES = ["EXP22", "EXP23", "EXP24"]


@pytest.fixture(scope="session")
def pairs(fmus) -> dict[int, dict[str, Path]]:
    """version -> role -> .fmu path: the FMI 2.0 pair of the session and its FMI 3.0 pair."""
    out = {v: {"plant": paths.plant_fmu(v), "controller": paths.controller_fmu(v)} for v in (2, 3)}
    for path in out[3].values():
        assert path.is_file(), f"{path} missing: scripts/build-fmus.sh writes the FMI 3.0 pair"
    return out


def _fmusim() -> Path | None:
    for candidate in (os.environ.get("FMUSIM"), Path.home() / ".cache" / "fmusim" / "fmusim"):
        if candidate and Path(candidate).is_file():
            return Path(candidate)
    return None


# --------------------------------------------------------------------------- files
@pytest.mark.parametrize("which", WHICH)
def test_fmpy_fmi3_validation_reports_nothing(pairs, which):
    assert validate_fmu(str(pairs[3][which])) == []


@pytest.mark.parametrize("which", WHICH)
def test_description_is_the_fmi2_one_in_fmi3_terms(pairs, which):
    md2, md3 = (read_model_description(str(pairs[v][which])) for v in (2, 3))
    assert (md2.fmiVersion, md3.fmiVersion) == ("2.0", "3.0")
    assert md3.instantiationToken.startswith("{") and md3.instantiationToken != md2.guid
    cs = md3.coSimulation
    assert cs.canGetAndSetFMUstate and cs.canSerializeFMUstate and cs.canHandleVariableCommunicationStepSize
    assert not cs.hasEventMode and not cs.mightReturnEarlyFromDoStep and not cs.providesIntermediateUpdate
    *own, time = md3.modelVariables
    assert (time.name, time.causality, time.type, time.valueReference) == ("time", "independent", "Float64", len(own))
    fmi3_type = {"Real": "Float64", "Integer": "Int32", "Boolean": "Boolean", "String": "String"}
    assert len(own) == len(md2.modelVariables)
    for v2, v3 in zip(md2.modelVariables, own):
        assert (v3.name, v3.valueReference, v3.causality, v3.variability, v3.initial) == \
            (v2.name, v2.valueReference, v2.causality, v2.variability, v2.initial), v2.name
        assert v3.type == fmi3_type[v2.type], v2.name
        assert (v3.start, v3.min, v3.max, v3.unit, v3.displayUnit) == \
            (v2.start, v2.min, v2.max, v2.unit, v2.displayUnit), v2.name
        assert v3.description == v2.description
    # ModelStructure: the same unknowns and dependencies, by value reference (= position)
    for name in ("outputs", "initialUnknowns"):
        u2, u3 = getattr(md2, name), getattr(md3, name)
        assert [u.variable.name for u in u3] == [u.variable.name for u in u2]
        assert [[d.name for d in u.dependencies] for u in u3] == [[d.name for d in u.dependencies] for u in u2]


@pytest.mark.parametrize("which", WHICH)
def test_both_pairs_carry_the_same_library_in_their_layouts(pairs, which):
    libraries = {}
    for version, folders in ((2, ("linux64", "win64")), (3, ("x86_64-linux", "x86_64-windows"))):
        with zipfile.ZipFile(pairs[version][which]) as zf:
            names = zf.namelist()
            libraries[version] = {n.split("/")[1]: zf.read(n) for n in names if n.startswith("binaries/")}
            assert "documentation/index.html" in names
            assert "FMI 2.0 or FMI 3.0" in zf.read("documentation/index.html").decode()
        assert set(libraries[version]) <= set(folders) and libraries[version], libraries[version].keys()
    for fmi2_folder, fmi3_folder in (("linux64", "x86_64-linux"), ("win64", "x86_64-windows")):
        assert libraries[2].get(fmi2_folder) == libraries[3].get(fmi3_folder)


# --------------------------------------------------------------------------- fmusim
@pytest.mark.parametrize("which", WHICH)
def test_fmusim_loads_and_runs_without_a_message(pairs, which, tmp_path):
    fmusim = _fmusim()
    if fmusim is None:
        pytest.skip("fmusim is not installed (the tools' README says how to build it)")
    out = tmp_path / "out.csv"
    # default settings, then with the FMU's logging on at warning level: nothing either way
    for extra in ([], ["--logging-on", "--log-level", "warning"]):
        proc = subprocess.run([str(fmusim), "--interface-type", "cs", "--output-interval", "0.001",
                               "--output-file", str(out), *extra, str(pairs[3][which])],
                              capture_output=True, text=True, timeout=120)
        assert proc.returncode == 0, proc.stderr
        assert proc.stdout == "" and proc.stderr == "", (extra, proc.stdout, proc.stderr)
        rows = out.read_text().splitlines()
        assert rows[0].startswith('"time"') and len(rows) == 2002  # 0 .. 2 s at 1 ms, the default experiment


def test_fmusim_is_refused_event_mode_with_the_reason(pairs, tmp_path):
    fmusim = _fmusim()
    if fmusim is None:
        pytest.skip("fmusim is not installed")
    proc = subprocess.run([str(fmusim), "--event-mode-used", "--logging-on", str(pairs[3]["controller"])],
                          capture_output=True, text=True, timeout=120, cwd=tmp_path)
    assert proc.returncode != 0
    assert "eventModeUsed = true, but DualModeController has no Event Mode" in proc.stdout + proc.stderr


# --------------------------------------------------------------------------- co-simulation
def _columns_bitwise_equal(a, b) -> list[str]:
    """Names of the columns whose values differ in any bit (NaN included)."""
    assert list(a.columns) == list(b.columns)
    return [k for k in a.columns
            if np.asarray(a.columns[k], dtype=float).tobytes() != np.asarray(b.columns[k], dtype=float).tobytes()]


@pytest.mark.parametrize("case", ["EXP12", *BRAKE_CASES])
def test_fmpy_trajectories_of_the_fmi3_pair_are_bitwise_the_fmi2_pairs(pairs, case):
    scn = scenarios.get(case)
    runs = {v: run_closed_loop(scn, "fmpy", plant_path=pairs[v]["plant"], controller_path=pairs[v]["controller"])
            for v in (2, 3)}
    assert len(runs[3].columns["time"]) == int(round(scn.duration / 1e-3)) + 1
    assert _columns_bitwise_equal(runs[2], runs[3]) == []


def test_ecos_runs_the_fmi3_pair_as_it_runs_the_fmi2_pair(pairs):
    pytest.importorskip("ecospy")
    scn = scenarios.get("EXP12")
    ecos = {v: run_closed_loop(scn, "ecos", plant_path=pairs[v]["plant"], controller_path=pairs[v]["controller"])
            for v in (2, 3)}
    assert _columns_bitwise_equal(ecos[2], ecos[3]) == []
    fmpy3 = run_closed_loop(scn, "fmpy", plant_path=pairs[3]["plant"], controller_path=pairs[3]["controller"])
    x_ecos, x_fmpy = (np.asarray(r.columns["piston.x"]) for r in (ecos[3], fmpy3))
    # ecos adds t + h in floating point where fmpy's master counts steps: round-off apart
    assert np.max(np.abs(x_ecos - x_fmpy)) < 1e-12


def test_the_ssp_of_the_fmi3_pair_runs_in_ecos_as_the_fmi2_one(pairs, tmp_path):
    pytest.importorskip("ecospy")
    scn = scenarios.get("EXP12")
    runs = {}
    for v in (2, 3):
        loop = prepare_closed_loop(scn, pairs[v]["plant"], pairs[v]["controller"])
        path = ssp.build(loop, tmp_path / f"fmi{v}" / "PneumaticPositioning.ssp")
        runs[v] = ssp.simulate(path, "ecos")
    assert runs[3].x.tobytes() == runs[2].x.tobytes()
    assert runs[3].applied == runs[2].applied


# --------------------------------------------------------------------------- the layer
class Fmi3:
    """One FMI 3.0 FMU through fmpy's FMU3Slave, its messages collected."""

    def __init__(self, path: Path):
        self.info = FmuInfo.load(path)
        self.messages: list[tuple[int, str, str]] = []
        self.fmu = FMU3Slave(guid=self.info.guid, unzipDirectory=self.info.unzipdir(),
                             modelIdentifier=self.info.model_identifier, instanceName="test")

    def instantiate(self, **flags) -> None:
        def log(env, status, category, message):
            self.messages.append((status, category.decode(), message.decode()))

        self.fmu.instantiate(loggingOn=True, logMessage=log, **flags)

    def close(self) -> None:
        if self.fmu.component:
            self.fmu.freeInstance()
        self.info.cleanup()


@pytest.mark.parametrize("flag", ["eventModeUsed", "earlyReturnAllowed"])
def test_instantiation_refuses_what_the_fmu_does_not_offer(pairs, flag):
    fmu = Fmi3(pairs[3]["plant"])
    try:
        with pytest.raises(Exception, match="Failed to instantiate"):
            fmu.instantiate(**{flag: True})
        assert any(status == 3 and f"{flag} = true" in text for status, _, text in fmu.messages), fmu.messages
    finally:
        fmu.close()


def test_an_error_leaves_the_instance_terminated_and_reset_recovers_it(pairs):
    fmu = Fmi3(pairs[3]["plant"])
    try:
        fmu.instantiate()
        f = fmu.fmu
        x = fmu.info.var("piston.x").vr
        f.enterInitializationMode(startTime=0.0)
        f.exitInitializationMode()
        f.doStep(0.0, 1e-3)
        with pytest.raises(FMICallException):
            f.setFloat64([fmu.info.var("external.F").vr], [float("nan")])
        assert any("external.F = NaN is not a finite number" in text for _, _, text in fmu.messages), fmu.messages
        # Terminated: values can be read, stepping is an illegal call
        assert f.getFloat64([x])[0] == pytest.approx(0.03, abs=1e-6)
        with pytest.raises(FMICallException):
            f.doStep(1e-3, 1e-3)
        assert any("fmi3DoStep: illegal call sequence: not allowed in state Terminated" in t for _, _, t in fmu.messages)
        f.reset()
        f.enterInitializationMode(startTime=0.0)
        f.exitInitializationMode()
        assert f.doStep(0.0, 1e-3)[3] == 1e-3  # lastSuccessfulTime
    finally:
        fmu.close()


# --------------------------------------------------------------------------- OMSimulator
def _omsimulator() -> Path | None:
    for candidate in (os.environ.get("OMSIMULATOR"), Path.home() / ".cache" / "omsimulator" / "bin" / "OMSimulator"):
        if candidate and Path(candidate).is_file():
            return Path(candidate)
    return None


def test_omsimulator_command_line_runs_the_ssp(pairs, tmp_path):
    """OpenModelica's SSP importer picks the system type from its own annotation; with it
    the package loads and runs (OMSimulator's FMI 3.0 import does not read FMI 3.0's
    InitialUnknown elements yet, so only the FMI 2.0 variant is run here)."""
    oms = _omsimulator()
    if oms is None:
        pytest.skip("OMSimulator is not installed (the tools' README says how to build it)")
    scn = scenarios.get("EXP12")
    loop = prepare_closed_loop(scn, pairs[2]["plant"], pairs[2]["controller"])
    path = ssp.build(loop, tmp_path / "PneumaticPositioning.ssp")
    proc = subprocess.run([str(oms), "--stopTime=3", "--resultFile=result.csv", str(path)],
                          capture_output=True, text=True, timeout=600, cwd=tmp_path)
    out = proc.stdout + proc.stderr
    assert proc.returncode == 0 and "error:" not in out and "warning:" not in out, out
    rows = (tmp_path / "result.csv").read_text().splitlines()
    names = rows[0].replace('"', "").split(",")
    col = next(i for i, n in enumerate(names) if n.endswith("plant.piston.x"))
    last = {}
    for row in rows[1:]:  # rows at a communication point; the last one per time counts
        cells = row.split(",")
        last[round(float(cells[0]) * 1000)] = float(cells[col])
    reference = ssp.simulate(path, "ecos")
    x = np.array([last[k] for k in np.round(reference.t * 1000).astype(int)])
    # the result file holds 12 significant digits
    assert np.max(np.abs(x - reference.x)) < 1e-11
