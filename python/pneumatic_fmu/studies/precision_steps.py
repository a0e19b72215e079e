"""The precision steps P1-P6 (scenarios/precision/steps.toml), read by the precision study
and by the scheme 4 measurements on other plants and with a wrong model, which that study
includes (:mod:`scheme4_plants`)."""

from __future__ import annotations

from pneumatic_fmu.core import paths, scenarios

STEPS_FILE = paths.SCENARIOS / "precision" / "steps.toml"


def steps() -> dict[str, scenarios.Scenario]:
    return scenarios.load_file(STEPS_FILE)
