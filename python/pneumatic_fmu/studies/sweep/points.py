"""Grids and Monte Carlo samples of a scenario's parameters as lists of points (parameter
name -> value), the input of :func:`pneumatic_fmu.studies.sweep.engine.run_points`.

Points: the product of the grids (each ``START:STOP:COUNT`` linear, ``:log`` geometric);
then, if there are samples, ``runs`` draws for each grid point (without samples ``runs``
repeats each point). A NAME is a ``--param`` name of ``pneumatic-fmu run``; several names
joined by commas take the same value (``initial.p1,initial.p2=...``). Distributions:
``uniform(low, high)``, ``normal(mean, sd)``, ``lognormal(median, sigma)`` (ln X normal with
mean ln(median) and standard deviation sigma), drawn with numpy's default generator seeded
with ``seed``, one draw after another in the order given, so a seed gives the same points
on every machine.
"""

from __future__ import annotations

import itertools
import math
import re
from dataclasses import dataclass
from typing import Any

import numpy as np

DISTRIBUTIONS = ("uniform", "normal", "lognormal")


@dataclass(frozen=True)
class Axis:
    """One swept quantity: the parameter names that take it and its values."""

    names: tuple[str, ...]
    values: tuple[float, ...]
    log: bool = False

    @property
    def label(self) -> str:
        return ",".join(self.names)


def _names(text: str, option: str) -> tuple[str, ...]:
    names = tuple(n.strip() for n in text.split(","))
    if not all(names):
        raise ValueError(f"{option}: empty parameter name in {text!r}")
    return names


def parse_grid(spec: str) -> Axis:
    """``NAME=START:STOP:COUNT[:log]`` -> an Axis (np.linspace / np.geomspace, both ends exact)."""
    m = re.fullmatch(r"\s*([^=]+)=([^:]+):([^:]+):(\d+)(:log)?\s*", spec)
    if not m:
        raise ValueError(f"--grid expects NAME=START:STOP:COUNT[:log], got {spec!r}")
    start, stop, count = float(m.group(2)), float(m.group(3)), int(m.group(4))
    if count < 1:
        raise ValueError(f"--grid {spec}: COUNT must be at least 1")
    if m.group(5):
        if start <= 0 or stop <= 0:
            raise ValueError(f"--grid {spec}: a log grid needs START and STOP > 0")
        values = np.geomspace(start, stop, count)
    else:
        values = np.linspace(start, stop, count)
    if count == 1:
        values = np.array([start])
    return Axis(_names(m.group(1), "--grid"), tuple(float(v) for v in values), bool(m.group(5)))


@dataclass(frozen=True)
class Sample:
    names: tuple[str, ...]
    dist: str
    a: float
    b: float

    @property
    def label(self) -> str:
        return ",".join(self.names)

    def draw(self, rng: np.random.Generator, n: int) -> np.ndarray:
        if self.dist == "uniform":
            return rng.uniform(self.a, self.b, n)
        if self.dist == "normal":
            return rng.normal(self.a, self.b, n)
        return np.exp(rng.normal(math.log(self.a), self.b, n))


def parse_sample(spec: str) -> Sample:
    """``NAME=DIST(a,b)`` -> a Sample."""
    m = re.fullmatch(r"\s*([^=]+)=\s*(\w+)\(\s*([^,()]+),\s*([^,()]+)\)\s*", spec)
    if not m or m.group(2) not in DISTRIBUTIONS:
        raise ValueError(f"--sample expects NAME=DIST(a,b) with DIST one of {', '.join(DISTRIBUTIONS)}, got {spec!r}")
    s = Sample(_names(m.group(1), "--sample"), m.group(2), float(m.group(3)), float(m.group(4)))
    if s.dist == "uniform" and not s.a < s.b:
        raise ValueError(f"--sample {spec}: uniform(low, high) needs low < high")
    if s.dist in ("normal", "lognormal") and not s.b > 0:
        raise ValueError(f"--sample {spec}: the spread must be > 0")
    if s.dist == "lognormal" and not s.a > 0:
        raise ValueError(f"--sample {spec}: lognormal(median, sigma) needs median > 0")
    return s


def make_points(grids: list[Axis], samples: list[Sample], runs: int, seed: int,
                fixed: dict[str, Any] | None = None) -> list[dict[str, Any]]:
    """Grid product x ``runs`` draws (or repeats), each point with the fixed values too."""
    if runs < 1:
        raise ValueError("--runs must be at least 1")
    names = [n for a in grids for n in a.names] + [n for s in samples for n in s.names] + list(fixed or {})
    duplicated = sorted({n for n in names if names.count(n) > 1})
    if duplicated:
        raise ValueError(f"parameters given more than once: {', '.join(duplicated)}")
    rng = np.random.default_rng(seed)
    draws = [s.draw(rng, runs) for s in samples]
    points = []
    for combo in itertools.product(*[a.values for a in grids]):
        for r in range(runs):
            p: dict[str, Any] = {}
            for axis, v in zip(grids, combo):
                p.update(dict.fromkeys(axis.names, v))
            for s, d in zip(samples, draws):
                p.update(dict.fromkeys(s.names, float(d[r])))
            p.update(fixed or {})
            points.append(p)
    return points
