"""The SPM as a Pinocchio model: kinematic tree and loop closures."""

from __future__ import annotations

from .closed_loop import DEFAULT_BAUMGARTE, DEFAULT_PROXIMAL, ClosureResidual, SpmModel, closure_residual
from .tree import (
    JOINT_KINDS,
    LegGeometry,
    TreeParameters,
    body_frame,
    joint_angles,
    joint_name,
    stub_inertia,
    to_pin_inertia,
)

__all__ = [
    "joint_angles",
    "JOINT_KINDS",
    "joint_name",
    "body_frame",
    "to_pin_inertia",
    "LegGeometry",
    "TreeParameters",
    "stub_inertia",
    "DEFAULT_BAUMGARTE",
    "DEFAULT_PROXIMAL",
    "ClosureResidual",
    "closure_residual",
    "SpmModel",
]
