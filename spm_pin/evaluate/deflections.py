"""The worst deflections over the workspace grid (paper Eqs. 27, 28) as the evaluation computes them, with the
grid's symmetry classes: the compliance once per class, rotated to every grid point.

For a coaxial SPM, rotating the whole mechanism by g about z maps Q to Rz(g) Q and the compliance about O to
diag(Rz, Rz) C diag(Rz, Rz)^T, while the moment box stays fixed in the base frame; the worst case over the
box is then taken at each grid point (a general SPM has one class per point). ``tests/test_evaluate.py``
checks the result against :func:`spm_pin.stiffness.worst_deflections` on the full grid.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ..design import Design
from ..kinematics.ik import IKResult
from ..peaks import first_peak
from ..stiffness.settings import StiffnessSettings
from ..stiffness.vjm import cartesian_compliance, moment_compliance, worst_over_moments
from .symmetry import GridReduction

__all__ = ["grid_deflections"]

Array = NDArray[np.float64]


def grid_deflections(
    design: Design,
    st: StiffnessSettings,
    red: GridReduction,
    grid: Array,
    class_ik: IKResult | None = None,
) -> tuple[Array, Array, Array, Array]:
    """Worst deflections of a reachable ``design`` over the ``grid`` (n, 3) [rad] of the classes ``red``.

    Without ``class_ik`` the compliance comes from :func:`spm_pin.stiffness.cartesian_compliance` (its own IK)
    and is rotated with ``einsum`` (the slow path); with ``class_ik``, the IK of the classes'
    representatives, the stiffness is assembled from it and the rotation is one matrix product per design
    (``red.rotation_map``).

    Returns:
        translation_m (3,), rotation_rad (3,), orientation of the largest translation and of the largest
        rotation (phi, tilt, sigma) [rad].
    """
    if class_ik is None:
        C = cartesian_compliance(design, st, red.reduced, check_reachable=False)
        Cm = C[:, :, 3:][red.class_of_point]  # (n, 6, 3): K^-1 [0; I] of the representative
        Rz = red.rot_of_point
        D = np.empty_like(Cm)
        D[:, :3] = np.einsum("nij,njk,nlk->nil", Rz, Cm[:, :3], Rz, optimize=False)
        D[:, 3:] = np.einsum("nij,njk,nlk->nil", Rz, Cm[:, 3:], Rz, optimize=False)
        weighted = np.abs(D) * np.asarray(st.moment_box)
        per_point = weighted.sum(axis=-1) if st.moment_set == "box" else weighted.max(axis=-1)  # (n, 6)
        worst = per_point.max(axis=0)
        t_row, r_row = per_point[:, :3].max(axis=1), per_point[:, 3:].max(axis=1)
    else:
        P = _worst_per_point(design, st, red, class_ik)  # (n, 6)
        worst = P.max(axis=0)
        t_row = np.maximum(np.maximum(P[:, 0], P[:, 1]), P[:, 2])
        r_row = np.maximum(np.maximum(P[:, 3], P[:, 4]), P[:, 5])
    k_t = first_peak(t_row)  # the first point of a tie (grid symmetry)
    k_r = first_peak(r_row)
    return worst[:3], worst[3:], grid[k_t], grid[k_r]


def _worst_per_point(design: Design, st: StiffnessSettings, red: GridReduction, class_ik: IKResult) -> Array:
    """The worst |deflection| of each component over the moment box at every grid point, (n, 6), from the
    classes' IK: C = K^-1 [0; I] per class (Eq. 27, :func:`spm_pin.stiffness.moment_compliance`), rotated
    to each of the grid's rotations Rz(g) as diag(Rz, Rz) C Rz^T by one matrix product with
    ``red.rotation_map``, then the worst case over the box (Eq. 28) per row, per (class, rotation), and
    gathered to the grid points."""
    Cm = moment_compliance(design, st, class_ik.v, class_ik.w)  # (m, 6, 3): K^-1 [0; I] (Eq. 27)
    m, r = Cm.shape[0], red.rotations.shape[0]
    flat = Cm.reshape(m, 18)
    D = np.abs(flat @ red.rotation_map).reshape(m, 3, 6 * r)  # |diag(Rz, Rz) C Rz^T| [class, column, (rot, row)]
    worst = worst_over_moments((D[:, 0], D[:, 1], D[:, 2]), st)  # (m, 6 r), Eq. 28
    bad = ~np.isfinite(flat).all(axis=1)
    if bad.any():  # 0 x inf in the product: an unbounded compliance is an unbounded deflection
        worst[bad] = np.inf
    return worst.reshape(m * r, 6)[red.class_of_point * r + red.rotation_of_point]
