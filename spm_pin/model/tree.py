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
from ..kinematics.legs import LegGeometry, body_frame, joint_angles, proximal_link
from ..kinematics.orientation import rot_x, rot_z

__all__ = [
    "joint_angles",
    "LegGeometry",
    "JOINT_KINDS",
    "joint_name",
    "proximal_link",
    "body_frame",
    "to_pin_inertia",
    "LegGeometry",
    "TreeParameters",
    "stub_inertia",
    "platform_split_model",
]

Array = NDArray[np.float64]


#: the joints of a leg, in chain order
JOINT_KINDS: tuple[str, str, str] = ("theta", "psi", "xi")


def joint_name(leg: int, kind: str) -> str:
    """Name of joint ``kind`` (theta, psi or xi) of leg ``leg`` (0-based)."""
    return f"leg{leg + 1}_{kind}"


def to_pin_inertia(body: BodyInertia, R_link_body: Array) -> pin.Inertia:
    """A body's inertia (docs/conventions.md, 'Body frames') expressed in its link frame: com' = R com, I' = R
    I R^T."""
    com = R_link_body @ body.com
    inertia = R_link_body @ body.inertia @ R_link_body.T
    return pin.Inertia(float(body.mass), com, 0.5 * (inertia + inertia.T))


#: the design-independent rotations of the tree: Rz(eta_i) of the theta joints and of the platform's closure
#: frames
_RZ_ETA = tuple(rot_z(float(e)) for e in ETA)
_ZERO = np.zeros(3)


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
            theta_placement=tuple(pin.SE3(r, _ZERO) for r in _RZ_ETA),  # type: ignore[arg-type]
            xi_placement=pin.SE3(rot_x(g.eps), _ZERO),
            u_leg=g.u_leg,
            v0=g.v0,
            w_leg=g.w_leg,
            w_ref=g.w_ref,
            eps=g.eps,
            slider=to_pin_inertia(mp.slider, body_frame(g.pol_h)),
            distal=to_pin_inertia(mp.distal, body_frame(g.pol_e)),
            platform=to_pin_inertia(mp.platform, np.eye(3)),
            closure_platform=tuple(pin.SE3(r, np.array([0.0, 0.0, h])) for r in _RZ_ETA[1:]),  # type: ignore[arg-type]
            closure_stub=pin.SE3(np.eye(3), np.array([0.0, 0.0, h])),
        )


def stub_inertia() -> pin.Inertia:
    """The negligible inertia of a stub body (COM at O), the same as in the URDF template."""
    return pin.Inertia(STUB_MASS, np.zeros(3), STUB_INERTIA * np.eye(3))


def platform_split_model(model: pin.Model, platform_joint: int, stub_joints: NDArray[np.int_]) -> pin.Model:
    """A copy of ``model`` for forward dynamics: the platform's inertia split in thirds over
    ``platform_joint`` (leg1_xi) and the stubs of legs 2 and 3 (``stub_joints``, rotated into the stub
    frames Q Rz(eta_i)).

    Exact for the closed mechanism (the welded bodies move together), and it makes the tree's mass matrix
    positive definite, which ``constraintDynamics`` needs: with massless stubs M has a zero diagonal entry
    and it returns NaN.
    """
    fd_model = pin.Model(model)
    plat = model.inertias[platform_joint]
    third = pin.Inertia(plat.mass / 3.0, plat.lever.copy(), plat.inertia / 3.0)
    fd_model.inertias[platform_joint] = third
    for stub, eta in zip(stub_joints, ETA[1:], strict=True):
        stub = int(stub)  # negligible stub inertia (inertia.STUB_MASS) plus a third
        fd_model.inertias[stub] = model.inertias[stub] + pin.SE3(rot_z(-float(eta)), np.zeros(3)).act(third)
    return fd_model
