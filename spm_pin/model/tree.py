"""The kinematic tree of the SPM as Pinocchio sees it: joint names, placements, axes, body inertias, and
the joint angles of an assembled mechanism state.

The same tree as ``urdf_templates/spm.urdf.xacro``; conventions in docs/conventions.md, 'The Pinocchio tree'.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from ..design import Design
from ..inertia import STUB_INERTIA, STUB_MASS, BodyInertia, mass_properties
from ..kinematics.ik import ETA, w_axes
from ..kinematics.orientation import rodrigues_batch, rot_x, rot_z, rot_z_batch

__all__ = [
    "joint_angles",
    "JOINT_KINDS",
    "joint_name",
    "body_frame",
    "to_pin_inertia",
    "LegGeometry",
    "TreeParameters",
    "stub_inertia",
]

Array = NDArray[np.float64]


#: the joints of a leg, in chain order
JOINT_KINDS: tuple[str, str, str] = ("theta", "psi", "xi")


def joint_name(leg: int, kind: str) -> str:
    """Name of joint ``kind`` (theta, psi or xi) of leg ``leg`` (0-based)."""
    return f"leg{leg + 1}_{kind}"


def body_frame(angle: float) -> Array:
    """Rotation with columns (0, sX, cX), (0, -cX, sX), (1, 0, 0) (docs/conventions.md, 'Body frames')."""
    s, c = math.sin(angle), math.cos(angle)
    return np.array([[0.0, 0.0, 1.0], [s, -c, 0.0], [c, s, 0.0]])


def to_pin_inertia(body: BodyInertia, R_link_body: Array) -> pin.Inertia:
    """A body's inertia (docs/conventions.md, 'Body frames') expressed in its link frame: com' = R com, I' = R
    I R^T."""
    com = R_link_body @ body.com
    inertia = R_link_body @ body.inertia @ R_link_body.T
    return pin.Inertia(float(body.mass), com, 0.5 * (inertia + inertia.T))


class LegGeometry:
    """Axis vectors of a design's legs (no mass properties; cheap): v0, w*, w_ref [leg coordinates], eps."""

    __slots__ = ("v0", "w_leg", "w_ref", "eps")

    def __init__(self, design: Design) -> None:
        a1, a2, b = design.alpha1, design.alpha2, design.beta
        self.eps = a1 + a2 + b - math.pi
        self.v0 = np.array([0.0, math.sin(a1), -math.cos(a1)])
        self.w_leg = np.array([0.0, math.sin(b), math.cos(b)])
        self.w_ref = np.array([0.0, math.sin(math.pi - a1 - a2), math.cos(math.pi - a1 - a2)])


@dataclass(frozen=True)
class TreeParameters:
    """Design-dependent numbers of the tree (joint placements, axes, inertias, frame placements)."""

    theta_placement: tuple[pin.SE3, pin.SE3, pin.SE3]
    xi_placement: pin.SE3
    v0: Array
    w_leg: Array
    w_ref: Array
    eps: float
    slider: pin.Inertia
    distal: pin.Inertia
    platform: pin.Inertia
    closure_platform: tuple[pin.SE3, pin.SE3]
    closure_stub: pin.SE3

    @classmethod
    def of(cls, design: Design) -> TreeParameters:
        a1, a2, b = design.alpha1, design.alpha2, design.beta
        eps = a1 + a2 + b - math.pi
        v0 = np.array([0.0, math.sin(a1), -math.cos(a1)])
        w_leg = np.array([0.0, math.sin(b), math.cos(b)])
        w_ref = np.array([0.0, math.sin(math.pi - a1 - a2), math.cos(math.pi - a1 - a2)])
        mp = mass_properties(design)
        h = design.R * math.cos(b)
        return cls(
            theta_placement=tuple(pin.SE3(rot_z(float(e)), np.zeros(3)) for e in ETA),  # type: ignore[arg-type]
            xi_placement=pin.SE3(rot_x(eps), np.zeros(3)),
            v0=v0,
            w_leg=w_leg,
            w_ref=w_ref,
            eps=eps,
            slider=to_pin_inertia(mp.slider, body_frame(math.pi - a1 / 2.0)),
            distal=to_pin_inertia(mp.distal, body_frame(math.pi - a1 - a2 / 2.0)),
            platform=to_pin_inertia(mp.platform, np.eye(3)),
            closure_platform=tuple(  # type: ignore[arg-type]
                pin.SE3(rot_z(float(e)), np.array([0.0, 0.0, h])) for e in ETA[1:]
            ),
            closure_stub=pin.SE3(np.eye(3), np.array([0.0, 0.0, h])),
        )


def stub_inertia() -> pin.Inertia:
    """The negligible inertia of a stub body (COM at O), the same as in the URDF template."""
    return pin.Inertia(STUB_MASS, np.zeros(3), STUB_INERTIA * np.eye(3))


def joint_angles(design: Design, Q: ArrayLike, theta_in: ArrayLike) -> Array:
    """Joint angles [theta_i, psi_i, xi_i] per leg of the assembled mechanism
    (docs/conventions.md, 'Joint names and joint angles').

    psi_i = signed angle about v0 from w_ref to Rz(theta_i - eta_i) w_i;
    Rot(w*, xi_i) = Rx(-eps) D_i^T Q Rz(eta_i), D_i = Rz(eta_i - theta_i) Rot(v0, psi_i).
    Q: (n, 3, 3); theta_in: (n, 3) [rad] -> (n, 3 legs, 3 joints) [rad].
    """
    Q = np.asarray(Q, dtype=float).reshape(-1, 3, 3)
    th = np.asarray(theta_in, dtype=float).reshape(-1, 3)
    p = LegGeometry(design)
    w = w_axes(design, Q)  # (n, leg, xyz)
    S = rot_z_batch(ETA - th)  # slider frames (n, leg, 3, 3)
    w_loc = np.einsum("nlji,nlj->nli", S, w)  # S^T w
    v0, w_ref = p.v0, p.w_ref
    cross = np.cross(w_ref, w_loc)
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
