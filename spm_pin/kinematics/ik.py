"""Leg axes (paper Eqs. 2-5) and inverse kinematics of the coaxial SPM, batched over orientations.

Axes arrays are (n, 3, 3) indexed [sample, leg, xyz]; input angles ``theta_in`` (n, 3) [rad] (never called
``theta``, the paper's tilt). Conventions: docs/conventions.md.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..design import Design
from ..errors import UnreachableError
from .orientation import orientation_matrix, workspace_grid

__all__ = [
    "require_reachable",
    "ETA",
    "U_AXES",
    "w_star",
    "w_axes",
    "v_axes",
    "IKResult",
    "inverse_kinematics",
    "solve_ik",
    "guide_azimuths",
    "min_unit_gap",
    "assembles_somewhere",
    "closure_miss",
]

Array = NDArray[Any]


#: eta_i = 2 (i - 1) pi / 3 [rad]
ETA: Array = np.array([0.0, 2.0 * np.pi / 3.0, 4.0 * np.pi / 3.0])


#: u_i = [0, 0, -1] for every leg (Eq. 2 with gamma = 0), shape (3, 3)
U_AXES: Array = np.tile(np.array([0.0, 0.0, -1.0]), (3, 1))


def w_star(beta: float) -> Array:
    """w_i* = [-sin eta_i sin beta, cos eta_i sin beta, cos beta] (Eq. 5). Shape (3, 3) [leg, xyz]."""
    sb, cb = np.sin(beta), np.cos(beta)
    return np.stack([-np.sin(ETA) * sb, np.cos(ETA) * sb, np.full(3, cb)], axis=-1)


def w_axes(design: Design, Q: ArrayLike) -> Array:
    """w_i = Q w_i* (Eq. 4): (n, 3, 3) rotations -> (n, 3, 3) [sample, leg, xyz]."""
    Q = np.asarray(Q, dtype=float).reshape(-1, 3, 3)
    return np.einsum("nij,lj->nli", Q, w_star(design.beta))


def v_axes(design: Design, theta_in: ArrayLike) -> Array:
    """v_i = [sin(theta_i - eta_i) sin a1, cos(theta_i - eta_i) sin a1, -cos a1] (Eq. 3, gamma = 0).

    theta_in: (n, 3) input angles [rad] -> (n, 3, 3).
    """
    th = np.asarray(theta_in, dtype=float).reshape(-1, 3) - ETA
    s1, c1 = np.sin(design.alpha1), np.cos(design.alpha1)
    return np.stack([np.sin(th) * s1, np.cos(th) * s1, np.full(th.shape, -c1)], axis=-1)


@dataclass(frozen=True)
class IKResult:
    """Inverse kinematics of n orientations.

    Attributes:
        theta_in: (n, 3) input angles [rad] in (-pi, pi] (clamped where unreachable).
        excess: (n, 3) how far |cos argument| exceeds 1 per leg (0 where the leg closes).
        reachable: (n,) True where all three legs close.
        w: (n, 3, 3) top axes w_i.
        v: (n, 3, 3) intermediate axes v_i.
    """

    theta_in: Array
    excess: Array
    reachable: Array
    w: Array
    v: Array


def inverse_kinematics(design: Design, Q: ArrayLike, working_mode: ArrayLike | None = None) -> IKResult:
    """Input angles for given platform orientations (closure v_i . w_i = cos a2).

    With v_i from Eq. 3, v_i . w_i = s1 rho_i cos(theta_i - eta_i - mu_i) - c1 w_iz, where
    rho_i, mu_i are the polar coordinates of (w_ix, w_iy) measured from +y. The root
    theta_i = eta_i + mu_i - m_i acos(c) gives b_i = m_i s1 rho_i sqrt(1 - c^2), so the working mode
    m_i = +1 selects b_i > 0 (docs/conventions.md, 'Legs and working modes').

    Args:
        design: the design.
        Q: (n, 3, 3) orientations.
        working_mode: (3,) or (n, 3) modes; default ``design.working_mode``.
    """
    mode = np.asarray(design.working_mode if working_mode is None else working_mode, dtype=float)
    w = w_axes(design, Q)
    s1, c1, c2 = np.sin(design.alpha1), np.cos(design.alpha1), np.cos(design.alpha2)
    rho = np.hypot(w[..., 0], w[..., 1])
    mu = np.arctan2(w[..., 0], w[..., 1])
    with np.errstate(divide="ignore", invalid="ignore"):
        c = (c2 + c1 * w[..., 2]) / (s1 * rho)
    c = np.where(np.isfinite(c), c, np.inf)
    excess = np.maximum(np.abs(c) - 1.0, 0.0)
    excess = np.where(np.isfinite(excess), excess, 1e6)
    theta = ETA + mu - mode * np.arccos(np.clip(c, -1.0, 1.0))
    theta = (theta + np.pi) % (2.0 * np.pi) - np.pi
    return IKResult(theta, excess, np.all(excess == 0.0, axis=-1), w, v_axes(design, theta))


def solve_ik(design: Design, orientation: ArrayLike) -> Array:
    """Input angles [rad] of one or many orientations (phi, tilt, sigma) [rad]; raises when unreachable.

    Args:
        orientation: (3,) or (n, 3) [rad].

    Returns:
        (3,) or (n, 3) input angles [rad].

    Raises:
        UnreachableError: naming the first unreachable orientation (in degrees) and its leg.
    """
    ori = np.asarray(orientation, dtype=float)
    flat = ori.reshape(-1, 3)
    ik = inverse_kinematics(design, orientation_matrix(flat[:, 0], flat[:, 1], flat[:, 2]))
    require_reachable(ik, flat)
    return ik.theta_in.reshape(ori.shape)


def require_reachable(ik: IKResult, orientations_rad: ArrayLike) -> None:
    """Raise :class:`UnreachableError` naming the first orientation of ``ik`` where a leg cannot close.

    orientations_rad: (n, 3) (phi, tilt, sigma) [rad] of the n orientations ``ik`` was computed for.
    """
    if np.all(ik.reachable):
        return
    k = int(np.argmin(ik.reachable))
    leg = int(np.argmax(ik.excess[k] > 0.0))
    ori = np.asarray(orientations_rad, dtype=float).reshape(-1, 3)
    raise UnreachableError(np.degrees(ori[k]), leg + 1, float(ik.excess[k, leg]))


def guide_azimuths(theta_in: Array) -> Array:
    """Azimuth of sliding unit i on the guide: pi/2 + eta_i - theta_i (the azimuth of v_i). (n, 3) [rad]."""
    return np.pi / 2.0 + ETA - np.asarray(theta_in)


def min_unit_gap(theta_in: Array) -> Array:
    """Smallest angular gap [rad] between neighbouring sliding units on the guide. (n, 3) -> (n,).

    The three azimuths split the circle into three arcs; the gap is the shortest arc.
    """
    az = np.sort(np.mod(guide_azimuths(theta_in), 2.0 * np.pi), axis=-1)
    gaps = np.diff(np.concatenate([az, az[:, :1] + 2.0 * np.pi], axis=-1), axis=-1)
    return gaps.min(axis=-1)


def assembles_somewhere(design: Design, n_phi: int = 12, n_tilt: int = 19, n_sigma: int = 12) -> bool:
    """Whether the design closes its three legs at some orientation of a grid over every tilt in [0, 180] deg.

    A design for which this is False cannot be assembled at all (no platform orientation closes every leg).
    """
    g = workspace_grid(n_phi, n_tilt, n_sigma, tilt_max=np.pi)
    return bool(np.any(inverse_kinematics(design, orientation_matrix(*g.T)).reachable))


def closure_miss(design: Design, ik: IKResult) -> Array:
    """Per orientation, the largest angle [rad] by which a leg misses closing (0 where all legs close).

    Leg i closes iff |gamma_i - alpha1| <= alpha2 <= min(gamma_i + alpha1, 2 pi - gamma_i - alpha1), with
    gamma_i the angle between u_i = -e_z and w_i; the miss is alpha2's distance from that interval. Its zero
    set is the one of ``ik.excess`` (a point with a positive cosine excess gets at least 1e-12). -> (n,).
    """
    gamma = np.arccos(np.clip(-ik.w[..., 2], -1.0, 1.0))
    a1, a2 = design.alpha1, design.alpha2
    lo = np.abs(gamma - a1)
    hi = np.minimum(gamma + a1, 2.0 * np.pi - gamma - a1)
    miss = np.maximum(np.maximum(lo - a2, a2 - hi), 0.0)
    miss = np.where(ik.excess > 0.0, np.maximum(miss, 1e-12), 0.0)
    return miss.max(axis=-1)
