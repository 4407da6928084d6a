"""The local polish of a study's front, after its generations: a pattern search along the constraints that
bind on the front.

On the Pareto designs g1 binds (the base radius R sin(alpha1), or R sin(gamma), at R0) and the deflection
constraints g5/g6 bind (the links as thin as they may be): mass grows with R and with a, while the MGCI
depends on the angles only. So each candidate is given by its angles (alpha1, alpha2, beta and, when
searched, gamma) and *projected* onto those constraints: R at the smallest value g1 allows (clipped to its
bounds) and a at the smallest feasible value, found by a regula falsi (Illinois) on the largest constraint
value max_j g_j(a) from the archived design's a.

A sweep takes up to ``polish_points`` archive designs spread along the front and, for each, itself and its
neighbours at +-step in each angle and along the diagonals of (alpha1, alpha2); it extends each family's part
of the front at both ends, and the first sweep also tries each design's kinematic twin in the other family
(:func:`sweep_candidates`). The step shrinks by ``SHRINK`` from sweep to sweep. Every evaluation is an
ordinary one: it enters the history, and the archive keeps it only if it is feasible and non-dominated, so
the polish can add designs to the front and never puts an infeasible or dominated one there. The candidates
of a sweep are evaluated together, one batch per root-finding step, through the study's backend
(docs/model.md, 'Search').
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..config.study import Bounds
from ..evaluate.result import Evaluation
from .archive import archive_objectives

__all__ = ["SHRINK", "PolishProblem", "sweep_candidates", "polish_sweep"]

#: relative margin on R above the g1 bound, so that g1 <= 0 survives rounding
_R_MARGIN = 1e-9
#: regula-falsi iterations per candidate, and the largest-constraint value at which it stops (feasible side)
_ITERATIONS = 6
_TOLERANCE = 1e-4
#: the first bracket around the archived design's a: a (1 -+ this)
_BRACKET = 0.07
#: at most this many bracket widenings (7 %, 14 %, 28 %, ... of a) before a candidate is given up
_WIDENINGS = 4
#: the step of sweep k is polish_step_deg * SHRINK**k
SHRINK = 0.6


@dataclass(frozen=True)
class PolishProblem:
    """What the polish needs of a study: its bounds (deg, m), R0 [m] of g1, and whether g1 bounds
    R sin(gamma) (a general SPM) rather than R sin(alpha1)."""

    bounds: Bounds
    R0: float
    general: bool

    @property
    def angle_indices(self) -> tuple[int, ...]:
        """Columns of the angles searched: alpha1, alpha2, beta and gamma when it is a variable."""
        return (0, 1, 2, 5) if len(self.bounds.names) > 5 else (0, 1, 2)

    def smallest_R(self, x: np.ndarray) -> float | None:
        """The smallest R [m] that g1 and the bounds allow for the angles of x, or None if none does."""
        lo, hi = self.bounds.lower[4], self.bounds.upper[4]
        angle = x[5] if self.general and len(x) > 5 else x[0]
        s = math.sin(math.radians(angle))
        if s <= 0.0:
            return None
        R = max(lo, self.R0 / s * (1.0 + _R_MARGIN))
        return R if R <= hi else None


def sweep_candidates(
    history: np.ndarray,
    archive: np.ndarray,
    problem: PolishProblem,
    points: int,
    step: float,
    reach: float | None = None,
    twins: bool = False,
) -> np.ndarray:
    """The starting designs of a sweep (n, n_var), all inside the bounds:

    - up to ``points`` archive designs evenly spread by mass rank, each with its neighbours at +-``step``
      [deg] in every searched angle and along the diagonals of (alpha1, alpha2);
    - at both ends of each family's part of the front (alpha1 <= 90 and > 90 deg), the front extended:
      the end design moved away from its neighbour on the front by 0.5, 1, 2 and 4 ``reach`` [deg] (default
      ``step``) in the angles, so that a front that stops short can grow by more than a step per sweep;
    - with ``twins``, the kinematic twin (180 - alpha1, 180 - alpha2) of each spread design: the same MGCI
      in the other family (docs/validation.md, 'Evaluation and constraints'), which a search that found one
      family only has never seen.
    """
    nv = len(problem.bounds.names)
    X = history[np.asarray(archive, dtype=np.int64)][:, 2 : 2 + nv]
    if len(X) == 0:
        return np.zeros((0, nv))
    F = archive_objectives(history, archive)
    X = X[np.lexsort((F[:, 1], F[:, 0]))]
    pick = np.unique(np.linspace(0, len(X) - 1, min(points, len(X))).round().astype(int))
    lo, hi = np.asarray(problem.bounds.lower), np.asarray(problem.bounds.upper)
    out: list[np.ndarray] = []

    def add(y: np.ndarray) -> None:
        if np.all(y >= lo) and np.all(y <= hi):
            out.append(y)

    unit = np.eye(nv)
    # +-step along each angle, and the four diagonals of (alpha1, alpha2): the front runs along such a
    # diagonal (alpha1 falls as alpha2 grows with the mass), and steps across it converge faster
    moves = [unit[j] * s for j in problem.angle_indices for s in (1.0, -1.0)]
    moves += [unit[0] * s1 + unit[1] * s2 for s1 in (1.0, -1.0) for s2 in (1.0, -1.0)]
    for x in X[pick]:
        add(x.copy())
        for mv in moves:
            add(x + step * mv)
    angles = list(problem.angle_indices)
    length = step if reach is None else reach
    for family in (X[X[:, 0] <= 90.0], X[X[:, 0] > 90.0]):  # ordered by mass
        if len(family) < 2:
            continue
        for end, neighbour in ((family[0], family[1]), (family[-1], family[-2])):
            d = np.zeros(nv)
            d[angles] = end[angles] - neighbour[angles]
            norm = float(np.linalg.norm(d))
            if norm == 0.0:
                continue
            for k in (0.5, 1.0, 2.0, 4.0):
                add(end + d / norm * k * length)
    if twins:
        for x in X[pick]:
            y = x.copy()
            y[0], y[1] = 180.0 - x[0], 180.0 - x[1]
            add(y)
    return np.array(out) if out else np.zeros((0, nv))


def _largest(e: Evaluation) -> float:
    return float(np.max(e.active_constraint_vector()))


def polish_sweep(
    starts: np.ndarray, problem: PolishProblem, evaluate: Callable[[np.ndarray], list[Evaluation]]
) -> tuple[np.ndarray, list[Evaluation]]:
    """Project each start onto the binding constraints (module docstring): every design evaluated, in order.

    ``evaluate`` evaluates a batch of variable vectors (the study's backend). Returns the evaluated designs
    (n, n_var) and their evaluations.
    """
    lo_a, hi_a = problem.bounds.lower[3], problem.bounds.upper[3]
    xs_all: list[np.ndarray] = []
    ev_all: list[Evaluation] = []

    def run(X: list[np.ndarray]) -> list[Evaluation]:
        if not X:
            return []
        arr = np.array(X)
        evals = evaluate(arr)
        xs_all.extend(arr)
        ev_all.extend(evals)
        return evals

    # candidates: their angles and R fixed, a to be found
    base: list[np.ndarray] = []
    for x in starts:
        R = problem.smallest_R(x)
        if R is None:
            continue
        y = np.array(x, dtype=float)
        y[4] = R
        y[3] = min(max(y[3], lo_a), hi_a)
        base.append(y)

    def at(k: int, a: float) -> np.ndarray:
        y = base[k].copy()
        y[3] = a
        return y

    n = len(base)
    a0 = [float(y[3]) for y in base]
    c0 = [_largest(e) for e in run([at(k, a0[k]) for k in range(n)])]
    # the bracket [al, ah]: al infeasible (c > 0), ah feasible (c <= 0); widened while both ends agree
    al, cl, ah, ch = [0.0] * n, [0.0] * n, [0.0] * n, [0.0] * n
    near, c_near = list(a0), list(c0)
    open_ = list(range(n))
    active: list[int] = []
    for widen in range(_WIDENINGS):
        if not open_:
            break
        factor = _BRACKET * 2.0**widen
        far = {
            k: max(lo_a, near[k] * (1.0 - factor)) if c_near[k] <= 0.0 else min(hi_a, near[k] * (1.0 + factor))
            for k in open_
        }
        c_far = dict(zip(open_, (_largest(e) for e in run([at(k, far[k]) for k in open_])), strict=True))
        still_open = []
        for k in open_:
            if (c_near[k] <= 0.0) != (c_far[k] <= 0.0):  # a bracket
                if c_near[k] <= 0.0:
                    ah[k], ch[k], al[k], cl[k] = near[k], c_near[k], far[k], c_far[k]
                else:
                    ah[k], ch[k], al[k], cl[k] = far[k], c_far[k], near[k], c_near[k]
                if not -_TOLERANCE < ch[k] <= 0.0:
                    active.append(k)
            elif far[k] not in (lo_a, hi_a):  # both feasible (or both not): look farther
                near[k], c_near[k] = far[k], c_far[k]
                still_open.append(k)
        open_ = still_open
    active.sort()
    side = [0] * n
    for _ in range(_ITERATIONS):
        if not active:
            break
        trial = []
        for k in active:
            m = ah[k] - ch[k] * (ah[k] - al[k]) / (ch[k] - cl[k]) if ch[k] != cl[k] else 0.5 * (al[k] + ah[k])
            span = ah[k] - al[k]
            trial.append(min(max(m, min(al[k], ah[k]) + 0.02 * abs(span)), max(al[k], ah[k]) - 0.02 * abs(span)))
        cm = [_largest(e) for e in run([at(k, m) for k, m in zip(active, trial, strict=True)])]
        still = []
        for k, m, c in zip(active, trial, cm, strict=True):
            if c <= 0.0:  # Illinois: halve the weight of the end that stays
                ah[k], ch[k] = m, c
                if side[k] == -1:
                    cl[k] *= 0.5
                side[k] = -1
            else:
                al[k], cl[k] = m, c
                if side[k] == 1:
                    ch[k] *= 0.5
                side[k] = 1
            if not -_TOLERANCE < ch[k] <= 0.0:
                still.append(k)
        active = still
    return (np.array(xs_all) if xs_all else np.zeros((0, len(problem.bounds.names)))), ev_all
