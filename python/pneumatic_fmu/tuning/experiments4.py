"""The open-loop tests scheme 4's model needs beyond those of :mod:`experiments`.

Scheme 4 plans with a model of the whole actuator (chambers, orifices, friction with a
stick state, falling supply, valve dead times), so besides the strokes of section 4.3.1
it needs the chambers' own responses and the force that breaks the piston loose:

* :func:`supply_record`: the plant's start, closed mode (both chambers to supply) and at
  rest for a while: the supply pressure and how fast it falls.
* :func:`chamber_test`: the held-piston test of :func:`experiments.held_test` carried on
  to both fills, so that each chamber empties and fills once at its dead volume and once
  at its full-stroke volume, with the piston pressed into an end stop throughout.
* :func:`vent_test`: at rest off-centre in the closed mode, both chambers to exhaust. The
  smaller chamber empties faster, the pressure difference grows from zero, and the piston
  breaks loose when it leaves the band static friction holds: the break-away force from
  rest with both chambers near one pressure, not at the start of a stroke (where one
  chamber is at supply and the other falls). At supply pressure the force grows by up to
  tens of newtons per millisecond, so the break is placed inside its step
  (:func:`tune4.breakaway`).

Every test runs in a fresh instance, as those of :mod:`experiments`.
"""

from __future__ import annotations

from dataclasses import dataclass

from . import interface
from .experiments import HeldTest, _until_pressures_settle, come_to_rest_at_stop, come_to_rest_near
from .plant import PlantModel, Record

SUPPLY_RECORD = 2.0  # s of closed mode from the plant's start
VENT_MOVED = 1e-3  # m: a vent test ends once the piston has slid this far ...
VENT_T_MAX = 4.0  # s: ... or after this long vented
# A filled chamber follows the falling supply: its rate never drops below the supply's
# (0.17 bar/s on the thesis's rig, 3 % of the fastest rate of a full-stroke fill there).
FILL_SETTLED = 0.05
VENT_POSITIONS = (0.35, 0.65)  # fractions of the stroke: off-centre both ways, far from the stops


@dataclass
class ChamberTest(HeldTest):
    """:class:`HeldTest` (steps 1 and 2: the stop-side chamber, then the other, to exhaust)
    followed by step 3, the far chamber back to supply, and step 4, the stop-side chamber
    back to supply (the closed mode). In steps 3 and 4 the chamber at supply is the far
    one or both, so the force still presses the piston into the stop."""

    i_step3: int = 0
    i_step4: int = 0
    i_last: int = 0


@dataclass
class VentTest:
    """Both chambers vented at rest off-centre; ``i_move`` is the first row at which the
    piston moved (None: it held to the end)."""

    record: Record
    i_vent: int
    i_move: int | None
    x_rest: float


def supply_record(model: PlantModel, duration: float = SUPPLY_RECORD) -> Record:
    """Closed mode from the plant's start for ``duration`` s."""
    with model.run() as run:
        run.command(0)
        run.run_until(lambda r: False, duration)
        return run.record()


def chamber_test(model: PlantModel, end: int) -> ChamberTest:
    """Against the end stop on side ``end`` (-1 or +1): both chambers emptied and refilled
    one after the other (see :class:`ChamberTest`)."""
    with model.run() as run:
        come_to_rest_at_stop(run, end)
        near, far = (1, 2) if end < 0 else (2, 1)
        i1 = run.k
        run.command(end)  # stop-side chamber to exhaust: pressed into the stop
        _until_pressures_settle(run, (near,))
        i2 = run.k
        run.set_valves(interface.VENT_BOTH)
        _until_pressures_settle(run, (far,))
        i3 = run.k
        run.command(end)  # far chamber back to supply, the stop-side one still at exhaust
        _until_pressures_settle(run, (far,), frac=FILL_SETTLED)
        i4 = run.k
        run.command(0)  # stop-side chamber back to supply: the closed mode
        _until_pressures_settle(run, (near,), frac=FILL_SETTLED)
        rec = run.record()
    return ChamberTest(rec, end, i1, i2, i3, i_step3=i3, i_step4=i4, i_last=len(rec.t) - 1)


def vent_test(model: PlantModel, x_goal: float, k_brake: float) -> VentTest:
    """At rest near ``x_goal`` in the closed mode, then both chambers to exhaust until the
    piston has slid :data:`VENT_MOVED` or :data:`VENT_T_MAX` has passed."""
    with model.run() as run:
        x0 = come_to_rest_near(run, x_goal, k_brake)
        i_vent = run.k
        run.set_valves(interface.VENT_BOTH)
        run.run_until(lambda r: abs(r.x - x0) > VENT_MOVED, VENT_T_MAX)
        rec = run.record()
    moving = [k for k in range(i_vent, len(rec.t)) if rec.v[k] != 0.0 or abs(rec.x[k] - x0) > 1e-9]
    return VentTest(rec, i_vent, moving[0] if moving else None, x0)
