"""Scheme 4's chamber model (:mod:`chamber_model`) fitted to a plant's pressure records:
orifice areas, dead volumes, critical pressure ratio, polytropic exponent, exhaust
pressure and the two valve dead times, per piston area.

The records are the open-loop tests of the identification (held-piston fills and
exhausts at both stops, full and reversal strokes); the data are their chamber
pressures, with the piston's measured position and velocity driving the volume terms
and the valve commands (with the dead times being fitted) choosing the port. Each
record's rows are cut into pieces of ``horizon`` samples (50), each integrated from its
first measured pressure (sub-stepped, split at a valve's effect time inside a step),
and least squares (scipy) runs over the model-minus-measured pressures at every sample
of every piece. Short pieces keep an evaluation cheap (all pieces advance together, one
numpy step per sample of a piece) and an error of the model from accumulating over
seconds, while still asking the model for the pressure's course over 50 ms rather than
its next sample only; the ten parameters' Jacobian over ~30 000 samples takes a second or
two. :func:`simulate` checks the fitted model the other way, integrated over each whole
record.

Orifice areas are fitted per chamber and per path (supply, exhaust): the controller's
model has one of each, so their means are its values and their spread is reported.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import least_squares

from . import chamber_model
from .identifiability import Identifiability, resolve
from .plant import Record

SUPPLY1, SUPPLY2, EXHAUST1, EXHAUST2 = "A_supply/A[1]", "A_supply/A[2]", "A_exhaust/A[1]", "A_exhaust/A[2]"
B, DEAD1, DEAD2, POLY, P_EXHAUST, FIRST, SWITCH = ("b", "V_dead1/A", "V_dead2/A", "n", "p_exhaust",
                                                   "firstDelay", "switchDelay")
# Fitted; the exhaust pressure is measured (the settled level of a vented chamber) and given.
NAMES = [SUPPLY1, SUPPLY2, EXHAUST1, EXHAUST2, B, DEAD1, DEAD2, POLY, FIRST, SWITCH]
# Applied, in this order, only to a direction the records leave undetermined.
POLYTROPIC_PRIOR = 1.27  # Table 4.2, section 3.5.1
CRITICAL_RATIO_PRIOR = 0.3  # the thesis gives none; typical of small solenoid valves (section 3.3.2)
PRIORS = [(POLY, POLYTROPIC_PRIOR), (B, CRITICAL_RATIO_PRIOR)]
# Not fitted at all: T multiplies the orifice areas as sqrt(T) A_o and nothing else.
TEMPERATURE_PRIOR = 293.0  # K, Table 4.2

SUBSTEPS = 4
P_SCALE = 1e3  # Pa: residuals in kPa
EDGE_EPS = 1e-12  # s: a valve change this close to a sample instant is in effect at it
STOP_ZONE = 0.01  # fraction of the stroke next to each stop where a moving piston is left out
BOUNDS = {SUPPLY1: (1e-6, 1.0), SUPPLY2: (1e-6, 1.0), EXHAUST1: (1e-6, 1.0), EXHAUST2: (1e-6, 1.0),
          B: (0.0, 0.95), DEAD1: (1e-5, 10.0), DEAD2: (1e-5, 10.0), POLY: (1.0, 1.67),
          FIRST: (0.0, 1.0), SWITCH: (0.0, 1.0)}


@dataclass
class Supply:
    """The supply pressure as the controller's model has it: p0 falling at ``rate`` from
    the plant's start, never below the exhaust pressure."""

    p0: float  # Pa abs
    rate: float  # Pa/s

    def at(self, t: np.ndarray, p_exhaust: float) -> np.ndarray:
        return np.maximum(self.p0 - self.rate * t, p_exhaust)


def commands(rec: Record) -> list[tuple[float, tuple[bool, bool]]]:
    """The valve commands of a record: (time, (valve 1, valve 2) to exhaust) at every row
    where they change, the closed mode (both to supply) before the first row."""
    out, last = [], (False, False)
    for k in range(len(rec.t)):
        now = (bool(rec.valve1[k]), bool(rec.valve2[k]))
        if now != last:
            out.append((float(rec.t[k]), now))
            last = now
    return out


def effect_times(cmds: list[tuple[float, tuple[bool, bool]]], first: float,
                 switch: float) -> list[tuple[np.ndarray, np.ndarray]]:
    """Per valve, the times its changes take effect and the new positions: a change
    commanded while both valves are at supply with nothing pending (the closed mode)
    after ``first``, every other after ``switch``, never before the valve's previous
    change (the rule of the thesis's rig, section 3.5.1, that scheme 4 plans with)."""
    effective = [False, False]
    pending: list[list[tuple[float, bool]]] = [[], []]
    changes: list[list[tuple[float, bool]]] = [[], []]
    for t, want in cmds:
        for i in range(2):
            while pending[i] and pending[i][0][0] <= t + EDGE_EPS:
                effective[i] = pending[i].pop(0)[1]
        closed = not effective[0] and not effective[1] and not pending[0] and not pending[1]
        for i in range(2):
            commanded = pending[i][-1][1] if pending[i] else effective[i]
            if want[i] != commanded:
                earliest = pending[i][-1][0] if pending[i] else -np.inf
                te = max(t + (first if closed else switch), earliest)
                pending[i].append((te, want[i]))
                changes[i].append((te, want[i]))
    return [(np.array([c[0] for c in ch]), np.array([c[1] for c in ch], dtype=bool)) for ch in changes]


@dataclass
class _Rows:
    """The one-step data of one chamber of one record."""

    record: int
    chamber: int
    t0: np.ndarray
    h: np.ndarray
    p0: np.ndarray
    p1: np.ndarray
    length0: np.ndarray  # x for chamber 1, L - x for chamber 2 (the dead length is added)
    length1: np.ndarray
    w0: np.ndarray  # v for chamber 1, -v for chamber 2
    w1: np.ndarray


def _rows(rec: Record, index: int, chamber: int, x_lo: float, x_hi: float, select: bool) -> _Rows:
    """Every row of the record (``select`` False), or those the model describes: not the
    steps of a moving piston next to a stop (impacts) or of a reversal of motion."""
    t, x, v = rec.t, rec.x, rec.v
    p = rec.p1 if chamber == 1 else rec.p2
    zone = STOP_ZONE * (x_hi - x_lo)
    moving = (v[:-1] != 0.0) | (v[1:] != 0.0)
    near_stop = (np.minimum(x[:-1], x[1:]) < x_lo + zone) | (np.maximum(x[:-1], x[1:]) > x_hi - zone)
    keep = ~(moving & near_stop) & (v[:-1] * v[1:] >= 0.0) if select else np.ones(t.size - 1, dtype=bool)
    k = np.nonzero(keep)[0]
    ell = x if chamber == 1 else x_hi - x
    w = v if chamber == 1 else -v
    return _Rows(index, chamber, t[k], t[k + 1] - t[k], p[k], p[k + 1], ell[k], ell[k + 1], w[k], w[k + 1])


@dataclass
class ChamberFit:
    """The fitted figures (per piston area; the areas and volumes follow from a given A)."""

    values: dict[str, float]  # every name of NAMES, fitted or fixed from a prior
    identifiability: Identifiability
    temperature: float
    supply: Supply
    stroke: float
    rms_step_kpa: float  # RMS of the fit's residuals (pieces of ``horizon`` samples), kPa
    samples: int
    warnings: list[str] = field(default_factory=list)
    simulated_rms_kpa: dict[str, float] = field(default_factory=dict)  # output error per held record

    @property
    def fixed(self) -> dict[str, float]:
        return dict(self.identifiability.fixed)

    def a_supply(self) -> float:
        return 0.5 * (self.values[SUPPLY1] + self.values[SUPPLY2])

    def a_exhaust(self) -> float:
        return 0.5 * (self.values[EXHAUST1] + self.values[EXHAUST2])


class _Problem:
    """The stacked one-step data of every record and its residual function."""

    def __init__(self, records: list[Record], x_lo: float, x_hi: float, supply: Supply, select: bool = True):
        self.records = records
        self.cmds = [commands(r) for r in records]
        self.supply = supply
        self.stroke = x_hi
        parts = [_rows(r, i, c, x_lo, x_hi, select) for i, r in enumerate(records) for c in (1, 2)]
        self.parts = [p for p in parts if p.t0.size]
        cat = lambda name: np.concatenate([getattr(p, name) for p in self.parts])  # noqa: E731
        self.t0, self.h, self.p0, self.p1 = cat("t0"), cat("h"), cat("p0"), cat("p1")
        self.l0, self.l1, self.w0, self.w1 = cat("length0"), cat("length1"), cat("w0"), cat("w1")
        self.chamber = np.concatenate([np.full(p.t0.size, p.chamber) for p in self.parts])
        self.n = self.t0.size
        self._valves_key = None

    def _valves(self, first: float, switch: float):
        """Per row: the orifice path before and after the split point, and the split."""
        key = (first, switch)
        if key == self._valves_key:
            return self._valves_cache
        before, after, split = (np.empty(self.n, dtype=bool), np.empty(self.n, dtype=bool), np.empty(self.n))
        row = 0
        lines = {i: effect_times(c, first, switch) for i, c in enumerate(self.cmds)}
        for part in self.parts:
            times, states = lines[part.record][part.chamber - 1]
            m = part.t0.size
            idx = np.searchsorted(times, part.t0 + EDGE_EPS, side="right")
            st = np.concatenate(([False], states))
            b0 = st[idx]
            nxt = np.concatenate((times, [np.inf]))[idx]
            s = np.clip(nxt - part.t0, 0.0, part.h)
            b1 = np.where(s < part.h, np.concatenate((states, [False]))[idx], b0)
            before[row:row + m], after[row:row + m], split[row:row + m] = b0, b1, s
            row += m
        self._valves_key, self._valves_cache = key, (before, after, split)
        return before, after, split

    def predict(self, v: dict[str, float], temperature: float, rows=slice(None),
                p0: np.ndarray | None = None) -> np.ndarray:
        """The one-step predictions of ``rows`` (default all) from ``p0`` (default the
        measured pressures)."""
        before, after, split = (a[rows] for a in self._valves(v[FIRST], v[SWITCH]))
        t0, h = self.t0[rows], self.h[rows]
        one = self.chamber[rows] == 1
        dead = np.where(one, v[DEAD1], v[DEAD2])
        a_s = np.where(one, v[SUPPLY1], v[SUPPLY2])
        a_e = np.where(one, v[EXHAUST1], v[EXHAUST2])
        l0, w0 = self.l0[rows], self.w0[rows]
        dl, dw = self.l1[rows] - l0, self.w1[rows] - w0
        p = self.p0[rows] if p0 is None else p0
        cut = split / h
        for exhaust, f0, f1 in ((before, 0.0, cut), (after, cut, 1.0)):
            port = np.where(exhaust, v[P_EXHAUST], self.supply.at(t0 + 0.5 * (f0 + f1) * h, v[P_EXHAUST]))
            p = chamber_model.step(p, (f1 - f0) * h, np.where(exhaust, a_e, a_s), port, dead + l0 + f0 * dl,
                                   (f1 - f0) * dl, w0 + f0 * dw, (f1 - f0) * dw, v[B], v[POLY],
                                   temperature, SUBSTEPS)
        return p

    def chunks(self, horizon: int) -> np.ndarray:
        """Row indices (n_chunks, horizon), -1 padded: every run of consecutive kept rows of
        one chamber cut into pieces of at most ``horizon`` rows."""
        out = []
        row = 0
        for part in self.parts:
            m = part.t0.size
            idx = np.arange(row, row + m)
            # a gap in time (rows left out) starts a new run
            gaps = np.nonzero(np.abs(part.t0[1:] - (part.t0[:-1] + part.h[:-1])) > EDGE_EPS)[0] + 1
            for run in np.split(idx, gaps):
                for c in range(0, run.size, horizon):
                    piece = run[c:c + horizon]
                    out.append(np.concatenate((piece, np.full(horizon - piece.size, -1))))
            row += m
        return np.array(out, dtype=int)

    def residual(self, v: dict[str, float], temperature: float, chunks: np.ndarray) -> np.ndarray:
        """Each chunk integrated from its first measured pressure; (model - measured) at
        every row's end, kPa, in the order of the rows."""
        res = np.zeros(self.n)
        p = self.p0[chunks[:, 0]]
        for j in range(chunks.shape[1]):
            col = chunks[:, j]
            active = col >= 0
            rows = col[active]
            p_new = self.predict(v, temperature, rows, p[active])
            p[active] = p_new
            res[rows] = (p_new - self.p1[rows]) / P_SCALE
        return res

    def curves(self) -> list[tuple[int, int, np.ndarray]]:
        """(record, chamber, row indices) of each part."""
        out, row = [], 0
        for part in self.parts:
            out.append((part.record, part.chamber, np.arange(row, row + part.t0.size)))
            row += part.t0.size
        return out


def fit(records: list[Record], x_lo: float, x_hi: float, supply: Supply, p_exhaust: float,
        start: dict[str, float], temperature: float = TEMPERATURE_PRIOR, horizon: int = 50) -> ChamberFit:
    """Least squares of the piecewise predictions over ``records`` from the initial values
    ``start`` (every name of :data:`NAMES`), with the priors of :data:`PRIORS` for the
    directions the records leave undetermined (:func:`identifiability.resolve`)."""
    prob = _Problem(records, x_lo, x_hi, supply)
    chunks = prob.chunks(horizon)
    if prob.n < 100:
        raise ValueError("too few pressure samples for the chamber fit")

    def solve(fixed: dict[str, float]):
        free = [n for n in NAMES if n not in fixed]
        x0 = np.array([start[n] for n in free])
        lo = np.array([BOUNDS[n][0] for n in free])
        hi = np.array([BOUNDS[n][1] for n in free])
        x0 = np.clip(x0, lo + 1e-12 * np.abs(lo), hi)
        scale = np.maximum(np.abs(x0), [1e-3 if n in (FIRST, SWITCH) else 1e-6 for n in free])

        def values(x):
            d = {P_EXHAUST: p_exhaust, **fixed}
            d.update(zip(free, x))
            return d

        sol = least_squares(lambda x: prob.residual(values(x), temperature, chunks), x0, bounds=(lo, hi),
                            x_scale=scale, diff_step=1e-6, xtol=1e-10, ftol=1e-10, gtol=1e-10, max_nfev=200)
        return sol.x, sol.jac, sol.fun, (values(sol.x), sol)

    try:
        (vals, sol), ident = resolve(solve, NAMES, PRIORS)
    except ValueError as e:
        raise ValueError(f"the pressure records do not determine the chamber model: undetermined {e}") from None
    rms = float(np.sqrt(np.mean(sol.fun ** 2)))
    return ChamberFit(vals, ident, temperature, supply, x_hi, rms, prob.n, list(ident.warnings))


def simulate(records: list[Record], fit_: ChamberFit) -> list[tuple[int, int, np.ndarray, np.ndarray]]:
    """The fitted model integrated over each chamber of each record from its first
    pressure (output error), driven by the record's commands, position and velocity:
    (record, chamber, t, p) per chamber, all integrated together row by row."""
    prob = _Problem(records, 0.0, fit_.stroke, fit_.supply, select=False)
    curves = prob.curves()
    longest = max(rows.size for _, _, rows in curves)
    p = np.array([prob.p0[rows[0]] for _, _, rows in curves])
    out = [np.empty(rows.size + 1) for _, _, rows in curves]
    for o, pi in zip(out, p):
        o[0] = pi
    for j in range(longest):
        active = [c for c, (_, _, rows) in enumerate(curves) if j < rows.size]
        idx = np.array([curves[c][2][j] for c in active])
        p_new = prob.predict(fit_.values, fit_.temperature, idx, p[active])
        p[active] = p_new
        for c, pc in zip(active, p_new):
            out[c][j + 1] = pc
    return [(r, ch, np.concatenate((prob.t0[rows], [prob.t0[rows[-1]] + prob.h[rows[-1]]])), o)
            for (r, ch, rows), o in zip(curves, out)]
