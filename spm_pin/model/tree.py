"""The kinematic tree of the SPM as Pinocchio sees it: joint names, placements, axes, body inertias, and
the joint angles of an assembled mechanism state.

The same tree as ``urdf_templates/spm.urdf.xacro``; conventions in docs/conventions.md, 'The Pinocchio tree'.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from ..design import Design
from ..inertia import STUB_INERTIA, STUB_MASS, BodyInertia, mass_properties
from ..kinematics.ik import ETA
from ..kinematics.orientation import rot_x, rot_z

__all__ = ["JOINT_KINDS", "joint_name", "body_frame", "to_pin_inertia", "LegGeometry", "TreeParameters", "stub_inertia"]

Array = NDArray[np.float64]


#: the joints of a leg, in chain order
JOINT_KINDS: tuple[str, str, str] = ("theta", "psi", "xi")


def joint_name(leg: int, kind: str) -> str:
    """Name of joint ``kind`` (theta, psi or xi) of leg ``leg`` (0-based)."""
    return f"leg{leg + 1}_{kind}"


def body_frame(angle: float) -> Array:
    """Rotation with columns (0, sX, cX), (0, -cX, sX), (1, 0, 0) (CONVENTIONS-internal.md body frames)."""
    s, c = math.sin(angle), math.cos(angle)
    return np.array([[0.0, 0.0, 1.0], [s, -c, 0.0], [c, s, 0.0]])


def to_pin_inertia(body: BodyInertia, R_link_body: Array) -> pin.Inertia:
    """A body's inertia (DESIGN body frame) expressed in its link frame: com' = R com, I' = R I R^T."""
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
