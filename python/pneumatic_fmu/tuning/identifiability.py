"""What a linear(ised) fit can determine from its data, before it is solved.

A least-squares fit y ~ X theta has one answer only if the columns of X are independent
and the data pin every direction of theta down well above its noise. When they are not
(two regressors proportional over the whole record, say a friction term in |p1 - p2| on
a plant whose |p1 - p2| never changes while it slides), every point of a line or plane
fits equally well, and which one a solver returns depends on rounding: on the BLAS
kernel the CPU selects. This module finds such directions from the singular values of
the column-scaled regressor matrix, names the parameters they mix, and removes them by
fixing parameters from stated priors, in the order the caller gives, until the rest is
determined. What the data do fix (the identifiable combinations) is then what the fit
reports; what was fixed from a prior is reported beside it as a warning.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

# A direction whose singular value is below this fraction of the largest is numerically
# absent from the data: rank deficiency, whatever the noise.
RANK_RTOL = 1e-9
# A direction whose standard error (residual RMS / singular value, in the column-scaled
# parameters) exceeds this fraction of the scaled parameter vector's norm is not
# determined by the data to any useful accuracy.
SE_RTOL = 0.05
# A parameter takes part in an undetermined direction when its share of the direction
# (component of the unit vector in the column-scaled parameters) is at least this.
PARTICIPATION = 0.05


@dataclass
class Direction:
    """One undetermined direction of parameter space: moving the parameters by
    ``weights`` (in the caller's units, the first one's weight 1) times any amount leaves
    the fit (nearly) unchanged."""

    weights: dict[str, float]
    relative_singular_value: float  # s_k / s_max of the column-scaled matrix
    standard_error: float  # along the direction, in scaled units relative to |theta|

    def describe(self) -> str:
        terms = " ".join(f"{w:+.3g} {n}" for n, w in self.weights.items())
        return f"[{terms}] (s/s_max {self.relative_singular_value:.1e})"


@dataclass
class Identifiability:
    """The outcome of :func:`analyse`: which columns remain, which were fixed by a prior,
    and the undetermined directions that made it necessary."""

    names: list[str]
    singular_values: list[float]  # of the column-scaled matrix, all columns
    condition: float  # s_max / s_min of all columns (inf when rank deficient)
    undetermined: list[Direction]  # directions found before any prior was applied
    fixed: dict[str, float] = field(default_factory=dict)  # parameter -> prior value used
    kept: list[int] = field(default_factory=list)  # column indices fitted
    condition_kept: float = 1.0  # of the columns fitted
    warnings: list[str] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return not self.undetermined


def _scaled(X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    norms = np.linalg.norm(X, axis=0)
    norms = np.where(norms > 0, norms, 1.0)
    return X / norms, norms


def undetermined_directions(X: np.ndarray, y: np.ndarray, names: list[str],
                            theta: np.ndarray | None = None) -> tuple[list[Direction], np.ndarray]:
    """The directions of theta that the data do not determine, and the singular values.

    Linear fit: X is the regressor matrix and y the data. Nonlinear fit: X is the
    Jacobian of the model at the solution ``theta`` and y the residual there."""
    Xs, norms = _scaled(X)
    u, s, vt = np.linalg.svd(Xs, full_matrices=False)
    if s.size == 0 or s[0] == 0:
        return [Direction({n: 1.0 for n in names}, 0.0, np.inf)], s
    keep = s > RANK_RTOL * s[0]
    # Noise level and size of the solution from the well-determined part only.
    if theta is None:
        theta_s = vt[keep].T @ ((u[:, keep].T @ y) / s[keep])
        res = y - Xs @ theta_s
    else:
        theta_s, res = np.asarray(theta) * norms, y
    dof = max(len(y) - int(np.count_nonzero(keep)), 1)
    sigma = float(np.sqrt(res @ res / dof))
    size = max(float(np.linalg.norm(theta_s)), 1e-300)
    out = []
    for k in range(s.size):
        rel = float(s[k] / s[0])
        se = (sigma / s[k] / size) if s[k] > 0 else np.inf
        if rel < RANK_RTOL or se > SE_RTOL:
            # Who takes part is judged in the scaled parameters (each column's share of
            # the direction); the weights are given in the caller's units (theta =
            # theta_s / norms), the first participant's weight 1.
            part = [i for i in range(len(names)) if abs(vt[k, i]) >= PARTICIPATION]
            w = vt[k] / norms
            w = w / w[part[0]]
            out.append(Direction({names[i]: float(w[i]) for i in part}, rel, float(se)))
    return out, s


def analyse(X: np.ndarray, y: np.ndarray, names: list[str], priors: list[tuple[str, float]]) -> Identifiability:
    """Find the undetermined directions of y ~ X theta and fix parameters from ``priors``
    (name, value), in order, each only if it takes part in a direction still undetermined,
    until none is left. Raises ``ValueError`` naming the directions if the priors do not
    suffice; the caller turns it into its own error asking for the separating experiment."""
    dirs, s = undetermined_directions(X, y, names)
    cond = float(s[0] / s[-1]) if s.size and s[-1] > 0 else np.inf
    result = Identifiability(list(names), [float(v) for v in s], cond, dirs, kept=list(range(len(names))))
    if not dirs:
        result.condition_kept = cond
        return result
    fixed: dict[str, float] = {}
    remaining = dirs
    for name, value in priors:
        if not remaining:
            break
        if not any(name in d.weights for d in remaining):
            continue
        fixed[name] = value
        kept = [i for i, n in enumerate(names) if n not in fixed]
        y_adj = y - sum(X[:, names.index(n)] * v for n, v in fixed.items())
        remaining, s_kept = undetermined_directions(X[:, kept], y_adj, [names[i] for i in kept])
        result.kept = kept
        result.condition_kept = float(s_kept[0] / s_kept[-1]) if s_kept.size and s_kept[-1] > 0 else np.inf
    if remaining:
        raise ValueError("; ".join(d.describe() for d in remaining))
    result.fixed = fixed
    for d in dirs:
        result.warnings.append(
            f"the data do not determine {', '.join(d.weights)} separately "
            f"(direction {d.describe()}); fixed from the prior "
            + ", ".join(f"{n} = {v:g}" for n, v in fixed.items() if n in d.weights))
    return result


def resolve(solve, names: list[str], priors: list[tuple[str, float]]):
    """The nonlinear counterpart of :func:`analyse`: ``solve(fixed)`` fits every parameter
    of ``names`` not in ``fixed`` (name -> value) and returns ``(theta, jacobian,
    residual, payload)`` at its solution, theta and the Jacobian's columns in the order of
    ``names`` without the fixed ones. Parameters are fixed from ``priors`` in order, each
    only if it takes part in a direction the last solution leaves undetermined, and the
    fit is solved again, until none is left. Returns ``(payload, Identifiability)`` of
    the last solution; raises ``ValueError`` naming the directions no prior removes."""
    fixed: dict[str, float] = {}
    free = list(names)
    theta, jac, res, payload = solve(fixed)
    first, s = undetermined_directions(jac, res, free, theta)
    cond = float(s[0] / s[-1]) if s.size and s[-1] > 0 else np.inf
    result = Identifiability(list(names), [float(v) for v in s], cond, first, kept=list(range(len(names))))
    remaining = first
    for name, value in priors:
        if not remaining:
            break
        if not any(name in d.weights for d in remaining):
            continue
        fixed[name] = value
        free = [n for n in names if n not in fixed]
        theta, jac, res, payload = solve(dict(fixed))
        remaining, s = undetermined_directions(jac, res, free, theta)
    if remaining:
        raise ValueError("; ".join(d.describe() for d in remaining))
    result.fixed = fixed
    result.kept = [i for i, n in enumerate(names) if n not in fixed]
    result.condition_kept = float(s[0] / s[-1]) if s.size and s[-1] > 0 else np.inf
    for d in first:
        used = ", ".join(f"{n} = {v:g}" for n, v in fixed.items() if n in d.weights)
        result.warnings.append(
            f"the data do not determine {', '.join(d.weights)} separately "
            f"(direction {d.describe()}); fixed from the prior " + (used or "of another direction"))
    return payload, result
