"""The legs in leg coordinates and the joint angles of the Pinocchio tree for a mechanism state.

Pure kinematics (no Pinocchio): shared by the tree of :mod:`spm_pin.model`, the URDF's conventions and the
MJCF export (docs/conventions.md, 'Joint names and joint angles').
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..design import Design
from . import vec
from .ik import ETA, u_axes, v_axes, w_axes

__all__ = [
    "LegGeometry",
    "joint_angles",
    "platform_x",
    "passive_angles",
    "passive_angles_from_products",
    "xi_offset",
    "body_frame",
    "proximal_link",
]

Array = NDArray[Any]

#: Rz(eta_i) e_x of the three legs as columns (xyz, leg)
_RZ_ETA_EX = np.stack([np.cos(ETA), np.sin(ETA), np.zeros(3)])


class LegGeometry:
    """Axis vectors of a design's legs in leg coordinates (no mass properties; cheap).

    In the leg's y-z plane, at polar angles from +z: u at pi - gamma, v0 at pi - gamma - alpha1, w_ref at
    pi - gamma - alpha1 - alpha2 (docs/conventions.md, 'The Pinocchio tree'). w_leg is w* of leg 1 (Eq. 5) and
    eps = gamma + alpha1 + alpha2 + beta - pi the roll of the xi joint's placement, which maps w_leg to w_ref.
    """

    __slots__ = ("u_leg", "v0", "w_leg", "w_ref", "eps", "pol_h", "pol_e")

    def __init__(self, design: Design) -> None:
        g, a1, a2, b = design.gamma, design.alpha1, design.alpha2, design.beta
        self.eps = g + a1 + a2 + b - math.pi
        self.u_leg = np.array([0.0, math.sin(g), -math.cos(g)])  # Eq. 2 in leg coordinates
        self.v0 = np.array([0.0, math.sin(g + a1), -math.cos(g + a1)])  # Eq. 3 at theta_i = 0
        self.w_leg = np.array([0.0, math.sin(b), math.cos(b)])
        self.w_ref = np.array([0.0, math.sin(math.pi - g - a1 - a2), math.cos(math.pi - g - a1 - a2)])
        self.pol_h = math.pi - g - a1 / 2.0  # e_x of the proximal body: bisector of u and v0
        self.pol_e = math.pi - g - a1 - a2 / 2.0  # e_x of the distal body: bisector of v0 and w_ref


def joint_angles(design: Design, Q: ArrayLike, theta_in: ArrayLike) -> Array:
    """Joint angles [theta_i, psi_i, xi_i] per leg of the assembled mechanism
    (docs/conventions.md, 'Joint names and joint angles'), by :func:`passive_angles`.

    Q: (n, 3, 3); theta_in: (n, 3) [rad] -> (n, 3 legs, 3 joints) [rad].
    """
    Q = np.asarray(Q, dtype=float).reshape(-1, 3, 3)
    th = np.asarray(theta_in, dtype=float).reshape(-1, 3)
    u = u_axes(design)
    U: vec.Vec = (u[:, 0], u[:, 1], u[:, 2])
    psi, xi = passive_angles(design, U, vec.split(v_axes(design, th)), vec.split(w_axes(design, Q)), platform_x(Q))
    return np.stack([th, psi, xi], axis=-1)


def platform_x(Q: ArrayLike) -> vec.Vec:
    """p_i = Q Rz(eta_i) e_x, the platform's reference direction of leg i's xi joint.

    Q: (n, 3, 3) -> components (n, 3 legs).
    """
    Q = np.asarray(Q, dtype=float).reshape(-1, 3, 3)
    p = Q.reshape(-1, 3) @ _RZ_ETA_EX  # one matrix product: [3 n + xyz, leg]
    p = p.reshape(-1, 3, 3)
    return p[:, 0], p[:, 1], p[:, 2]


def passive_angles(design: Design, U: vec.Vec, V: vec.Vec, W: vec.Vec, p: vec.Vec) -> tuple[Array, Array]:
    """psi_i in [-pi, pi] and xi_i in (-pi, pi] [rad] (n, 3 legs) of the assembled mechanism from its axes,
    in the base frame: :func:`passive_angles_from_products` of the products of a_i = v_i x w_i it needs.

    U: the actuated axes u_i, components (3 legs,) or (n, 3); V, W: v_i, w_i (n, 3) per component; p: of
    :func:`platform_x`.
    """
    A = vec.cross(V, W)  # a_i (Eq. 7a)
    return passive_angles_from_products(
        design, vec.dot(U, A), vec.dot(V, W), vec.dot(U, W), vec.dot(p, vec.cross(W, A)), vec.dot(A, p)
    )


def passive_angles_from_products(
    design: Design, b: Array, vw: Array, uw: Array, p_wa: Array, a_p: Array
) -> tuple[Array, Array]:
    """psi_i in [-pi, pi] and xi_i in (-pi, pi] [rad] from b_i = u_i . a_i (Eq. 7b), v_i . w_i, u_i . w_i,
    p_i . (w_i x a_i) and a_i . p_i, a_i = v_i x w_i, p_i of :func:`platform_x` (each (n, 3 legs)).

    psi_i is the signed angle about v_i from w_ref to w_i, where w_ref = cos(a1 + a2) u_i + sin(a1 + a2) N is
    the proximal body's reference of w_i (N the unit vector of the leg's plane normal to u_i, towards v_i).
    Normal to v_i, w_ref is a positive multiple of t = cos(a1) v_i - u_i, so psi_i = atan2(v_i . (t x w_i),
    t . w_i) with v_i . (t x w_i) = -v_i . (u_i x w_i) = b_i and t . w_i = cos(a1) v_i . w_i - u_i . w_i.
    xi_i is the angle about w_i, in the xi joint's frame F (where w_i = w_leg and v_i = Rx(-eps) v0,
    :class:`LegGeometry`), from e_x to Q Rz(eta_i) e_x = p_i: the angle about w_i from c = w_i x v_i = -a_i
    (fixed in F) to p_i, atan2(w_i . (c x p_i), c . p_i) = atan2(-p_i . (w_i x a_i), -a_i . p_i), plus the
    design's constant angle from e_x to c in F (docs/conventions.md, 'Joint names and joint angles').
    """
    psi = np.arctan2(b, math.cos(design.alpha1) * vw - uw)
    xi = np.arctan2(-p_wa, -a_p) + xi_offset(design)
    xi = np.where(xi > math.pi, xi - 2.0 * math.pi, np.where(xi <= -math.pi, xi + 2.0 * math.pi, xi))
    return psi, xi


def xi_offset(design: Design) -> float:
    """The angle [rad] about w_leg from e_x to c = w_leg x Rx(-eps) v0 in the xi joint's frame (the reference
    of :func:`passive_angles_from_products`): atan2(w_leg . (e_x x c), e_x . c)."""
    g = LegGeometry(design)
    ce, se = math.cos(g.eps), math.sin(g.eps)
    vf = (g.v0[0], ce * g.v0[1] + se * g.v0[2], -se * g.v0[1] + ce * g.v0[2])  # Rx(-eps) v0
    wl = g.w_leg
    c = (wl[1] * vf[2] - wl[2] * vf[1], wl[2] * vf[0] - wl[0] * vf[2], wl[0] * vf[1] - wl[1] * vf[0])
    return math.atan2(wl[1] * -c[2] + wl[2] * c[1], c[0])  # e_x x c = (0, -c_z, c_y)


def body_frame(angle: float) -> Array:
    """A link's body frame in its leg frame: the rotation (3, 3) with columns (0, sX, cX), (0, -cX, sX),
    (1, 0, 0), X = ``angle`` [rad] the polar angle of its e_x from +z in the leg's y-z plane
    (docs/conventions.md, 'Body frames')."""
    s, c = math.sin(angle), math.cos(angle)
    return np.array([[0.0, 0.0, 1.0], [s, -c, 0.0], [c, s, 0.0]])


def proximal_link(design: Design) -> str:
    """The name of the proximal body in link names ``leg{i}_<name>``: ``slider`` (coaxial) or ``proximal``."""
    return "slider" if design.is_coaxial else "proximal"
