"""What a strict importer reads from the packed FMUs (docs/interface.md): the naming rule,
ModelStructure, the tunable parameters, the metadata and a self-contained documentation
folder, byte-identical packs of one commit, and the largest safe communication step with
its warning. Everything is read from the .fmu files with fmpy, not from the Rust tables.
"""

from __future__ import annotations

import datetime
import os
import re
import subprocess
import time
import zipfile
from pathlib import Path

import pytest

from pneumatic_fmu.core import paths, scenarios
from pneumatic_fmu.core.fmu_model import FmuInfo
from pneumatic_fmu.core.paths import REPO
from pneumatic_fmu.masters.fmpy import FmpySlave
from pneumatic_fmu.studies import step_scan
from fmpy.fmi2 import fmi2True

WHICH = ("plant", "controller")
PACKERS = {"plant": "pack-pneumatic-actuator", "controller": "pack-dual-mode-controller"}


def _path(fmus, which) -> Path:
    return fmus[WHICH.index(which)]


def naming_problems(names_and_causalities: list[tuple[str, str]]) -> list[str]:
    """The naming rule of docs/interface.md, written again from its text: no name is both a
    variable and a prefix of another; every variable under one prefix has one causality."""
    names = {n for n, _ in names_and_causalities}
    first: dict[str, tuple[str, str]] = {}
    problems = []
    for name, causality in names_and_causalities:
        parts = name.split(".")
        for k in range(1, len(parts)):
            prefix = ".".join(parts[:k])
            if prefix in names:
                problems.append(f"{prefix} is a variable and the prefix of {name}")
            other = first.setdefault(prefix, (name, causality))
            if other[1] != causality:
                problems.append(f"{prefix}. holds {other[0]} ({other[1]}) and {name} ({causality})")
    return problems


def test_the_naming_rule_finds_the_old_clashes():
    assert naming_problems([("inPosition", "output"), ("inPosition.holdTime", "parameter")])
    assert naming_problems([("valve1.toExhaust", "input"), ("valve1.mdot", "output")])
    assert naming_problems([("target.x", "input"), ("target.tolerance", "parameter")])
    assert not naming_problems([("target.x", "input"), ("targetChange.threshold", "parameter")])


@pytest.mark.parametrize("which", WHICH)
def test_both_fmus_follow_the_naming_rule(fmus, which):
    md = FmuInfo.load(_path(fmus, which)).model_description
    assert md.variableNamingConvention == "structured"
    assert naming_problems([(v.name, v.causality) for v in md.modelVariables]) == []


def test_the_container_follows_the_rule_below_its_component_prefixes(fmus, tmp_path):
    """``plant.`` and ``controller.`` name components (blocks with inputs, outputs and
    parameters), below them each FMU's own names keep the rule."""
    md = FmuInfo.load(paths.DIST / paths.CONTAINER_NAME).model_description
    for role in WHICH:
        below = [(v.name[len(role) + 1:], v.causality) for v in md.modelVariables if v.name.startswith(role + ".")]
        assert below and naming_problems(below) == []


def test_the_coupling_interface_kept_its_names(fmus):
    plant, controller = (FmuInfo.load(p) for p in fmus)
    for name in ("valve1.toExhaust", "valve2.toExhaust"):
        assert (plant.var(name).causality, controller.var(name).causality) == ("input", "output")
    for name in ("piston.x", "piston.v", "chamber1.p", "chamber2.p"):
        assert (plant.var(name).causality, controller.var(name).causality) == ("output", "input")
    assert controller.var("target.x").causality == "input"


@pytest.mark.parametrize("which", WHICH)
def test_model_structure_as_fmpy_reads_it(fmus, which):
    """No output depends on an input at a communication point (no algebraic loop between
    the two); InitialUnknowns are exactly the calculated outputs, with declared lists."""
    from fmpy.validation import validate_fmu

    path = _path(fmus, which)
    problems = validate_fmu(str(path))
    print(f"fmpy validate_fmu({path.name}): {problems}")
    assert problems == []
    md = FmuInfo.load(path).model_description
    outputs = [v for v in md.modelVariables if v.causality == "output"]
    assert [u.variable for u in md.outputs] == outputs
    assert all(u.dependencies == [] and u.dependenciesKind == [] for u in md.outputs)
    assert [u.variable for u in md.initialUnknowns] == outputs
    for u in md.initialUnknowns:
        knowns = {d.causality for d in u.dependencies}
        assert knowns <= {"input", "parameter"} and set(u.dependenciesKind) <= {"dependent"}
        print(f"  {u.variable.name}: at the start depends on "
              f"{[d.name for d in u.dependencies if d.causality == 'input'] or 'no input'}"
              f"{' and the parameters' if 'parameter' in knowns else ''}")
    inputs_followed = {u.variable.name: sorted(d.name for d in u.dependencies if d.causality == "input")
                       for u in md.initialUnknowns if any(d.causality == "input" for d in u.dependencies)}
    expected = {"plant": {"piston.a": ["external.F"], "piston.F_friction": ["external.F"],
                          "piston.stuck": ["external.F"], "chamber1.mdot": ["valve1.toExhaust"],
                          "chamber2.mdot": ["valve2.toExhaust"],
                          "supply.mdot": ["valve1.toExhaust", "valve2.toExhaust"]},
                "controller": {}}[which]
    assert inputs_followed == expected
    if which == "controller":  # idle at the start whatever the parameters
        assert all(u.dependencies == [] for u in md.initialUnknowns)


def test_the_container_maps_the_components_dependencies(fmus):
    from fmpy.validation import validate_fmu

    path = paths.DIST / paths.CONTAINER_NAME
    assert validate_fmu(str(path)) == []
    md = FmuInfo.load(path).model_description
    assert md.outputs and all(u.dependencies == [] for u in md.outputs)
    by_name = {u.variable.name: u for u in md.initialUnknowns}
    # the container's own input external.F reaches the plant's initial acceleration; the
    # valve inputs are driven by the controller (only written at exit), so they are gone
    assert "plant.external.F" in [d.name for d in by_name["plant.piston.a"].dependencies]
    mdot = by_name["plant.chamber1.mdot"]
    assert not any(d.causality == "input" for d in mdot.dependencies)
    assert any(d.name == "plant.valve.firstDelay" for d in mdot.dependencies)
    assert all(by_name[f"controller.{n}"].dependencies == [] for n in ("mode", "valve1.toExhaust"))
    print("container InitialUnknowns with an input:",
          {n: [d.name for d in u.dependencies if d.causality == "input"] for n, u in by_name.items()
           if any(d.causality == "input" for d in u.dependencies)})


def test_tunable_and_fixed_parameters(fmus):
    plant, controller = (FmuInfo.load(p).model_description for p in fmus)
    tunable = {v.name for v in controller.modelVariables if v.variability == "tunable"}
    assert tunable == {"Ksw", "tau_c", "Kp", "arrival.xTolerance", "arrival.vTolerance", "targetChange.threshold"}
    assert all(v.causality == "parameter" for v in controller.modelVariables if v.variability == "tunable")
    assert not any(v.variability == "tunable" for v in plant.modelVariables)


def _sources_commit_time() -> datetime.datetime:
    epoch = paths.sources_commit_time()
    assert epoch is not None, "not a git checkout"
    return datetime.datetime.fromtimestamp(epoch, tz=datetime.timezone.utc)


@pytest.mark.parametrize("which", WHICH)
def test_metadata_and_a_self_contained_documentation_folder(fmus, which):
    path = _path(fmus, which)
    md = FmuInfo.load(path).model_description
    assert md.author == "pneumatic-fmu project"
    assert md.version == "0.1.0"
    assert md.copyright.startswith("Copyright (c) 2026")
    assert md.license.startswith("MIT OR Apache-2.0")
    stamp = datetime.datetime.fromisoformat(md.generationDateAndTime.replace("Z", "+00:00"))
    assert stamp == _sources_commit_time(), "generationDateAndTime is the commit time of the FMUs' sources"
    with zipfile.ZipFile(path) as zf:
        names = set(zf.namelist())
        html = zf.read("documentation/index.html").decode()
        assert zf.read("documentation/LICENSE-MIT.txt") == (REPO / "LICENSE-MIT").read_bytes()
        assert zf.read("documentation/LICENSE-APACHE.txt") == (REPO / "LICENSE-APACHE").read_bytes()
        xml = zf.read("modelDescription.xml").decode()
    links = re.findall(r'(?:href|src)="([^"]*)"', html)
    assert links, "the page links its licence texts"
    for link in links:
        assert "://" not in link and not link.startswith("/"), link
        assert f"documentation/{link}" in names, f"{link} is not in the FMU"
    for text in (html, xml):
        assert not re.search(r"[\w/]+\.md\b", text), "refers to a file of the repository"


@pytest.mark.parametrize("which", WHICH)
def test_two_packs_of_one_commit_are_byte_identical(fmus, which, tmp_path):
    """The packer run twice, a second apart, on the libraries the FMU under test holds, with
    the commit time scripts/build-fmus.sh gives it: the same bytes as each other and as the
    FMU (every platform it has)."""
    fmu = _path(fmus, which)
    with zipfile.ZipFile(fmu) as zf:
        binaries = [n for n in zf.namelist() if n.startswith("binaries/") and not n.endswith("/")]
        libraries = []
        for k, name in enumerate(binaries):  # the packer tells them apart by their headers
            libraries.append(tmp_path / f"library{k}")
            libraries[-1].write_bytes(zf.read(name))
    assert binaries, f"{fmu} holds no binary"
    env = {**os.environ, "SOURCE_DATE_EPOCH": str(int(_sources_commit_time().timestamp()))}
    packs = []
    for k in range(2):
        out = tmp_path / f"pack{k}"
        subprocess.run([str(REPO / "target" / "fmu" / PACKERS[which]), *map(str, libraries), str(out)],
                       check=True, env=env, capture_output=True)
        packs.append((out / fmu.name).read_bytes())
        time.sleep(1.1)
    assert packs[0] == packs[1]
    assert packs[0] == fmu.read_bytes(), f"{fmu} is not the pack of this commit"
    print(f"{fmu.name} ({', '.join(binaries)}): two packs identical, {len(packs[0])} bytes")


def test_old_parameter_names_in_a_scenario_file_still_work(tmp_path):
    (tmp_path / "old.toml").write_text(
        'table = "x"\n[case.OLD1]\nkind = "closed_loop"\ntarget = 0.1\n'
        '[case.OLD1.plant]\n"supply.p0" = 6e5\n"chamber1.p0" = 6e5\n'
        '[case.OLD1.controller]\n"inPosition.xTolerance" = 2e-3\n')
    with pytest.warns(DeprecationWarning) as renamed:
        case = scenarios.load_file(tmp_path / "old.toml")["OLD1"]
    assert sorted(str(w.message).split("] ")[1] for w in renamed) == [
        "chamber1.p0 is now called initial.p1", "inPosition.xTolerance is now called arrival.xTolerance",
        "supply.p0 is now called source.p0"]
    assert case.plant == {"source.p0": 6e5, "initial.p1": 6e5}
    assert case.controller == {"arrival.xTolerance": 2e-3}
    (tmp_path / "both.toml").write_text(
        'table = "x"\n[case.OLD2]\nkind = "closed_loop"\ntarget = 0.1\n'
        '[case.OLD2.plant]\n"supply.p0" = 6e5\n"source.p0" = 6e5\n')
    with pytest.raises(ValueError, match="sets both supply.p0 and its new name source.p0"), \
            pytest.warns(DeprecationWarning):
        scenarios.load_file(tmp_path / "both.toml")


def _largest_safe_step(controller_path) -> float:
    """LARGEST_SAFE_STEP as the controller's own page states it."""
    with zipfile.ZipFile(controller_path) as zf:
        html = zf.read("documentation/index.html").decode()
    return float(re.search(r"Largest safe communication step: ([\d.]+) ms", html).group(1)) * 1e-3


def test_the_documented_largest_safe_step_is_the_measured_one(fmus):
    """At the documented step all seven moves stay within +-1 mm over their final second;
    0.1 ms longer, at least one does not."""
    safe = _largest_safe_step(_path(fmus, "controller"))
    assert safe == pytest.approx(3.5e-3)
    at_safe = [step_scan.run(c, safe) for c in step_scan.CASES]
    longer = [step_scan.run(c, safe + 0.1e-3) for c in step_scan.CASES]
    for r in at_safe + longer:
        print(f"{r.case} at {r.step * 1e3:g} ms: max |x_d - x| over the final second {r.max_error * 1e3:.3f} mm")
    assert all(r.within_band for r in at_safe)
    assert not all(r.within_band for r in longer)


@pytest.mark.parametrize("step", [3.5e-3, 4e-3])
def test_fmpy_sees_the_long_step_warning(fmus, step):
    """Through fmpy with debug logging on: a step longer than the largest safe one returns
    fmi2Warning once, with the message in logStatusWarning; the safe step stays silent."""
    info = FmuInfo.load(_path(fmus, "controller"))
    slave = FmpySlave(info, "controller")
    try:
        slave.fmu.setDebugLogging(True, [])
        slave.setup({})
        slave.exit_initialization()
        fmu = slave.fmu  # fmpy's raw function returns the status (it raises only above fmi2Warning)
        statuses = [fmu.fmi2DoStep(fmu.component, k * step, step, fmi2True) for k in range(50)]
    finally:
        slave.close()
    warnings = [(s, c, m) for _, s, c, m in slave.messages if s == 1]
    print(f"step {step * 1e3:g} ms: statuses {sorted(set(statuses))}, warnings {warnings}")
    if step <= _largest_safe_step(info.path):
        assert set(statuses) == {0} and warnings == []
    else:
        assert statuses[0] == 1 and set(statuses[1:]) == {0}
        assert len(warnings) == 1 and warnings[0][1] == "logStatusWarning"
        assert "longer than the largest safe step" in warnings[0][2]
