"""Leg axes (paper Eqs. 2-5) and inverse kinematics of the SPM, batched over orientations.

Axes arrays are (n, 3, 3) indexed [sample, leg, xyz]; input angles ``theta_in`` (n, 3) [rad] (never called
``theta``, the paper's tilt). Conventions: docs/conventions.md.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..design import Design
from ..errors import AssemblyError, UnreachableError
from .orientation import orientation_matrix, workspace_grid

__all__ = [
    "require_reachable",
    "ETA",
    "U_AXES",
    "u_star",
    "u_axes",
    "w_star",
    "w_axes",
    "w_components",
    "v_axes",
    "IKResult",
    "inverse_kinematics",
    "solve_ik",
    "guide_azimuths",
    "min_unit_gap",
    "assembles_somewhere",
    "require_assembly",
    "closure_miss",
]

Array = NDArray[Any]


#: eta_i = 2 (i - 1) pi / 3 [rad]
ETA: Array = np.array([0.0, 2.0 * np.pi / 3.0, 4.0 * np.pi / 3.0])


#: u_i = [0, 0, -1] for every leg (Eq. 2 with gamma = 0), shape (3, 3)
U_AXES: Array = np.tile(np.array([0.0, 0.0, -1.0]), (3, 1))


def u_star(gamma: float) -> Array:
    """u_i = [-sin eta_i sin gamma, cos eta_i sin gamma, -cos gamma] (Eq. 2). Shape (3, 3) [leg, xyz].

    gamma = 0 gives exactly :data:`U_AXES`.
    """
    if gamma == 0.0:
        return U_AXES.copy()
    sg, cg = np.sin(gamma), np.cos(gamma)
    return np.stack([-np.sin(ETA) * sg, np.cos(ETA) * sg, np.full(3, -cg)], axis=-1)


def u_axes(design: Design) -> Array:
    """The actuated axes u_i of a design (Eq. 2), fixed in the base frame. Shape (3, 3) [leg, xyz]."""
    return u_star(design.gamma)


def w_star(beta: float) -> Array:
    """w_i* = [-sin eta_i sin beta, cos eta_i sin beta, cos beta] (Eq. 5). Shape (3, 3) [leg, xyz]."""
    sb, cb = np.sin(beta), np.cos(beta)
    return np.stack([-np.sin(ETA) * sb, np.cos(ETA) * sb, np.full(3, cb)], axis=-1)


def w_axes(design: Design, Q: ArrayLike) -> Array:
    """w_i = Q w_i* (Eq. 4): (n, 3, 3) rotations -> (n, 3, 3) [sample, leg, xyz], a view of the
    component-major (xyz, leg, sample) array of :func:`w_components`."""
    return w_components(design.beta, Q).transpose(2, 1, 0)


def w_components(beta: float, Q: ArrayLike) -> Array:
    """w_i = Q w_i* (Eq. 4) component-major: (n, 3, 3) rotations -> (3 xyz, 3 legs, n), contiguous, by one
    batched matrix product: component c of w_i is w_i* . (row c of Q)."""
    Qf = np.asarray(Q, dtype=float).reshape(-1, 3, 3)
    if Qf.shape[0] == 1:  # a (3, 3) @ (3, 1) product rounds otherwise than wider ones: as a batch of two
        return np.matmul(w_star(beta), np.concatenate([Qf, Qf]).transpose(1, 2, 0))[:, :, :1]
    return np.matmul(w_star(beta), Qf.transpose(1, 2, 0))  # [c]: (leg, j) @ (j, sample)


def v_axes(design: Design, theta_in: ArrayLike) -> Array:
    """The intermediate axes v_i (Eq. 3): u_i's cone of half-angle alpha1, turned by theta_i about u_i.

    Coaxial (gamma = 0): v_i = [sin(theta_i - eta_i) sin a1, cos(theta_i - eta_i) sin a1, -cos a1].
    theta_in: (n, 3) input angles [rad] -> (n, 3, 3).
    """
    s1, c1 = np.sin(design.alpha1), np.cos(design.alpha1)
    if design.is_coaxial:
        th = np.asarray(theta_in, dtype=float).reshape(-1, 3) - ETA
        return np.stack([np.sin(th) * s1, np.cos(th) * s1, np.full(th.shape, -c1)], axis=-1)
    th = np.asarray(theta_in, dtype=float).reshape(-1, 3)
    st, ct = np.sin(th), np.cos(th)
    se, ce = np.sin(ETA), np.cos(ETA)
    sg, cg = np.sin(design.gamma), np.cos(design.gamma)
    return np.stack(  # Eq. 3
        [
            -se * sg * c1 + (ce * st - se * cg * ct) * s1,
            ce * sg * c1 + (se * st + ce * cg * ct) * s1,
            -cg * c1 + sg * ct * s1,
        ],
        axis=-1,
    )


@dataclass(frozen=True)
class IKResult:
    """Inverse kinematics of n orientations.

    Attributes:
        theta_in: (n, 3) input angles [rad] in [-pi, pi] (clamped where unreachable; -pi and pi, the same
            angle, both occur).
        excess: (n, 3) how far |cos argument| exceeds 1 per leg (0 where the leg closes).
        reachable: (n,) True where all three legs close.
        w: (n, 3, 3) top axes w_i.
        v: (n, 3, 3) intermediate axes v_i.

    From :func:`inverse_kinematics` these are views of leg-major (3 legs, n) and component-major (3 xyz,
    3 legs, n) arrays, so that each component of a leg is contiguous (``w.transpose(2, 1, 0)`` is
    contiguous): the component algebra of the kernels reads them without copies.
    """

    theta_in: Array
    excess: Array
    reachable: Array
    w: Array
    v: Array

    def rows(self, index: slice) -> IKResult:
        """The inverse kinematics of the orientations ``index`` selects (views of these arrays)."""
        return IKResult(self.theta_in[index], self.excess[index], self.reachable[index], self.w[index], self.v[index])


def inverse_kinematics(design: Design, Q: ArrayLike, working_mode: ArrayLike | None = None) -> IKResult:
    """Input angles for given platform orientations (closure v_i . w_i = cos a2).

    In leg i's frame (the base frame turned by eta_i about z) u = (0, sg, -cg), n = (0, cg, sg) and
    v = c1 u + s1 (cos(theta_i) n + sin(theta_i) e_x) (Eq. 3), so
    v . w = c1 (u . w) + s1 rho cos(theta_i - mu), with rho, mu the polar coordinates of (w . e_x, w . n)
    measured from n. The root theta_i = mu - m_i acos(c), c = (c2 - c1 u . w) / (s1 rho), gives
    b_i = m_i s1 rho sqrt(1 - c^2), so the working mode m_i = +1 selects b_i > 0 (docs/conventions.md, 'Legs
    and working modes'). With gamma = 0 (coaxial), u . w = -w_z and (rho, mu) are those of (w_x, w_y) from +y,
    shifted by eta_i. Where w_i = +-u_i (rho < 1e-12, mu undefined) mu = 0 is taken (theta_i = eta_i when
    coaxial, 0 in the leg frame of a general SPM); the leg closes there for every theta_i if c1 (u . w) = c2
    (a serial singularity, b_i = 0), and theta_i = mu is returned. cos(theta_i) and sin(theta_i) follow from
    cos(mu), sin(mu), c and sqrt(1 - c^2) without trigonometric calls; they give v_i (Eq. 3) and theta_i
    = atan2, in [-pi, pi].

    Args:
        design: the design.
        Q: (n, 3, 3) orientations.
        working_mode: (3,) or (n, 3) modes; default ``design.working_mode``.
    """
    mode = np.asarray(design.working_mode if working_mode is None else working_mode, dtype=float)
    mode = mode.T if mode.ndim == 2 else mode.reshape(3, 1)  # (3 legs, n) or (3 legs, 1)
    wc = w_components(design.beta, Q)  # (3 xyz, 3 legs, n): every per-leg array below is (3 legs, n)
    n = wc.shape[2]
    s1, c1, c2 = math.sin(design.alpha1), math.cos(design.alpha1), math.cos(design.alpha2)
    if design.is_coaxial:
        ex, en = wc[0], wc[1]  # w . e_x and w . n of leg i's frame, turned back by eta_i: mu - eta_i from +y
        u_dot_w = -wc[2]
    else:
        se, ce = np.sin(ETA)[:, None], np.cos(ETA)[:, None]
        sg, cg = math.sin(design.gamma), math.cos(design.gamma)
        ex = ce * wc[0] + se * wc[1]  # w in leg i's frame
        wy = -se * wc[0] + ce * wc[1]
        en = cg * wy + sg * wc[2]
        u_dot_w = sg * wy - cg * wc[2]
    rho = np.sqrt(ex * ex + en * en)
    num = c2 - c1 * u_dot_w
    with np.errstate(divide="ignore", invalid="ignore"):
        c = num / (s1 * rho)
        sin_mu, cos_mu = ex / rho, en / rho
    # w_i along u_i: closed for every theta_i when the leg's two arcs span exactly the angle between them
    at_axis = rho < 1e-12
    if at_axis.any():
        c = np.where(at_axis & (np.abs(num) <= 1e-12), 1.0, c)
        sin_mu, cos_mu = np.where(at_axis, 0.0, sin_mu), np.where(at_axis, 1.0, cos_mu)  # mu = 0 there
        c = np.where(np.isfinite(c), c, np.inf)
    excess = np.maximum(np.abs(c) - 1.0, 0.0)
    if not np.isfinite(excess).all():
        excess = np.where(np.isfinite(excess), excess, 1e6)
    ca = np.clip(c, -1.0, 1.0)  # cos and sin of acos(c), the leg's half-opening
    sa = mode * np.sqrt(1.0 - ca * ca)
    ct = cos_mu * ca + sin_mu * sa  # theta_i (- eta_i when coaxial) = mu - m_i acos(c), its cosine and sine
    st = sin_mu * ca - cos_mu * sa
    theta = np.arctan2(st, ct)
    vc = np.empty((3, 3, n))  # v_i (Eq. 3), (3 xyz, 3 legs, n)
    if design.is_coaxial:
        theta += ETA[:, None]  # Eq. 3 with gamma = 0: v = [sin(theta - eta) s1, cos(theta - eta) s1, -c1]
        theta = np.where(theta > np.pi, theta - 2.0 * np.pi, theta)
        np.multiply(st, s1, out=vc[0])
        np.multiply(ct, s1, out=vc[1])
        vc[2] = -c1
    else:
        vc[0] = -se * sg * c1 + (ce * st - se * cg * ct) * s1
        vc[1] = ce * sg * c1 + (se * st + ce * cg * ct) * s1
        vc[2] = -cg * c1 + sg * ct * s1
    reachable = (excess[0] == 0.0) & (excess[1] == 0.0) & (excess[2] == 0.0)
    return IKResult(theta.T, excess.T, reachable, wc.transpose(2, 1, 0), vc.transpose(2, 1, 0))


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
    """Azimuth of sliding unit i on the guide of a coaxial SPM: pi/2 + eta_i - theta_i (the azimuth of v_i).

    (n, 3) -> (n, 3) [rad].
    """
    return np.pi / 2.0 + ETA - np.asarray(theta_in)


def min_unit_gap(theta_in: Array) -> Array:
    """Smallest angular gap [rad] between neighbouring sliding units on a coaxial SPM's guide. (n, 3) -> (n,).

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

    Leg i closes iff |d_i - alpha1| <= alpha2 <= min(d_i + alpha1, 2 pi - d_i - alpha1), with d_i the
    angle between u_i and w_i (the spherical triangle u_i, v_i, w_i exists); the miss is alpha2's distance
    from that interval. Its zero set is the one of ``ik.excess`` (a point with a positive cosine excess gets
    at least 1e-12). -> (n,).
    """
    if design.is_coaxial:
        u_dot_w = -ik.w[..., 2]  # u_i = -e_z
    else:
        u_dot_w = np.einsum("li,nli->nl", u_axes(design), ik.w)
    d = np.arccos(np.clip(u_dot_w, -1.0, 1.0))
    a1, a2 = design.alpha1, design.alpha2
    lo = np.abs(d - a1)
    hi = np.minimum(d + a1, 2.0 * np.pi - d - a1)
    miss = np.maximum(np.maximum(lo - a2, a2 - hi), 0.0)
    miss = np.where(ik.excess > 0.0, np.maximum(miss, 1e-12), 0.0)
    return miss.max(axis=-1)


def require_assembly(design: Design) -> None:
    """Check that the design closes its three legs at some orientation (:func:`assembles_somewhere`).

    Raises:
        AssemblyError: it closes them at none (tilt 0-180 deg); the message names the design.
    """
    if not assembles_somewhere(design):
        d = design.degrees
        gamma = f", gamma = {d['gamma']:g} deg" if "gamma" in d else ""
        raise AssemblyError(
            f"design (alpha1, alpha2, beta) = ({d['alpha1']:g}, {d['alpha2']:g}, {d['beta']:g}) deg{gamma} cannot be "
            "assembled: no platform orientation (tilt 0-180 deg) closes all three legs"
        )
