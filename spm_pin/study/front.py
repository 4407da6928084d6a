"""Analysis of a Pareto front: non-dominated filter, the paper's selected designs, Fig. 11 statistics and
the two design families.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..evaluate.settings import variable_names
from ..peaks import TIE_RTOL
from .archive import non_dominated_rows
from .search import FAMILY_SPLIT_DEG

__all__ = [
    "non_dominated",
    "SelectedDesign",
    "select_designs",
    "fig11_statistics",
    "FAMILIES",
    "family_mask",
    "fig11_by_family",
]


def _rows(X: np.ndarray) -> np.ndarray:
    """X as (n, n_var) rows; a 1-D X of 5 or 6 values is one design."""
    X = np.asarray(X, dtype=float)
    return X.reshape(-1, X.shape[-1]) if X.ndim >= 1 and X.size else X.reshape(0, 5)


def non_dominated(F: np.ndarray) -> np.ndarray:
    """Indices of the non-dominated rows of ``F`` (n, 2), minimization, in input order (equal rows all kept;
    :func:`spm_pin.study.archive.non_dominated_rows`)."""
    return np.nonzero(non_dominated_rows(F))[0].astype(int)


@dataclass(frozen=True)
class SelectedDesign:
    """One selected Pareto design: ``id`` (ID-I, ID-II, ID-III), ``role`` and its row of the front."""

    id: str
    role: str
    index: int


def select_designs(F: np.ndarray) -> list[SelectedDesign]:
    """ID-I (best MGCI), ID-II (knee), ID-III (lightest) of a front ``F`` (n, 2) = (mass, MGCI).

    The knee is the design farthest from the straight line through the two extremes, on the side of the ideal
    point, in objectives normalized by the extremes (docs/model.md, 'Search'). A front of one or two designs
    has no knee (and one design is both extremes): each design is selected once, under its first role. An
    extreme is taken among the
    designs within a relative ``TIE_RTOL`` (1e-9) of the best value, by the other objective: a front can hold
    a design's kinematic twin (180 - alpha1, 180 - alpha2), whose MGCI is the same but for rounding and whose
    mass is not.
    """
    F = np.asarray(F, dtype=float).reshape(-1, 2)
    if F.shape[0] == 0:
        return []

    def extreme(k: int) -> int:
        best = F[:, k].min()
        tied = np.flatnonzero(F[:, k] <= best + TIE_RTOL * abs(best))
        return int(tied[np.lexsort((F[tied, k], F[tied, 1 - k]))[0]])

    i_mgci, i_mass = extreme(1), extreme(0)
    # normalized by the two extremes: ID-III at (0, 1), ID-I at (1, 0)
    lo = np.array([F[i_mass, 0], F[i_mgci, 1]])
    hi = np.array([F[i_mgci, 0], F[i_mass, 1]])
    span = np.where(hi > lo, hi - lo, 1.0)
    N = (F - lo) / span
    if i_mgci == i_mass:
        i_knee = i_mass
    else:
        # the distance to the line x + y = 1 through the extremes, positive on the side of the ideal point (a
        # design beyond an extreme, such as a heavier twin of ID-I, lies on the other side)
        dist = (1.0 - N[:, 0] - N[:, 1]) / math.sqrt(2.0)
        dist[[i_mgci, i_mass]] = -np.inf
        i_knee = int(np.argmax(dist)) if F.shape[0] > 2 else int(np.argmin(N.sum(axis=1)))
    chosen = [
        SelectedDesign("ID-I", "best MGCI (heaviest extreme)", i_mgci),
        SelectedDesign("ID-II", "knee of the front", i_knee),
        SelectedDesign("ID-III", "lightest extreme", i_mass),
    ]
    unique: list[SelectedDesign] = []
    for sel in chosen:
        if all(sel.index != u.index for u in unique):
            unique.append(sel)
    return unique


def fig11_statistics(X: np.ndarray, F: np.ndarray) -> dict[str, Any]:
    """The paper's Fig. 11 findings on a Pareto set: X (n, 5) deg/m (or (n, 6) with gamma), F (n, 2) =
    (mass, MGCI).

    Returns the correlation matrix of (mass, MGCI, alpha1, alpha2, beta, a, R), the correlations the paper
    comments on with the paper's sign, and the range of beta.
    """
    X = _rows(X)
    F = np.asarray(F, dtype=float).reshape(-1, 2)
    names = ["mass", "mgci", *variable_names(X.shape[1])]
    data = np.column_stack([F, X])
    out: dict[str, Any] = {"n_designs": int(X.shape[0]), "names": names}
    if X.shape[0] == 0:
        return out
    out["beta_min_deg"], out["beta_max_deg"] = float(X[:, 2].min()), float(X[:, 2].max())
    out["beta_mean_deg"] = float(X[:, 2].mean())
    if X.shape[0] < 3:
        return out
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = np.corrcoef(data, rowvar=False)
    out["correlation"] = [[None if not math.isfinite(v) else float(v) for v in row] for row in corr]

    def c(a: str, b: str) -> float | None:
        v = corr[names.index(a), names.index(b)]
        return float(v) if math.isfinite(v) else None

    checks = {
        "mass_mgci": (c("mass", "mgci"), -0.984, "strongly negative"),
        "mass_alpha1": (c("mass", "alpha1"), None, "negative"),
        "mass_alpha2": (c("mass", "alpha2"), None, "positive"),
        "mass_R": (c("mass", "R"), None, "positive"),
    }
    out["paper_checks"] = {}
    for key, (val, paper, expect) in checks.items():
        sign_ok = None if val is None else (val < 0 if expect.endswith("negative") else val > 0)
        out["paper_checks"][key] = {
            "value": val,
            "paper": paper if paper is not None else expect,
            "same_sign_as_paper": sign_ok,
        }
    return out


#: the two families of designs (spm_pin.study.FamilySplitSearch); the paper's Fig. 11 is of the first
FAMILIES = ("alpha1 <= 90", "alpha1 > 90")


def family_mask(X: np.ndarray, family: str) -> np.ndarray:
    """Rows of X (n, 5) [deg, m] in ``family``, one of FAMILIES (a mask (n,)).

    A design at alpha1 = 90 deg, where the families meet, counts as the first whichever search proposed it;
    a NaN alpha1 is in neither.
    """
    alpha1 = _rows(X)[:, 0]
    if family not in FAMILIES:
        raise ValueError(f"family must be one of {FAMILIES}, got {family!r}")
    return alpha1 <= FAMILY_SPLIT_DEG if family == FAMILIES[0] else alpha1 > FAMILY_SPLIT_DEG


def fig11_by_family(X: np.ndarray, F: np.ndarray) -> dict[str, dict[str, Any]]:
    """:func:`fig11_statistics` of each family of the Pareto set apart (the paper's front is all of the first;
    over a front of both, alpha1's correlations mix two opposite trends)."""
    X = _rows(X)
    F = np.asarray(F, dtype=float).reshape(-1, 2)
    masks = {label: family_mask(X, label) for label in FAMILIES}
    return {label: fig11_statistics(X[m], F[m]) for label, m in masks.items()}
