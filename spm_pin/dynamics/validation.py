"""The validation motion of paper Sec. 5.1 (Table 1): constant input speeds, tracked forward kinematics,
inverse dynamics.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..design import Design
from ..errors import SingularityError
from ..kinematics.ik import solve_ik, u_axes, v_axes, w_axes
from ..kinematics.jacobians import jacobians, normalized_det_a
from ..kinematics.orientation import orientation_matrix
from ..kinematics.tracking import serial_events, track_forward
from .inverse import TorqueResult, cached_model, inverse_dynamics
from .trajectory import Trajectory, input_driven_trajectory

__all__ = ["SimulationSettings", "ValidationResult", "validation_motion"]

Array = NDArray[np.float64]
log = logging.getLogger(__name__)


@dataclass(frozen=True)
class SimulationSettings:
    """The [simulation] section: the Table 1 validation motion (constant input speeds).

    Keys (file units): ``orientation0`` (phi, theta, sigma) [deg]; ``input_speed`` [rad/s];
    ``external_moment`` [N m], base frame; ``duration`` [s] > 0; ``dt`` [s] > 0; ``on_singularity``
    (added key): ``"error"`` (default; a parallel singularity aborts with :class:`SingularityError`) or
    ``"truncate"`` (keep the motion up to the last sample before it and record the event).

    Attributes: ``orientation0`` in radians, the others in SI.
    """

    orientation0: tuple[float, float, float]
    input_speed: tuple[float, float, float]
    external_moment: tuple[float, float, float] = (0.0, 0.0, 0.0)
    duration: float = 0.17
    dt: float = 0.0005
    on_singularity: str = "error"


@dataclass(frozen=True)
class ValidationResult:
    """The validation motion and its torques.

    Attributes:
        trajectory: the motion (t, orientation, inputs, ...).
        torques: inverse dynamics with the external moment.
        serial_events: legs changing working mode (b_i = 0): dicts time, leg, from_mode, to_mode.
        parallel_event: the parallel singularity that stopped the motion (``on_singularity = "truncate"``),
            as {"time", "message"}, or None.
        b: (n, 3) b_i = (u_i x v_i) . w_i along the motion.
        det_a: (n,) normalized det A (rows a_i / |a_i|).
    """

    trajectory: Trajectory
    torques: TorqueResult
    serial_events: list[dict[str, Any]]
    parallel_event: dict[str, Any] | None
    b: Array
    det_a: Array = field(repr=False)


def validation_motion(design: Design, settings: SimulationSettings) -> ValidationResult:
    """Paper Sec. 5.1 (Table 1): theta_in(t) = theta0 + theta_dot t from ``orientation0``, forward kinematics
    along time with ``kinematics.track_forward`` (stays on the assembly branch, continues through serial
    singularities, where the leg's working mode flips), then inverse dynamics with the external moment.

    Raises:
        UnreachableError: the initial orientation has no inverse kinematics.
        SingularityError: a parallel singularity (det A = 0) is met and ``on_singularity = "error"``.
    """
    ori0 = np.asarray(settings.orientation0, dtype=float)
    theta0 = solve_ik(design, ori0)
    Q0 = orientation_matrix(*ori0)[0]
    n = int(math.floor(settings.duration / settings.dt + 1e-9)) + 1
    t = settings.dt * np.arange(n)
    speed = np.asarray(settings.input_speed, dtype=float)
    path = theta0 + t[:, None] * speed
    parallel = None
    try:
        Q = track_forward(design, path, Q0, t)
    except SingularityError as err:
        if settings.on_singularity != "truncate":
            raise
        keep = t < err.time - 0.5 * settings.dt
        if np.count_nonzero(keep) < 2:
            raise
        parallel = {"time": err.time, "message": str(err)}
        log.warning("%s; motion truncated at t = %.4f s", err, t[keep][-1])
        t, path = t[keep], path[keep]
        Q = track_forward(design, path, Q0, t)
    events = serial_events(design, path, Q, t)
    for ev in events:
        log.info(
            "serial singularity: leg %d changes working mode %+d -> %+d at t = %.4f s",
            ev["leg"],
            ev["from_mode"],
            ev["to_mode"],
            ev["time"],
        )
    traj = input_driven_trajectory(design, t, Q, path, np.broadcast_to(speed, path.shape), np.zeros_like(path))
    spm = cached_model(design)
    torques = inverse_dynamics(spm, traj, settings.external_moment)
    v, w = v_axes(design, path), w_axes(design, Q)
    _, b = jacobians(v, w, u_axes(design))
    det_a = normalized_det_a(v, w)
    return ValidationResult(traj, torques, events, parallel, b, det_a)
