"""The workspace grid reduced by the mechanism's symmetry, with the weights of the GCI (Eq. 22).

Coaxial SPM: a rotation of the whole mechanism about z maps the orientation Q to Rz(g) Q and changes no
kinematic quantity, so conditioning, reachability and the gaps on the guide depend only on the tilt and on
sigma - phi; each class of grid points sharing them is computed once. When the three legs also share their
working mode, turning the platform by 120 deg about its own axis (Q -> Q Rz(120 deg), sigma - phi shifted by
120 deg) only relabels the legs, which changes none of those quantities nor the stiffness (a sum over the
legs): the classes are then (tilt, sigma - phi mod 120 deg). General SPM (gamma > 0): only the rotation by
120 deg about z (with the legs relabelled) maps the mechanism onto itself, which the grid does not exploit:
every grid point is its own class (docs/model.md, 'The optimization problem').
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
        rot_of_point: (n, 3, 3) Rz(g_k) with Q_k = Rz(g_k) Q_rep Rz(h_k), g_k = phi_k - phi_rep, h_k a
            multiple of 120 deg (0 without the three-fold classes; identity without the z symmetry).
        counts: (m,) grid points per class.
        weights: (m,) GCI weight of each class (sum 1).
        rotations: (r, 2) (cos g, sin g) of the r distinct rotations Rz(g) among ``rot_of_point`` (g mod
            2 pi; one, the identity, without the z symmetry).
        rotation_of_point: (n,) index into ``rotations`` of each grid point's Rz(g_k).
        rotation_map: (18, 18 r) the linear map of a pair of 3 x 3 blocks [C_t; C_r] (the rows of
            C_m = K^-1 [0; I], flattened row-major: 18 entries) to [Rz C_t Rz^T; Rz C_r Rz^T] under every
            rotation, its columns ordered [column l, rotation, row (C_t's three, then C_r's)]:
            ``(C.reshape(m, 18) @ rotation_map).reshape(m, 3, r, 6)``
            (:func:`spm_pin.evaluate.grid_deflections`).
    """

    reduced: Array
    Q_reduced: Array
    class_of_point: NDArray[np.intp]
    rot_of_point: Array
    counts: Array
    weights: Array
    rotations: Array
    rotation_of_point: NDArray[np.intp]
    rotation_map: Array


def grid_reduction(workspace: WorkspaceSettings, z_symmetric: bool, three_fold: bool = False) -> GridReduction:
    """The classes of ``workspace``'s grid: by (tilt, sigma - phi) when ``z_symmetric`` (a coaxial SPM), by
    (tilt, sigma - phi mod 120 deg) when also ``three_fold`` (its legs in one working mode), else one class
    per point."""
    grid = workspace.grid()
    phi, tilt, sigma = grid.T
    if z_symmetric:
        # classes: (tilt, sigma - phi mod 2 pi or 2 pi / 3), rounded so that equal angles compare equal
        period = 2.0 * np.pi / 3.0 if three_fold else 2.0 * np.pi
        psi = np.mod(sigma - phi, period)
        psi_key = np.round(psi * 1e9).astype(np.int64) % int(round(period * 1e9))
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
    # rotation about z taking each class representative to each grid point: Q_k = Rz(g_k) Q_rep Rz(h_k)
    g_k = phi - reduced[class_of_point, 0]
    cg, sg = np.cos(g_k), np.sin(g_k)
    rot = np.zeros((g_k.size, 3, 3))
    rot[:, 0, 0], rot[:, 0, 1] = cg, -sg
    rot[:, 1, 0], rot[:, 1, 1] = sg, cg
    rot[:, 2, 2] = 1.0
    # the distinct rotations (g and g - 2 pi are one), the cosine and sine of the first point of each
    g_key = np.round(np.mod(g_k, 2.0 * np.pi) * 1e9).astype(np.int64) % int(round(2.0 * np.pi * 1e9))
    _, first_rot, rotation_of_point = np.unique(g_key, return_index=True, return_inverse=True)
    rotations = np.stack([cg[first_rot], sg[first_rot]], axis=-1)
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
    return GridReduction(
        reduced,
        Q_reduced,
        class_of_point,
        rot,
        counts_f,
        weights / weights.sum(),
        rotations,
        rotation_of_point.ravel(),
        _rotation_map(rotations),
    )


def _rotation_map(rotations: Array) -> Array:
    """(18, 18 r), :attr:`GridReduction.rotation_map`: (Rz C Rz^T)_il = sum_jk Rz_ij Rz_lk C_jk for each
    (cos g, sin g) of ``rotations``, for the two blocks, row-major entries in, columns [l, rotation, block and
    row i] out."""
    r = rotations.shape[0]
    out = np.zeros((2, 3, 3, 3, r, 2, 3))  # [block, j, k, column l, rotation, block, row i]
    for q, (c, s) in enumerate(rotations):
        rz = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        kron = np.einsum("ij,lk->jkli", rz, rz)  # [j, k, l, i]: Rz_ij Rz_lk
        for blk in range(2):
            out[blk, :, :, :, q, blk, :] = kron
    return out.reshape(18, 18 * r)
