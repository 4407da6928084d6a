"""Independent reference implementations used by the tests (second formulations, not spm_pin's code).

Each helper solves the same problem as a function of spm_pin by another route, so that a test comparing
the two can fail when either is wrong.
"""

from __future__ import annotations

import re
from typing import Any

import numpy as np
from numpy.typing import NDArray

from spm_pin.kinematics import U_AXES

Array = NDArray[Any]


def leg_joint_rates(v: Array, w: Array, omega: Array) -> Array:
    """Joint rates [theta_dot_i, psi_dot_i, xi_dot_i] of each leg for a platform angular velocity.

    Solves omega = theta_dot u + psi_dot v + xi_dot w (Eq. 13) per leg as a 3 x 3 linear system (spm_pin uses the cross-product formulas
    of :func:`spm_pin.kinematics.leg_rates_given_inputs`); psi_dot equals Eq. 14.
    v, w: (n, 3, 3); omega: (n, 3) [rad/s] -> (n, 3 legs, 3 joints) [rad/s].
    """
    M = np.stack([np.broadcast_to(U_AXES, v.shape), v, w], axis=-1)  # (n, leg, xyz, joint)
    rhs = np.broadcast_to(omega[:, None, :], v.shape)
    return np.linalg.solve(M, rhs[..., None])[..., 0]


def leg_joint_accelerations(v: Array, w: Array, omega: Array, omega_dot: Array, rates: Array) -> Array:
    """Joint accelerations of each leg, from differentiating Eq. 13.

    With u fixed, v_dot = theta_dot u x v and w_dot = omega x w, so
    omega_dot = theta_ddot u + psi_ddot v + xi_ddot w + psi_dot theta_dot (u x v) + xi_dot (omega x w).
    v, w: (n, 3, 3); omega, omega_dot: (n, 3); rates: (n, 3, 3) from :func:`leg_joint_rates`.
    Returns (n, 3 legs, 3 joints) [rad/s^2].
    """
    u = np.broadcast_to(U_AXES, v.shape)
    M = np.stack([u, v, w], axis=-1)
    bias = rates[..., 1:2] * rates[..., 0:1] * np.cross(u, v) + rates[..., 2:3] * np.cross(omega[:, None, :], w)
    rhs = omega_dot[:, None, :] - bias
    return np.linalg.solve(M, rhs[..., None])[..., 0]


_EXTERNAL = re.compile(
    r"""(?:\b(?:src|href|action|poster|data)\s*=\s*["']?\s*(?:https?:)?//)"""
    r"""|(?:\bimport\b[^;"'\n]{0,200}?["']\s*(?:https?:)?//)"""
    r"""|(?:\burl\(\s*["']?\s*(?:https?:)?//)"""
    r"""|(?:\b(?:fetch|importScripts)\(\s*["']\s*(?:https?:)?//)""",
    re.IGNORECASE,
)


def external_urls(page: str) -> list[str]:
    """Places where an HTML page would load something from the network (src/href/import/url()/fetch)."""
    return [page[max(m.start() - 40, 0) : m.end() + 60] for m in _EXTERNAL.finditer(page)]
