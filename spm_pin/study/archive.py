"""The study's archive: the non-dominated set of every feasible design it has evaluated.

The front a study reports is this archive, not the final population's non-dominated set: NSGA-II's survival
can drop a non-dominated design from its population (crowding), so the population's front can lose
hypervolume from one generation to the next, while the archive's never decreases. The archive is kept as
the rows of the study's history (one row per evaluation, :data:`spm_pin.study.state.HISTORY_COLUMNS`) that
hold it, updated after each generation from the new rows only, and saved in the checkpoint.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

__all__ = ["non_dominated_rows", "update_archive", "archive_objectives", "hypervolume", "rebuild_archive"]

Index = NDArray[np.int64]

#: columns of the history: generation, index, the variables, then mass, mgci, g1-g8, feasible
_N_AFTER_VARIABLES = 2 + 8 + 1


def _objective_columns(history: np.ndarray) -> tuple[int, int, int]:
    """(mass, mgci, feasible) column indices of a history array (5 or 6 variables)."""
    n_col = history.shape[1]
    mass = n_col - _N_AFTER_VARIABLES
    return mass, mass + 1, n_col - 1


def non_dominated_rows(F: np.ndarray) -> NDArray[np.bool_]:
    """Which rows of F (n, 2) no other row dominates (minimization: another row <= in both and < in one).

    Rows with equal objectives are all kept. Sort-based, O(n log n): after sorting by (f1, f2), a row is
    dominated iff an earlier row of smaller f1 has f2 <= its f2, or an earlier row of equal f1 a smaller f2.
    """
    F = np.asarray(F, dtype=float).reshape(-1, 2)
    n = F.shape[0]
    keep = np.zeros(n, dtype=bool)
    if n == 0:
        return keep
    order = np.lexsort((F[:, 1], F[:, 0]))
    best = np.inf  # smallest f2 among the rows of strictly smaller f1
    k = 0
    while k < n:
        j = k
        f1 = F[order[k], 0]
        while j < n and F[order[j], 0] == f1:
            j += 1
        group = order[k:j]  # equal f1, ascending f2
        f2_min = F[group[0], 1]
        for i in group:
            f2 = F[i, 1]
            keep[i] = f2 < best and f2 == f2_min
        best = min(best, f2_min)
        k = j
    return keep


def update_archive(history: np.ndarray, archive: Index, first_new: int) -> Index:
    """The archive after the history rows from ``first_new`` on were added: the non-dominated rows among
    the archive and the new feasible rows (ascending row indices)."""
    mass, mgci, feasible = _objective_columns(history)
    new = np.arange(first_new, history.shape[0], dtype=np.int64)
    new = new[history[new, feasible] > 0.5]
    cand = np.concatenate([np.asarray(archive, dtype=np.int64), new])
    if cand.size == 0:
        return cand
    keep = non_dominated_rows(history[cand][:, [mass, mgci]])
    return np.sort(cand[keep])


def archive_objectives(history: np.ndarray, archive: Index) -> np.ndarray:
    """The (mass, MGCI) of the archive's designs, (n, 2)."""
    mass, mgci, _ = _objective_columns(history)
    return history[np.asarray(archive, dtype=np.int64)][:, [mass, mgci]]


def hypervolume(F: np.ndarray, reference: Sequence[float]) -> float:
    """Hypervolume of the objective vectors ``F`` (n, 2) w.r.t. ``reference`` (points beyond it ignored)."""
    from pymoo.indicators.hv import HV

    F = np.asarray(F, dtype=float).reshape(-1, 2)
    ref = np.asarray(reference, dtype=float)
    F = F[np.all(F < ref, axis=1)]
    if F.shape[0] == 0:
        return 0.0
    return float(HV(ref_point=ref)(F))


def rebuild_archive(history: np.ndarray, reference: Sequence[float]) -> tuple[Index, list[float]]:
    """The archive of a whole history and its hypervolume after each generation, recomputed generation by
    generation (for checkpoints written before the archive existed: it is a function of the history)."""
    archive = np.zeros(0, dtype=np.int64)
    hv: list[float] = []
    if history.shape[0] == 0:
        return archive, hv
    gen = history[:, 0].astype(int)
    for g in range(1, int(gen.max()) + 1):
        start = int(np.searchsorted(gen, g, side="left"))
        stop = int(np.searchsorted(gen, g, side="right"))
        archive = update_archive(history[:stop], archive, start)
        hv.append(hypervolume(archive_objectives(history, archive), reference))
    return archive, hv
