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
    "proximal_link",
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


def proximal_link(design: Design) -> str:
    """The name of the proximal body in link names ``leg{i}_<name>``: ``slider`` (coaxial) or ``proximal``."""
    return "slider" if design.is_coaxial else "proximal"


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


@dataclass(frozen=True)
class TreeParameters:
    """Design-dependent numbers of the tree (joint placements, axes, inertias, frame placements)."""

    theta_placement: tuple[pin.SE3, pin.SE3, pin.SE3]
    xi_placement: pin.SE3
    u_leg: Array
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
        g = LegGeometry(design)
        mp = mass_properties(design)
        h = design.R * math.cos(design.beta)
        return cls(
            theta_placement=tuple(pin.SE3(rot_z(float(e)), np.zeros(3)) for e in ETA),  # type: ignore[arg-type]
            xi_placement=pin.SE3(rot_x(g.eps), np.zeros(3)),
            u_leg=g.u_leg,
            v0=g.v0,
            w_leg=g.w_leg,
            w_ref=g.w_ref,
            eps=g.eps,
            slider=to_pin_inertia(mp.slider, body_frame(g.pol_h)),
            distal=to_pin_inertia(mp.distal, body_frame(g.pol_e)),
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
