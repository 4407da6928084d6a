"""Closed-loop dynamics with Pinocchio: trajectories, inverse and forward dynamics, the validation motion."""

from __future__ import annotations

from .forward import (
    TRACKING_TOLERANCE,
    ForwardResult,
    ReplayResult,
    external_generalized_force,
    replay_forward,
    simulate_forward,
)
from .inverse import (
    GRAVITY,
    TorqueResult,
    cached_model,
    inverse_dynamics,
    multiplier_solve,
    trajectory_torques,
    tree_torques,
)
from .trajectory import Trajectory, eq30_orientation, eq30_trajectory, input_driven_trajectory, trajectory_orientations
from .validation import SimulationSettings, ValidationResult, validation_motion

__all__ = [
    "Trajectory",
    "eq30_orientation",
    "eq30_trajectory",
    "input_driven_trajectory",
    "trajectory_orientations",
    "GRAVITY",
    "TorqueResult",
    "tree_torques",
    "inverse_dynamics",
    "cached_model",
    "trajectory_torques",
    "multiplier_solve",
    "external_generalized_force",
    "ForwardResult",
    "simulate_forward",
    "TRACKING_TOLERANCE",
    "ReplayResult",
    "replay_forward",
    "SimulationSettings",
    "ValidationResult",
    "validation_motion",
]
