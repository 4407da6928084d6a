"""Platform orientation (paper Eq. 1), its rate map (Eq. 9), rotation helpers and the workspace grid (Eq. 22).

Angles (phi, tilt, sigma) = azimuth, tilt, torsion [rad]; stacks of n rotations are (n, 3, 3).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "as_angles",
    "orientation_matrix",
    "orientation_angles",
    "rate_map",
    "rate_map_dot",
    "workspace_grid",
    "rotation_exp",
    "rot_x",
    "rot_z",
    "rot_z_batch",
    "rodrigues_batch",
]

Array = NDArray[Any]


def as_angles(*angles: ArrayLike) -> list[Array]:
    arrs = np.broadcast_arrays(*[np.asarray(x, dtype=float) for x in angles])
    return [np.atleast_1d(a) for a in arrs]


def orientation_matrix(phi: ArrayLike, tilt: ArrayLike, sigma: ArrayLike) -> Array:
    """Q = Rz(phi) Ry(tilt) Rz(sigma - phi) (Eq. 1). Angles [rad], shape (n,) -> (n, 3, 3)."""
    phi, tilt, sigma = as_angles(phi, tilt, sigma)
    cp, sp = np.cos(phi), np.sin(phi)
    ct, st = np.cos(tilt), np.sin(tilt)
    psi = sigma - phi
    cs, ss = np.cos(psi), np.sin(psi)
    Q = np.empty(phi.shape + (3, 3))
    # Rz(phi) Ry(tilt) = [[cp ct, -sp, cp st], [sp ct, cp, sp st], [-st, 0, ct]]
    Q[..., 0, 0] = cp * ct * cs - sp * ss
    Q[..., 0, 1] = -cp * ct * ss - sp * cs
    Q[..., 0, 2] = cp * st
    Q[..., 1, 0] = sp * ct * cs + cp * ss
    Q[..., 1, 1] = -sp * ct * ss + cp * cs
    Q[..., 1, 2] = sp * st
    Q[..., 2, 0] = -st * cs
    Q[..., 2, 1] = st * ss
    Q[..., 2, 2] = ct
    return Q


def orientation_angles(Q: ArrayLike) -> Array:
    """Inverse of Eq. 1: (n, 3, 3) -> (n, 3) [phi, tilt, sigma] [rad], tilt in [0, pi].

    At tilt = 0 the azimuth is undefined; phi = 0 is returned there and sigma carries the rotation.
    """
    Q = np.asarray(Q, dtype=float).reshape(-1, 3, 3)
    tilt = np.arccos(np.clip(Q[:, 2, 2], -1.0, 1.0))
    st = np.hypot(Q[:, 0, 2], Q[:, 1, 2])
    small = st < 1e-12
    phi = np.where(small, 0.0, np.arctan2(Q[:, 1, 2], Q[:, 0, 2]))
    psi = np.arctan2(Q[:, 2, 1], -Q[:, 2, 0])  # sigma - phi
    sigma_small = np.arctan2(Q[:, 1, 0], Q[:, 0, 0])
    sigma = np.where(small, sigma_small, phi + psi)
    sigma = (sigma + np.pi) % (2.0 * np.pi) - np.pi
    return np.stack([phi, tilt, sigma], axis=-1)


def rate_map(phi: ArrayLike, tilt: ArrayLike) -> Array:
    """Phi(phi, tilt) of Eq. 9: omega = Phi [phi_dot, tilt_dot, sigma_dot]. Shape (n, 3, 3)."""
    phi, tilt = as_angles(phi, tilt)
    cp, sp, ct, st = np.cos(phi), np.sin(phi), np.cos(tilt), np.sin(tilt)
    M = np.zeros(phi.shape + (3, 3))
    M[..., 0, 0], M[..., 0, 1], M[..., 0, 2] = -st * cp, -sp, st * cp
    M[..., 1, 0], M[..., 1, 1], M[..., 1, 2] = -st * sp, cp, st * sp
    M[..., 2, 0], M[..., 2, 1], M[..., 2, 2] = 1.0 - ct, 0.0, ct
    return M


def rate_map_dot(phi: ArrayLike, tilt: ArrayLike, phi_dot: ArrayLike, tilt_dot: ArrayLike) -> Array:
    """Time derivative of Phi (Eq. 9), for omega_dot = Phi phi_ddot + Phi_dot phi_dot. Shape (n, 3, 3)."""
    phi, tilt, pd, td = as_angles(phi, tilt, phi_dot, tilt_dot)
    cp, sp, ct, st = np.cos(phi), np.sin(phi), np.cos(tilt), np.sin(tilt)
    M = np.zeros(phi.shape + (3, 3))
    M[..., 0, 0] = -ct * cp * td + st * sp * pd
    M[..., 0, 1] = -cp * pd
    M[..., 0, 2] = ct * cp * td - st * sp * pd
    M[..., 1, 0] = -ct * sp * td - st * cp * pd
    M[..., 1, 1] = -sp * pd
    M[..., 1, 2] = ct * sp * td + st * cp * pd
    M[..., 2, 0] = st * td
    M[..., 2, 2] = -st * td
    return M


def workspace_grid(
    n_phi: int = 12, n_tilt: int = 10, n_sigma: int = 12, tilt_max: float = np.pi / 4, torsion_max: float = np.pi
) -> Array:
    """The workspace grid of Eq. 22: n_phi azimuths x n_tilt tilts x n_sigma torsions. -> (n, 3) [rad].

    Azimuth spread uniformly over (-pi, pi] (endpoint pi included, -pi excluded); tilts from 0 to ``tilt_max``
    inclusive; torsions like the azimuth over the full circle (``torsion_max = pi``, the paper's unlimited
    roll), or from -torsion_max to +torsion_max inclusive for a smaller range (0 alone when n_sigma = 1).
    """
    phis = np.pi - 2.0 * np.pi * np.arange(n_phi) / n_phi
    if torsion_max >= np.pi:
        sigmas = np.pi - 2.0 * np.pi * np.arange(n_sigma) / n_sigma
    else:
        sigmas = np.linspace(-torsion_max, torsion_max, n_sigma) if n_sigma > 1 else np.zeros(1)
    tilts = np.linspace(0.0, tilt_max, n_tilt) if n_tilt > 1 else np.array([tilt_max])
    P, T, S = np.meshgrid(phis, tilts, sigmas, indexing="ij")
    return np.stack([P.ravel(), T.ravel(), S.ravel()], axis=-1)


def rotation_exp(delta: Array) -> Array:
    """Rotation matrix of the rotation vector delta (3,) (Rodrigues)."""
    angle = float(np.linalg.norm(delta))
    K = np.array([[0.0, -delta[2], delta[1]], [delta[2], 0.0, -delta[0]], [-delta[1], delta[0], 0.0]])
    if angle < 1e-12:
        return np.eye(3) + K
    return np.eye(3) + np.sin(angle) / angle * K + (1.0 - np.cos(angle)) / angle**2 * (K @ K)


def rot_x(angle: float) -> Array:
    """Rx(angle), (3, 3)."""
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rot_z(angle: float) -> Array:
    """Rz(angle), (3, 3)."""
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def rot_z_batch(angle: Array) -> Array:
    """Rz of an array of angles (...) -> (..., 3, 3)."""
    c, s = np.cos(angle), np.sin(angle)
    R = np.zeros(angle.shape + (3, 3))
    R[..., 0, 0], R[..., 0, 1], R[..., 1, 0], R[..., 1, 1], R[..., 2, 2] = c, -s, s, c, 1.0
    return R


def rodrigues_batch(axis: Array, angle: Array) -> Array:
    """Rot(axis, angle) for a fixed unit axis (3,) and angles (...) -> (..., 3, 3)."""
    x, y, z = (float(c) for c in axis)
    K = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])  # skew(axis)
    K2 = K @ K
    return np.eye(3) + np.sin(angle)[..., None, None] * K + (1.0 - np.cos(angle))[..., None, None] * K2
