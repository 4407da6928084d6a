"""Link-stiffness model of the SPM: curved-beam links, virtual-joint legs, deflections (paper Sec. 4.3.3)."""

from __future__ import annotations

from .beam import (
    SHEAR_FACTOR,
    TORSION_FACTOR,
    SectionProperties,
    arc_compliance,
    arc_stiffness,
    link_compliances,
    link_frames,
    rotate_compliance,
    section_properties,
)
from .settings import MOMENT_SETS, StiffnessSettings
from .vjm import (
    DeflectionResult,
    cartesian_compliance,
    cartesian_stiffness,
    leg_stiffness,
    solve_spd,
    strength_constraints,
    worst_deflections,
)

__all__ = [
    "TORSION_FACTOR",
    "SHEAR_FACTOR",
    "SectionProperties",
    "section_properties",
    "arc_compliance",
    "arc_stiffness",
    "rotate_compliance",
    "link_frames",
    "link_compliances",
    "MOMENT_SETS",
    "StiffnessSettings",
    "solve_spd",
    "leg_stiffness",
    "cartesian_stiffness",
    "cartesian_compliance",
    "DeflectionResult",
    "worst_deflections",
    "strength_constraints",
]
