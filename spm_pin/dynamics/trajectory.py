"""Platform motions with their inputs: the trajectories of paper Eq. 30 and input-driven motions.

Shapes: n samples; per-sample vectors (n, 3); orientations (n, 3, 3); radians and seconds.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..design import Design
from ..kinematics.ik import inverse_kinematics, require_reachable, u_axes, v_axes, w_axes
from ..kinematics.jacobians import jacobians
from ..kinematics.orientation import orientation_angles, orientation_matrix, rate_map, rate_map_dot
from ..kinematics.rates import closure_bias, input_rates, leg_rates_given_inputs

__all__ = [
    "Trajectory",
    "eq30_orientation",
    "eq30_motion",
    "eq30_trajectory",
    "input_driven_trajectory",
    "trajectory_orientations",
]

Array = NDArray[np.float64]


@dataclass(frozen=True)
class Trajectory:
    """A platform motion with the matching inputs.

    Attributes:
        t: (n,) time [s].
        orientation: (n, 3) (phi, tilt, sigma) [rad].
        Q: (n, 3, 3) orientations (Eq. 1).
        omega: (n, 3) platform angular velocity [rad/s] (base frame).
        omega_dot: (n, 3) angular acceleration [rad/s^2].
        theta_in: (n, 3) input angles [rad] (unwrapped along time).
        theta_dot: (n, 3) input rates [rad/s].
        theta_ddot: (n, 3) input accelerations [rad/s^2].
    """

    t: Array
    orientation: Array
    Q: Array
    omega: Array
    omega_dot: Array
    theta_in: Array
    theta_dot: Array
    theta_ddot: Array

    def __len__(self) -> int:
        return int(self.t.shape[0])

    def subset(self, index: ArrayLike) -> Trajectory:
        """The samples ``index`` of the trajectory."""
        idx = np.asarray(index)
        return Trajectory(*(getattr(self, f)[idx] for f in _TRAJ_FIELDS))


_TRAJ_FIELDS = ("t", "orientation", "Q", "omega", "omega_dot", "theta_in", "theta_dot", "theta_ddot")


def eq30_orientation(which: int, t: ArrayLike) -> tuple[Array, Array, Array]:
    """Orientation angles of trajectory ``which`` (1 or 2) of Eq. 30 and their time derivatives.

    (1) phi = pi cos t, tilt = pi/4, sigma = pi/2 cos t; (2) phi = pi/2 cos t, tilt = pi/4, sigma = pi cos t.
    t: (n,) [s] -> angles, rates, accelerations, each (n, 3) [rad, rad/s, rad/s^2].
    """
    if which not in (1, 2):
        raise ValueError(f"Eq. 30 has trajectories 1 and 2, got {which!r}")
    t = np.atleast_1d(np.asarray(t, dtype=float))
    kp, ks = (math.pi, math.pi / 2.0) if which == 1 else (math.pi / 2.0, math.pi)
    c, s = np.cos(t), np.sin(t)
    zero = np.zeros_like(t)
    ang = np.stack([kp * c, np.full_like(t, math.pi / 4.0), ks * c], axis=-1)  # Eq. 30
    rate = np.stack([-kp * s, zero, -ks * s], axis=-1)
    acc = np.stack([-kp * c, zero, -ks * c], axis=-1)
    return ang, rate, acc


def eq30_motion(
    which: int, n_samples: int = 200, t: ArrayLike | None = None
) -> tuple[Array, Array, Array, Array, Array]:
    """The platform's side of trajectory ``which`` of Eq. 30, the same for every design: times t (n,) [s]
    (``n_samples`` over [0, 2 pi] s, both ends included, unless ``t`` is given), angles (n, 3) [rad],
    Q (n, 3, 3), omega (n, 3) [rad/s] and omega_dot (n, 3) [rad/s^2] in the base frame.

    omega = Phi phi_dot (Eq. 9), omega_dot = Phi phi_ddot + Phi_dot phi_dot.
    """
    times = np.linspace(0.0, 2.0 * math.pi, int(n_samples)) if t is None else np.asarray(t, dtype=float)
    ang, rate, acc = eq30_orientation(which, times)
    Q = orientation_matrix(ang[:, 0], ang[:, 1], ang[:, 2])
    Phi = rate_map(ang[:, 0], ang[:, 1])
    omega = np.einsum("nij,nj->ni", Phi, rate)  # Eq. 9
    Phi_dot = rate_map_dot(ang[:, 0], ang[:, 1], rate[:, 0], rate[:, 1])
    omega_dot = np.einsum("nij,nj->ni", Phi, acc) + np.einsum("nij,nj->ni", Phi_dot, rate)
    return times, ang, Q, omega, omega_dot


def eq30_trajectory(design: Design, which: int, n_samples: int = 200, t: ArrayLike | None = None) -> Trajectory:
    """Trajectory ``which`` of Eq. 30 over t in [0, 2 pi] s (``n_samples`` points, both ends included).

    omega = Phi phi_dot (Eq. 9), omega_dot = Phi phi_ddot + Phi_dot phi_dot; inputs by inverse kinematics
    in the design's working modes.

    Raises:
        UnreachableError: some sample has no real inverse kinematics (the first one is named).
    """
    times, ang, Q, omega, omega_dot = eq30_motion(which, n_samples, t)
    ik = inverse_kinematics(design, Q)
    require_reachable(ik, ang)
    theta_dot, theta_ddot = input_rates(ik.v, ik.w, omega, omega_dot, u_axes(design))
    theta_in = np.unwrap(ik.theta_in, axis=0) if len(times) > 1 else ik.theta_in
    return Trajectory(times, ang, Q, omega, omega_dot, theta_in, theta_dot, theta_ddot)


def input_driven_trajectory(
    design: Design,
    t: ArrayLike,
    Q: ArrayLike,
    theta_in: ArrayLike,
    theta_dot: ArrayLike,
    theta_ddot: ArrayLike,
) -> Trajectory:
    """A trajectory given by its inputs and the tracked orientations (e.g. from ``track_forward``).

    omega = A^-1 B theta_dot (Eq. 6); omega_dot = A^-1 (B theta_ddot + c) (differentiated Eq. 6), both
    finite at a serial singularity (b_i = 0).
    """
    Q = np.asarray(Q, dtype=float).reshape(-1, 3, 3)
    th = np.asarray(theta_in, dtype=float).reshape(-1, 3)
    thd = np.asarray(theta_dot, dtype=float).reshape(-1, 3)
    thdd = np.asarray(theta_ddot, dtype=float).reshape(-1, 3)
    v, w = v_axes(design, th), w_axes(design, Q)
    u = u_axes(design)
    A, b = jacobians(v, w, u)
    omega = np.linalg.solve(A, (b * thd)[..., None])[..., 0]  # Eq. 6
    rates = leg_rates_given_inputs(v, w, omega, thd, u)
    c = closure_bias(A, v, w, omega, rates, u)
    omega_dot = np.linalg.solve(A, (b * thdd + c)[..., None])[..., 0]
    ori = orientation_angles(Q)
    if len(ori) > 1:
        ori[:, 0] = np.unwrap(ori[:, 0])
        ori[:, 2] = np.unwrap(ori[:, 2])
    return Trajectory(np.asarray(t, dtype=float), ori, Q, omega, omega_dot, th, thd, thdd)


def trajectory_orientations(which: int, n_samples: int) -> Array:
    """Orientations (phi, tilt, sigma) [rad] of the Eq. 30 trajectory ``which`` (1 or 2) at the
    ``n_samples`` times of :func:`spm_pin.dynamics.eq30_trajectory` (uniform over [0, 2 pi] s, both ends
    included). -> (n_samples, 3)."""
    return eq30_orientation(which, np.linspace(0.0, 2.0 * np.pi, int(n_samples)))[0]
