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

__all__ = ["LegGeometry", "joint_angles", "platform_x", "passive_angles", "body_frame", "proximal_link"]

Array = NDArray[Any]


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
    ex = np.stack([np.cos(ETA), np.sin(ETA), np.zeros(3)], axis=-1)  # (leg, xyz)
    return vec.split(np.einsum("nij,lj->nli", np.asarray(Q, dtype=float).reshape(-1, 3, 3), ex))


def passive_angles(design: Design, U: vec.Vec, V: vec.Vec, W: vec.Vec, p: vec.Vec) -> tuple[Array, Array]:
    """psi_i and xi_i [rad] (n, 3 legs) of the assembled mechanism from its axes, in the base frame.

    With S_i the proximal body's frame, N = S_i n_leg = (v_i - cos(a1) u_i) / sin(a1) completes u_i to
    the leg's plane and w_ref = cos(a1 + a2) u_i + sin(a1 + a2) N is S_i w_ref. psi_i is the signed angle
    about v_i from w_ref to w_i. xi_i is the angle about w* of Rx(-eps) D_i^T Q Rz(eta_i), read off its
    action on e_x (perpendicular to w*): D_i^T p = the components of Rot(v_i, -psi_i) p on S_i e_x,
    S_i e_y, S_i e_z, with p = Q Rz(eta_i) e_x (docs/conventions.md, 'Joint names and joint angles').

    U: the actuated axes u_i, components (3 legs,) or (n, 3); V, W: v_i, w_i (n, 3) per component; p: of
    :func:`platform_x`.
    """
    a1, a2, b, g = design.alpha1, design.alpha2, design.beta, design.gamma
    eps = g + a1 + a2 + b - math.pi
    Nv = vec.scale(1.0 / math.sin(a1), vec.sub(V, vec.scale(math.cos(a1), U)))
    Wref = vec.add(vec.scale(math.cos(a1 + a2), U), vec.scale(math.sin(a1 + a2), Nv))
    psi = np.arctan2(vec.dot(vec.cross(Wref, W), V), vec.dot(W, Wref) - vec.dot(V, Wref) * vec.dot(W, V))
    cp, sp = np.cos(psi), np.sin(psi)
    vp = vec.dot(V, p)
    pr = vec.add(vec.sub(vec.scale(cp, p), vec.scale(sp, vec.cross(V, p))), vec.scale(vp * (1.0 - cp), V))
    sg, cg = math.sin(g), math.cos(g)
    ex = vec.cross(U, Nv)
    ey = vec.add(vec.scale(sg, U), vec.scale(cg, Nv))
    ez = vec.sub(vec.scale(sg, Nv), vec.scale(cg, U))
    yy, yz = vec.dot(pr, ey), vec.dot(pr, ez)
    ce, se = math.cos(eps), math.sin(eps)
    zx, zy, zz = vec.dot(pr, ex), ce * yy + se * yz, ce * yz - se * yy  # Rx(-eps) y
    xi = np.arctan2(zy * math.cos(b) - zz * math.sin(b), zx)
    return psi, xi


def body_frame(angle: float) -> Array:
    """A link's body frame in its leg frame: the rotation (3, 3) with columns (0, sX, cX), (0, -cX, sX),
    (1, 0, 0), X = ``angle`` [rad] the polar angle of its e_x from +z in the leg's y-z plane
    (docs/conventions.md, 'Body frames')."""
    s, c = math.sin(angle), math.cos(angle)
    return np.array([[0.0, 0.0, 1.0], [s, -c, 0.0], [c, s, 0.0]])


def proximal_link(design: Design) -> str:
    """The name of the proximal body in link names ``leg{i}_<name>``: ``slider`` (coaxial) or ``proximal``."""
    return "slider" if design.is_coaxial else "proximal"
