"""Scheme 4 under the other coupling order and at other communication steps: the targets
of docs/precision.md without a parameter changed (issue 25, "robust to the master").

The controller's own master order is Jacobi at 1 ms (tests/test_precision.py). Here the
same FMUs run Gauss-Seidel (controller first: its command reaches the plant one step
earlier) and at 0.25, 0.5 and 2 ms, on the steps each of those settings missed before
scheme 4 measured its command latency and decided once per communication step: at
Gauss-Seidel 1 ms P4 settled late and switched 4 times in its last second, P5 switched
110 times, P6 settled 0.55 s late; at Jacobi 2 ms P2, P4, P5 and P6 switched 91-259 times
in their last second; at 0.25 ms Jacobi P4 and Gauss-Seidel P6 settled late. The runs go
through the native master (the fmpy master's calls in a compiled loop; fmpy where it is
missing).
"""

from __future__ import annotations

import pytest

SETTINGS = [("gauss-seidel", 1e-3), ("gauss-seidel", 0.5e-3), ("jacobi", 0.25e-3), ("jacobi", 2e-3)]
CASES = ["P2", "P4", "P5", "P6"]


@pytest.fixture(scope="module")
def precision(fmus):
    from pneumatic_fmu.studies import precision

    return precision


@pytest.mark.parametrize("cid", CASES)
@pytest.mark.parametrize("coupling,h", SETTINGS, ids=[f"{c}-{h * 1e3:g}ms" for c, h in SETTINGS])
def test_scheme4_meets_the_precision_targets_under_this_coupling_and_step(precision, coupling, h, cid):
    from pneumatic_fmu.masters import runner

    step = precision.steps()[cid]
    limit = precision.speed_limit(step)
    res, _ = runner.run(precision.with_scheme(step, 4), master="native", step=h, coupling=coupling)
    assert res.meta["coupling"] == coupling
    p = precision.measure(res, step.target)
    what = f"{cid}, {coupling}, {h * 1e3:g} ms"
    assert p.settle is not None, f"{what}: never settled within +-0.1 mm"
    assert p.settle <= limit + precision.SETTLE_MARGIN, f"{what}: settled at {p.settle:.3f} s, limit {limit:.3f} s"
    assert p.max_error_last <= precision.SETTLE_BAND, f"{what}: {p.max_error_last * 1e3:.3f} mm in the last 1 s"
    assert p.switches_last == 0, f"{what}: {p.switches_last} switches in the last 1 s"
    assert p.in_position is not None, f"{what}: inPosition false at the end"
