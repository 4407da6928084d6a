"""Jacobians of the closure (paper Eqs. 6-8) and the dexterity 1/kappa(J).

v, w: (n, 3, 3) [sample, leg, xyz]; A, J: (n, 3, 3); b: (n, 3).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from .vec import cross3

__all__ = ["jacobians", "kinematic_jacobian", "inverse_condition", "normalized_det_a"]

Array = NDArray[Any]


def jacobians(v: Array, w: Array, u: Array) -> tuple[Array, Array]:
    """A = [v_i x w_i]^T and b_i = (u_i x v_i) . w_i (Eq. 7).

    v, w: (n, 3, 3); u: (3, 3) the design's actuated axes (:func:`spm_pin.kinematics.u_axes`; required: a
    general SPM's u_i are not the coaxial -e_z) -> A (n, 3, 3), b (n, 3).
    """
    A = cross3(v, w)  # Eq. 7a
    b = np.einsum("nli,nli->nl", cross3(u, v), w)  # Eq. 7b
    return A, b


def kinematic_jacobian(v: Array, w: Array, u: Array) -> Array:
    """J = B^-1 A (Eq. 8), theta_dot = J omega. (n, 3, 3); rows a_i / b_i (inf at a serial singularity)."""
    A, b = jacobians(v, w, u)
    with np.errstate(divide="ignore", invalid="ignore"):
        return A / b[..., None]


def inverse_condition(J: Array) -> Array:
    """2-norm inverse condition number 1/kappa(J) = s_min / s_max, in [0, 1]. (n, 3, 3) -> (n,).

    Non-finite Jacobians (a serial singularity, b_i = 0) give 0.
    """
    J = np.asarray(J, dtype=float)
    finite = np.all(np.isfinite(J), axis=(-2, -1))
    Jf = np.where(finite[..., None, None], J, 0.0)
    lam = np.linalg.eigvalsh(np.einsum("...ji,...jk->...ik", Jf, Jf))
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.sqrt(np.clip(lam[..., 0], 0.0, None) / lam[..., 2])
    return np.where(finite & (lam[..., 2] > 0), ratio, 0.0)


def normalized_det_a(v: Array, w: Array) -> Array:
    """det A with the rows a_i = v_i x w_i normalized: in [-1, 1], 0 at a parallel singularity. (n,)."""
    A = cross3(v, w)
    A = A / np.linalg.norm(A, axis=-1, keepdims=True)
    return np.linalg.det(A)
