"""The instruction-count gate (scripts/bench/instructions.py, run by scripts/test): its
comparison with the committed baseline fails a case more than 3 % over it and only then,
and the committed baseline holds every case the gate measures. The measurement itself
(callgrind over floor-master) runs in scripts/test, not here."""

from __future__ import annotations

import importlib

import pytest

from pneumatic_fmu.core import paths


@pytest.fixture(scope="module")
def gate():
    with pytest.MonkeyPatch.context() as mp:
        mp.syspath_prepend(str(paths.REPO / "scripts" / "bench"))
        yield importlib.import_module("instructions")


def test_a_rise_of_more_than_the_tolerance_fails(gate):
    baseline = {"coupled": 4000.0, "plant": 2500.0}
    failed, lines = gate.check({"coupled": 4000.0 * 1.031, "plant": 2500.0}, baseline)
    assert failed
    assert "FAIL" in lines[0] and "FAIL" not in lines[1]
    failed, lines = gate.check({"coupled": 4000.0, "plant": 2500.0 * 1.031}, baseline)
    assert failed and "FAIL" in lines[1]


def test_a_rise_within_the_tolerance_and_a_saving_pass(gate):
    baseline = {"coupled": 4000.0, "plant": 2500.0}
    failed, lines = gate.check({"coupled": 4000.0 * 1.029, "plant": 2500.0}, baseline)
    assert not failed and all(line.endswith(": ok") for line in lines)
    # a saving beyond the tolerance passes and says to lock it in
    failed, lines = gate.check({"coupled": 4000.0 * 0.9, "plant": 2500.0}, baseline)
    assert not failed and "--update" in lines[0]


def test_a_case_without_a_baseline_fails(gate):
    failed, lines = gate.check({"coupled": 4000.0, "plant": 2500.0}, {"coupled": 4000.0})
    assert failed and "no baseline" in lines[1]


def test_the_committed_baseline_covers_every_case(gate):
    baseline = gate.read_baseline()
    assert set(baseline) == set(gate.CASES)
    assert all(value > 0 for value in baseline.values())


def test_the_baseline_written_is_the_one_read(gate, tmp_path, monkeypatch):
    monkeypatch.setattr(gate, "BASELINE", tmp_path / "instructions.toml")
    gate.write_baseline({"coupled": 4321.25, "plant": 2765.5})
    assert gate.read_baseline() == {"coupled": 4321.2, "plant": 2765.5}
