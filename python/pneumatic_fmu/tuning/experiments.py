"""The open-loop tests of section 4.3, run on the plant FMU through its valves only.

* :func:`full_stroke`: full thrust from the plant's initial rest state until the piston
  stops (an end stop): the stroke, the open-loop arrival time of a step.
* :func:`reversal_stroke`: Table 4.1's tests. The piston is brought to rest at a start
  position, accelerated at full thrust, and the valves are reversed at a switch point;
  the decelerating trajectory to the stop is what section 4.3.1 fits with a parabola.
* :func:`held_test`: section 4.3.2's measurement of tau_s, with the piston held by an end
  stop instead of a clamp at mid-stroke (see :class:`HeldTest`).

Every test runs in a fresh instance (:meth:`PlantModel.run`). A start position other
than the plant's own is reached with the valves alone (:func:`come_to_rest_near`):
full thrust toward it, reversed on a braking parabola, then the closed mode until the
piston is at rest with both chambers at supply, the thesis's initial condition.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import interface
from .plant import PlantError, PlantModel, PlantRun, Record

# A piston is "at rest" when |v| stays below REST_V for REST_TIME.
REST_V = 1e-4  # m/s
REST_TIME = 0.05  # s
MOVED = 1e-3  # m: a stroke that covered less than this did not move
STROKE_T_MAX = 20.0  # s: longest full stroke accepted
SETTLE_T_MAX = 3.0  # s: longest wait for rest in the closed mode
HELD_T_MAX = 6.0  # s: longest held-piston record


@dataclass
class Stroke:
    """One open-loop stroke: the record and the rows where its phases begin."""

    record: Record
    i_start: int  # first row of full thrust
    i_stop: int  # row where the piston stopped (velocity crossed zero or came to rest)
    direction: int  # +1 or -1
    i_reverse: int | None = None  # first row of the reversed command (reversal strokes)
    x_stop: float = float("nan")  # interpolated position where the velocity crossed zero

    @property
    def x_start(self) -> float:
        return float(self.record.x[self.i_start])

    @property
    def t_start(self) -> float:
        return float(self.record.t[self.i_start])


@dataclass
class HeldTest:
    """Section 4.3.2's valve steps with the piston held against an end stop.

    ``end`` is -1 for the stop at the low end (chamber 1 at its smallest), +1 for the
    high end. Step 1 exhausts the chamber on the stop's side (at its dead volume), which
    presses the piston into the stop; step 2 then exhausts the other chamber (at its
    full-stroke volume) too, and the force into the stop falls to zero, so the piston is
    held throughout. Each step is one chamber's response behind a held piston.
    """

    record: Record
    end: int
    i_step1: int  # first row with the stop-side chamber to exhaust
    i_step2: int  # first row with both chambers to exhaust
    i_end: int

    @property
    def displacement(self) -> float:
        """Largest distance the piston moved during the two steps, m."""
        x = self.record.x[self.i_step1:self.i_end + 1]
        return float(np.max(np.abs(x - x[0])))

    def chamber_steps(self) -> list[tuple[str, int, np.ndarray, np.ndarray]]:
        """(label, chamber, t from the step, p(step) - p(t)) for the two responses."""
        rec = self.record
        near, far = (1, 2) if self.end < 0 else (2, 1)
        out = []
        for label, chamber, i0, i1 in (("dead volume", near, self.i_step1, self.i_step2),
                                       ("full stroke", far, self.i_step2, self.i_end)):
            p = rec.p1 if chamber == 1 else rec.p2
            out.append((label, chamber, rec.t[i0:i1 + 1] - rec.t[i0], p[i0] - p[i0:i1 + 1]))
        return out


class _Rest:
    """Callable "has the piston been at rest for REST_TIME?" for :meth:`PlantRun.run_until`."""

    def __init__(self, run: PlantRun, v_rest: float = REST_V):
        self.n = max(1, int(round(REST_TIME / run.h)))
        self.v_rest = v_rest
        self.count = 0

    def __call__(self, run: PlantRun) -> bool:
        self.count = self.count + 1 if abs(run.v) < self.v_rest else 0
        return self.count >= self.n


def wait_for_rest(run: PlantRun, t_max: float = SETTLE_T_MAX) -> bool:
    """Closed mode (both chambers to supply) until the piston has come to rest and the
    chamber pressures have stopped equalising. True if it did within ``t_max``."""
    run.command(0)
    rest = _Rest(run)
    p_tol = 2e-3 * max(abs(run.p(1)), abs(run.p(2)), 1.0)

    def settled(r: PlantRun) -> bool:
        return rest(r) and abs(r.dp) < p_tol

    return run.run_until(settled, t_max)


def come_to_rest_near(run: PlantRun, x_goal: float, k_brake: float, tol: float = 2e-3) -> float:
    """Move the piston to rest near ``x_goal`` with the valves: full thrust toward it,
    reversed once the remaining distance is within ``k_brake v^2``, closed mode from the
    instant the velocity crosses zero. Returns where it came to rest (not exactly
    ``x_goal``: the closed mode lets it drift back a little)."""
    if abs(x_goal - run.x) > tol:
        c = 1 if x_goal > run.x else -1
        run.command(c)
        run.run_until(lambda r: c * (x_goal - r.x) <= max(k_brake * r.v * r.v, 0.0)
                      and c * r.v > 0 or c * (x_goal - r.x) <= 0, STROKE_T_MAX)
        run.command(-c)
        run.run_until(lambda r: c * r.v <= 0, STROKE_T_MAX)
    if not wait_for_rest(run):
        raise PlantError(f"the piston did not come to rest near x = {x_goal:.4f} m within "
                         f"{SETTLE_T_MAX} s of closed mode (v = {run.v:.3g} m/s)")
    return run.x


def _until_pressures_settle(run: PlantRun, chambers: tuple[int, ...] = (1, 2), frac: float = 0.01,
                            t_max: float = HELD_T_MAX) -> None:
    """Step until the watched chamber pressures change, over the last 50 ms (and at least
    0.1 s after the call), at less than ``frac`` of the fastest rate they showed since the
    call. A rate criterion, not a level one, so a slowly drooping supply does not keep a
    filled chamber from counting as settled."""
    n = max(1, int(round(0.05 / run.h)))
    t0 = run.t
    last = np.array([run.p(c) for c in chambers])
    incs: list[float] = []
    peak = [0.0]

    def settled(r: PlantRun) -> bool:
        nonlocal last
        now = np.array([r.p(c) for c in chambers])
        inc = float(np.max(np.abs(now - last)))
        last = now
        incs.append(inc)
        peak[0] = max(peak[0], inc)
        if len(incs) < n or r.t - t0 < 0.1:
            return False
        return float(np.mean(incs[-n:])) <= frac * peak[0]

    run.run_until(settled, t_max)


def come_to_rest_at_stop(run: PlantRun, end: int) -> float:
    """Full thrust toward the end stop on side ``end`` (-1 or +1) until the piston rests
    against it and the pressures have settled, then the closed mode until both chambers
    are at supply. Thrust is held until the far chamber has filled to supply, so the
    stop-side chamber, refilling in the closed mode, never pushes the piston off the stop."""
    _thrust_to_stop(run, end)
    _until_pressures_settle(run, (1 if end > 0 else 2,), frac=0.05, t_max=SETTLE_T_MAX)
    if not wait_for_rest(run):
        raise PlantError(f"the piston did not stay at rest at the {end:+d} end stop in the closed mode")
    return run.x


def _zero_crossing(rec: Record, i0: int, sign: int) -> tuple[int, float]:
    """First row >= i0 where sign * v <= 0, and the position interpolated at v = 0."""
    v = sign * rec.v
    idx = np.nonzero(v[i0:] <= 0)[0]
    if idx.size == 0:
        return len(v) - 1, float(rec.x[-1])
    j = i0 + int(idx[0])
    if j == 0 or v[j - 1] <= 0:
        return j, float(rec.x[j])
    f = v[j - 1] / (v[j - 1] - v[j])
    return j, float(rec.x[j - 1] + f * (rec.x[j] - rec.x[j - 1]))


def _thrust_to_stop(run: PlantRun, direction: int) -> None:
    """Full thrust in ``direction`` until the piston has moved and come to rest (an end
    stop), or has not moved at all within a second (already against it)."""
    x0, t0 = run.x, run.t
    run.command(direction)
    rest = _Rest(run)

    def stopped(r: PlantRun) -> bool:
        return rest(r) and (abs(r.x - x0) > MOVED or r.t - t0 > 1.0)

    if not run.run_until(stopped, STROKE_T_MAX):
        raise PlantError(f"full thrust {direction:+d}: the piston did not stop at an end stop within "
                         f"{STROKE_T_MAX} s (x = {run.x:.4f} m, v = {run.v:.3g} m/s)")


def full_stroke(model: PlantModel, direction: int) -> Stroke:
    """Full thrust in ``direction`` from the plant's initial rest state until the piston
    stops against an end stop (or does not move at all)."""
    with model.run() as run:
        if not wait_for_rest(run):
            raise PlantError("the plant's initial state is not at rest in the closed mode "
                             f"(v = {run.v:.3g} m/s after {SETTLE_T_MAX} s)")
        i0 = run.k
        _thrust_to_stop(run, direction)
        rec = run.record()
    return Stroke(rec, i0, len(rec.t) - 1, direction, x_stop=float(rec.x[-1]))


def reversal_stroke(model: PlantModel, x_start: float | None, x_reverse: float, k_brake: float,
                    direction: int = 1) -> Stroke:
    """Table 4.1's test: rest near ``x_start`` (None: against the end stop behind the
    stroke), full thrust in ``direction``, valves reversed at the first row past
    ``x_reverse``, recorded until the velocity crosses zero."""
    with model.run() as run:
        if x_start is None:
            come_to_rest_at_stop(run, -direction)
        else:
            come_to_rest_near(run, x_start, k_brake)
        i0 = run.k
        run.command(direction)
        if not run.run_until(lambda r: direction * (r.x - x_reverse) >= 0, STROKE_T_MAX):
            raise PlantError(f"reversal stroke from {x_start:.4f} m never reached {x_reverse:.4f} m")
        i_rev = run.k
        run.command(-direction)
        run.run_until(lambda r: direction * r.v <= 0, STROKE_T_MAX)
        run.command(0)
        run.step()
        rec = run.record()
    i_stop, x_stop = _zero_crossing(rec, i_rev, direction)
    return Stroke(rec, i0, i_stop, direction, i_reverse=i_rev, x_stop=x_stop)


def held_test(model: PlantModel, end: int) -> HeldTest:
    """The tau_s test with the piston held by an end stop (see :class:`HeldTest`):
    full thrust to the stop, closed mode until at rest with both chambers at supply,
    then the two exhaust steps."""
    with model.run() as run:
        come_to_rest_at_stop(run, end)
        i1 = run.k
        near, far = (1, 2) if end < 0 else (2, 1)
        run.command(end)  # stop-side chamber to exhaust: pressed into the stop
        _until_pressures_settle(run, (near,))
        i2 = run.k
        run.set_valves(interface.VENT_BOTH)
        _until_pressures_settle(run, (far,))
        rec = run.record()
    return HeldTest(rec, end, i1, i2, len(rec.t) - 1)
