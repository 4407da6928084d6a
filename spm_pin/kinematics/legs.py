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
from .ik import ETA, w_axes
from .orientation import rodrigues_batch, rot_x, rot_z_batch
from .vec import cross3

__all__ = ["LegGeometry", "joint_angles", "body_frame", "proximal_link"]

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
    (docs/conventions.md, 'Joint names and joint angles').

    With S_i = Rz(eta_i) Rot(u_leg, theta_i) the proximal body's frame (Rz(eta_i - theta_i) when coaxial):
    psi_i = signed angle about v0 from w_ref to S_i^T w_i;
    Rot(w*, xi_i) = Rx(-eps) D_i^T Q Rz(eta_i), D_i = S_i Rot(v0, psi_i).
    Q: (n, 3, 3); theta_in: (n, 3) [rad] -> (n, 3 legs, 3 joints) [rad].
    """
    Q = np.asarray(Q, dtype=float).reshape(-1, 3, 3)
    th = np.asarray(theta_in, dtype=float).reshape(-1, 3)
    p = LegGeometry(design)
    w = w_axes(design, Q)  # (n, leg, xyz)
    if design.is_coaxial:
        S = rot_z_batch(ETA - th)  # proximal (sliding-unit) frames (n, leg, 3, 3)
    else:
        S = rot_z_batch(ETA) @ rodrigues_batch(p.u_leg, th)
    w_loc = np.einsum("nlji,nlj->nli", S, w)  # S^T w
    v0, w_ref = p.v0, p.w_ref
    cross = cross3(w_ref, w_loc)
    num = cross @ v0
    den = w_loc @ w_ref - (v0 @ w_ref) * (w_loc @ v0)
    psi = np.arctan2(num, den)
    D = S @ rodrigues_batch(v0, psi)  # distal frames
    Rz_eta = rot_z_batch(ETA)
    Rxi = rot_x(-p.eps) @ np.swapaxes(D, -1, -2) @ Q[:, None] @ Rz_eta  # (n, leg, 3, 3)
    vee = 0.5 * np.stack(
        [
            Rxi[..., 2, 1] - Rxi[..., 1, 2],
            Rxi[..., 0, 2] - Rxi[..., 2, 0],
            Rxi[..., 1, 0] - Rxi[..., 0, 1],
        ],
        axis=-1,
    )
    xi = np.arctan2(vee @ p.w_leg, 0.5 * (np.trace(Rxi, axis1=-2, axis2=-1) - 1.0))
    return np.stack([th, psi, xi], axis=-1)


def body_frame(angle: float) -> Array:
    """A link's body frame in its leg frame: the rotation (3, 3) with columns (0, sX, cX), (0, -cX, sX),
    (1, 0, 0), X = ``angle`` [rad] the polar angle of its e_x from +z in the leg's y-z plane
    (docs/conventions.md, 'Body frames')."""
    s, c = math.sin(angle), math.cos(angle)
    return np.array([[0.0, 0.0, 1.0], [s, -c, 0.0], [c, s, 0.0]])


def proximal_link(design: Design) -> str:
    """The name of the proximal body in link names ``leg{i}_<name>``: ``slider`` (coaxial) or ``proximal``."""
    return "slider" if design.is_coaxial else "proximal"
