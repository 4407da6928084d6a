"""spm_pin: dynamic modelling and multiobjective design of coaxial spherical parallel manipulators.

Implements Wu, Caro, Bai, Kepler, "Dynamic modeling and design optimization of a 3-DOF spherical
parallel manipulator", Robotics and Autonomous Systems 62 (2014), with Pinocchio.
"""

from __future__ import annotations

__version__ = "0.1.0"

from .design import BodyMass, Design, MassModel, Material, SlidingUnit
from .errors import AssemblyError, ConfigError, SingularityError, SpmError, UnreachableError
from .inertia import MassProperties, mass_properties, total_mass
from .kinematics import (
    inverse_condition,
    inverse_kinematics,
    kinematic_jacobian,
    orientation_matrix,
    solve_ik,
    workspace_grid,
)

__all__ = [
    "__version__",
    "Design",
    "BodyMass",
    "MassModel",
    "Material",
    "SlidingUnit",
    "SpmError",
    "ConfigError",
    "UnreachableError",
    "AssemblyError",
    "SingularityError",
    "MassProperties",
    "mass_properties",
    "total_mass",
    "orientation_matrix",
    "inverse_kinematics",
    "solve_ik",
    "kinematic_jacobian",
    "inverse_condition",
    "workspace_grid",
]
