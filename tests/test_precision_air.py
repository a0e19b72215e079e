"""Issue 25's air target on the project plant under every master setting of
docs/precision.md's coupling x communication step table: scheme 4 (defaults) draws at
most half the air of scheme 3 (EXP12's gains) on each step P1-P6, under Jacobi and
Gauss-Seidel at 0.25, 0.5, 1 and 2 ms (``supply.m`` at 3 s, native master; fmpy where it is
missing). Measured when written: 0.15-0.25 on P1-P3, P5 and P6, 0.40 on P4 (4.39-4.46 g
against 11.07-11.09 g); see docs/precision.md, "Air".
"""

from __future__ import annotations

import pytest

from pneumatic_fmu.studies.precision import MATRIX_COUPLINGS, MATRIX_STEPS

SETTINGS = [(c, h) for c in MATRIX_COUPLINGS for h in MATRIX_STEPS]
CASES = ["P1", "P2", "P3", "P4", "P5", "P6"]


@pytest.fixture(scope="module")
def precision(fmus):
    from pneumatic_fmu.studies import precision

    return precision


@pytest.mark.parametrize("cid", CASES)
@pytest.mark.parametrize("coupling,h", SETTINGS, ids=[f"{c}-{h * 1e3:g}ms" for c, h in SETTINGS])
def test_scheme4_draws_at_most_half_the_air_of_scheme3_under_this_coupling_and_step(precision, coupling, h, cid):
    step = precision.steps()[cid]
    a4, a3 = precision.air_ratio(step, "native", h, coupling)
    what = f"{cid}, {coupling}, {h * 1e3:g} ms"
    # both draw air (a plant without supply.m or a run that never moved would give 0)
    assert a3 > 1e-3 and a4 > 0.0, f"{what}: scheme 3 {a3 * 1e3:.2f} g, scheme 4 {a4 * 1e3:.2f} g"
    assert a4 <= precision.AIR_RATIO * a3, f"{what}: {a4 * 1e3:.2f} g vs {a3 * 1e3:.2f} g ({a4 / a3:.2f})"
