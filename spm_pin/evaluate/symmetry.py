"""The workspace grid reduced by the mechanism's symmetry, with the weights of the GCI (Eq. 22).

Coaxial SPM: a rotation of the whole mechanism about z maps the orientation Q to Rz(g) Q and changes no
kinematic quantity, so conditioning, reachability and the gaps on the guide depend only on the tilt and on
sigma - phi; each class of grid points sharing them is computed once. General SPM (gamma > 0): only the
rotation by 120 deg about z (with the legs relabelled) maps the mechanism onto itself, which the grid does not
exploit: every grid point is its own class (docs/model.md, 'The optimization problem').
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..kinematics.orientation import orientation_matrix
from .settings import WorkspaceSettings

__all__ = ["GridReduction", "grid_reduction"]

Array = NDArray[np.float64]


def _tilt_band_weights(tilts: Array, tilt_max: float) -> Array:
    """Solid angle of the band of pointing directions each tilt level stands for (``"area"`` measure)."""
    t = np.asarray(tilts, dtype=float)
    if t.size == 1:
        return np.ones(1)
    mid = 0.5 * (t[1:] + t[:-1])
    lo = np.concatenate([[0.0], mid])
    hi = np.concatenate([mid, [tilt_max]])
    return np.cos(lo) - np.cos(hi)


@dataclass(frozen=True)
class GridReduction:
    """The grid's symmetry classes.

    Attributes:
        reduced: (m, 3) one representative orientation (phi, tilt, sigma) [rad] per class.
        Q_reduced: (m, 3, 3) their rotation matrices (Eq. 1).
        class_of_point: (n,) class index of each grid point.
        rot_of_point: (n, 3, 3) Rz(g_k) with Q_k = Rz(g_k) Q_rep (identity without the z symmetry).
        counts: (m,) grid points per class.
        weights: (m,) GCI weight of each class (sum 1).
    """

    reduced: Array
    Q_reduced: Array
    class_of_point: NDArray[np.intp]
    rot_of_point: Array
    counts: Array
    weights: Array


def grid_reduction(workspace: WorkspaceSettings, z_symmetric: bool) -> GridReduction:
    """The classes of ``workspace``'s grid: by (tilt, sigma - phi) when ``z_symmetric`` (a coaxial SPM), else
    one class per point."""
    grid = workspace.grid()
    phi, tilt, sigma = grid.T
    if z_symmetric:
        # symmetry classes: (tilt, sigma - phi mod 2 pi), rounded so that equal angles compare equal
        psi = np.mod(sigma - phi, 2.0 * np.pi)
        psi_key = np.round(psi * 1e9).astype(np.int64) % int(round(2.0 * np.pi * 1e9))
        tilt_key = np.round(tilt * 1e9).astype(np.int64)
        keys = np.stack([tilt_key, psi_key], axis=-1)
        _, first, inverse, counts = np.unique(keys, axis=0, return_index=True, return_inverse=True, return_counts=True)
        class_of_point = inverse.ravel()
        reduced = grid[first]  # one representative per class (its own phi), exact orientation
    else:
        class_of_point = np.arange(grid.shape[0])
        reduced = grid
        counts = np.ones(grid.shape[0], dtype=np.int64)
    Q_reduced = orientation_matrix(reduced[:, 0], reduced[:, 1], reduced[:, 2])
    # rotation about z taking each class representative to each grid point: Q_k = Rz(g_k) Q_rep
    g_k = phi - reduced[class_of_point, 0]
    cg, sg = np.cos(g_k), np.sin(g_k)
    rot = np.zeros((g_k.size, 3, 3))
    rot[:, 0, 0], rot[:, 0, 1] = cg, -sg
    rot[:, 1, 0], rot[:, 1, 1] = sg, cg
    rot[:, 2, 2] = 1.0
    counts_f = counts.astype(float)
    if workspace.gci_measure == "mean":
        weights = counts_f
    else:
        ws = workspace
        tilts = np.linspace(0.0, ws.tilt_max, ws.n_tilt) if ws.n_tilt > 1 else np.array([ws.tilt_max])
        band = _tilt_band_weights(tilts, ws.tilt_max)
        level = np.argmin(np.abs(reduced[:, 1][:, None] - tilts[None, :]), axis=1)
        # each grid point of a tilt level shares the band equally
        per_level = np.bincount(level, weights=counts_f, minlength=tilts.size)
        weights = counts_f * band[level] / per_level[level]
    return GridReduction(reduced, Q_reduced, class_of_point, rot, counts_f, weights / weights.sum())
