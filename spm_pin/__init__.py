"""spm_pin: dynamic modelling and multiobjective design of spherical parallel manipulators (coaxial, general).

Implements Wu, Caro, Bai, Kepler, "Dynamic modeling and design optimization of a 3-DOF spherical
parallel manipulator", Robotics and Autonomous Systems 62 (2014), with Pinocchio.
"""

from __future__ import annotations

__version__ = "0.1.0"

from .design import BodyMass, Design, MassModel, Material, SlidingUnit
from .errors import AssemblyError, ConfigError, SingularityError, SpmError, UnreachableError
from .inertia import MassProperties, mass_properties, total_mass
from .kinematics import (
    forward_kinematics,
    inverse_condition,
    inverse_kinematics,
    kinematic_jacobian,
    orientation_matrix,
    solve_ik,
    track_forward,
    workspace_grid,
)

#: names exported lazily (their modules import Pinocchio, xacro or pymoo, which take a while to load)
_LAZY = {
    "urdf_string": "urdf",
    "export_urdf": "urdf",
    "SpmModel": "model",
    "eq30_trajectory": "dynamics",
    "inverse_dynamics": "dynamics",
    "trajectory_torques": "dynamics",
    "validation_motion": "dynamics",
    "SimulationSettings": "dynamics",
    "StiffnessSettings": "stiffness",
    "cartesian_stiffness": "stiffness",
    "cartesian_compliance": "stiffness",
    "worst_deflections": "stiffness",
    "EvaluationSettings": "evaluate",
    "Evaluator": "evaluate",
}


def __getattr__(name: str) -> object:
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(f".{_LAZY[name]}", __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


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
    "forward_kinematics",
    "track_forward",
    *_LAZY,
]
