"""Both FMUs' Linux libraries under a C importer built with AddressSanitizer and
UndefinedBehaviorSanitizer (tests/platform/fmi2_cs_harness.c, ``-fsanitize=address,undefined``).

The FMU libraries themselves are not instrumented (Rust), but the sanitizers' runtime
watches every allocation and free they make through the C library, every buffer the
importer hands them (inputs, outputs, FMU-state bytes) and the importer's own code, and
LeakSanitizer checks at exit that nothing allocated is left. Each FMU runs a trajectory
(1,000 steps, bitwise the unsanitized importer's) and then the harness's misuse cases: a
wrong GUID, NULL callbacks and names, another program's memory as an instance and as an FMU
state, calls out of order, NULL arrays, unknown value references, NaN and negative step
sizes, time going back, garbage, empty, damaged and short FMU-state buffers, and recovery
by fmi2Reset after an error. Every case must be refused (fmi2Error or a NULL instance),
and the run must end with the sanitizers silent.
"""

from __future__ import annotations

import os
import shutil

import pytest

from pneumatic_fmu.core import paths
from pneumatic_fmu.platforms.harness import (
    PLATFORM_DIR, arguments, build, controller_lists, controller_stdin, extract_binary, plant_lists, plant_stdin,
    simulate,
)

FMI2_OK, FMI2_ERROR = 0, 3
NULL_INSTANCE = 0
STEPS = 1000
STEP_SIZE = 0.001
# case -> what the FMU must answer (the status, or 0 for a NULL instance)
EXPECTED = {
    "instantiate-wrong-guid": NULL_INSTANCE,
    "instantiate-null-callbacks": NULL_INSTANCE,
    "instantiate-null-name": NULL_INSTANCE,
    "free-null": FMI2_OK,
    "do-step-foreign-instance": FMI2_ERROR,
    "get-real-foreign-instance": FMI2_ERROR,
    "do-step-before-initialisation": FMI2_ERROR,
    "set-real-null-values": FMI2_ERROR,
    "get-real-null-references": FMI2_ERROR,
    "get-real-unknown-reference": FMI2_ERROR,
    "set-real-nan": FMI2_ERROR,
    "get-string-unknown-reference": FMI2_ERROR,
    "debug-logging-null-category": FMI2_ERROR,
    "do-step-negative-size": FMI2_ERROR,
    "do-step-nan-size": FMI2_ERROR,
    "do-step-time-back": FMI2_ERROR,
    "deserialize-garbage": FMI2_ERROR,
    "deserialize-empty": FMI2_ERROR,
    "set-foreign-state": FMI2_ERROR,
    "serialize-short-buffer": FMI2_ERROR,
    "deserialize-damaged": FMI2_ERROR,
    # fmi2FreeFMUstate of a state already freed: the first call set it to NULL, and freeing
    # NULL is allowed (FMI 2.0 section 2.1.8)
    "free-state-twice": FMI2_OK,
    "after-error-do-step": FMI2_ERROR,
    # FMI 2.0 section 2.1.3: after fmi2Error, fmi2Get... may still be called for debugging
    "after-error-get-real": FMI2_OK,
    "recovered": FMI2_OK,
}
SANITIZER_ENV = {
    "ASAN_OPTIONS": "detect_leaks=1:halt_on_error=1:detect_stack_use_after_return=1:strict_string_checks=1",
    "UBSAN_OPTIONS": "print_stacktrace=1:halt_on_error=1",
}

pytestmark = pytest.mark.skipif(shutil.which("gcc") is None, reason="gcc is needed for the sanitized importer")


@pytest.fixture(scope="module")
def importers():
    source = PLATFORM_DIR / "fmi2_cs_harness.c"
    return {"plain": build(source, windows=False), "sanitized": build(source, windows=False, sanitized=True)}


@pytest.fixture(scope="module")
def pair() -> dict:
    """The FMUs the suite runs (scripts/test: the release pair) and their Linux libraries."""
    plant, controller = paths.plant_fmu(), paths.controller_fmu()
    return {"plant": plant, "controller": controller,
            "plant_lib": extract_binary(plant, "linux64", "sanitized-plant"),
            "controller_lib": extract_binary(controller, "linux64", "sanitized-controller")}


def _sanitized_run(importers, library, args, stdin) -> tuple[str, str]:
    env = dict(os.environ, **SANITIZER_ENV)
    plain = simulate(importers["plain"], library, args, stdin)
    sanitized = simulate(importers["sanitized"], library, [*args, "misuse=1"], stdin, env=env)
    trajectory = [ln for ln in sanitized.splitlines() if not ln.startswith("misuse ")]
    assert trajectory == plain.splitlines(), "the sanitized importer's trajectory differs from the plain one's"
    return plain, sanitized


def _misuse_answers(output: str) -> dict[str, int]:
    answers = {}
    for line in output.splitlines():
        if line.startswith("misuse "):
            _, case, status = line.split()
            answers[case] = int(status)
    return answers


@pytest.fixture(scope="module")
def plant_run(importers, pair):
    switched = [300 <= k < 700 for k in range(STEPS)]
    args = arguments(pair["plant"], STEP_SIZE, plant_lists(pair["plant"]))
    return _sanitized_run(importers, pair["plant_lib"], args, plant_stdin((0.0, s, not s) for s in switched))


def test_plant_under_the_sanitizers_refuses_every_misuse(plant_run):
    plain, sanitized = plant_run
    assert len([ln for ln in plain.splitlines() if ln[0].isdigit()]) == STEPS
    assert _misuse_answers(sanitized) == EXPECTED


def test_controller_under_the_sanitizers_refuses_every_misuse(importers, pair, plant_run):
    """The controller fed the plant's trajectory, target below the piston, then above it."""
    lists = controller_lists(pair["controller"])
    stdin = controller_stdin(pair["plant"], plant_run[0], lambda k: 0.01 if k < 500 else 0.20)
    plain, sanitized = _sanitized_run(importers, pair["controller_lib"], arguments(pair["controller"], STEP_SIZE, lists),
                                      stdin)
    rows = [ln.split() for ln in plain.splitlines() if ln[0].isdigit()]
    assert len(rows) == STEPS and len({tuple(r[-len(lists["bool-out"]):]) for r in rows}) > 1, "it never switched"
    assert _misuse_answers(sanitized) == EXPECTED


def test_the_sanitizers_are_on(importers, pair, tmp_path):
    """The sanitizers do report here: a program built the same way that loses 64 bytes fails
    under LeakSanitizer, so the silence above means something."""
    probe = tmp_path / "leak.c"
    probe.write_text("#include <stdlib.h>\nvoid *volatile kept;\n"
                     "int main(void) { kept = malloc(64); kept = 0; return 0; }\n")
    exe = build(probe, windows=False, sanitized=True)
    with pytest.raises(AssertionError, match="LeakSanitizer"):
        simulate(exe, pair["plant_lib"], [], "", env=dict(os.environ, **SANITIZER_ENV))
