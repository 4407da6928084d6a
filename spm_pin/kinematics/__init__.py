"""Kinematics of the coaxial SPM (paper Sec. 3, Eqs. 1-9, 13-14), batched over orientations."""

from __future__ import annotations

from .forward import forward_kinematics, newton_closure
from .ik import (
    ETA,
    U_AXES,
    IKResult,
    assembles_somewhere,
    closure_miss,
    guide_azimuths,
    inverse_kinematics,
    min_unit_gap,
    require_reachable,
    solve_ik,
    v_axes,
    w_axes,
    w_star,
)
from .jacobians import inverse_condition, jacobians, kinematic_jacobian, normalized_det_a
from .orientation import (
    as_angles,
    orientation_angles,
    orientation_matrix,
    rate_map,
    rate_map_dot,
    rodrigues_batch,
    rot_x,
    rot_z,
    rot_z_batch,
    rotation_exp,
    workspace_grid,
)
from .rates import (
    admissible_velocity_map,
    closure_bias,
    input_rates,
    leg_accelerations_given_inputs,
    leg_rates_given_inputs,
    platform_acceleration,
)
from .tracking import serial_events, track_forward

__all__ = [
    "as_angles",
    "orientation_matrix",
    "orientation_angles",
    "rate_map",
    "rate_map_dot",
    "workspace_grid",
    "rotation_exp",
    "rot_x",
    "rot_z",
    "rot_z_batch",
    "rodrigues_batch",
    "require_reachable",
    "ETA",
    "U_AXES",
    "w_star",
    "w_axes",
    "v_axes",
    "IKResult",
    "inverse_kinematics",
    "solve_ik",
    "guide_azimuths",
    "min_unit_gap",
    "assembles_somewhere",
    "closure_miss",
    "jacobians",
    "kinematic_jacobian",
    "inverse_condition",
    "normalized_det_a",
    "leg_rates_given_inputs",
    "leg_accelerations_given_inputs",
    "admissible_velocity_map",
    "closure_bias",
    "platform_acceleration",
    "input_rates",
    "newton_closure",
    "forward_kinematics",
    "track_forward",
    "serial_events",
]
