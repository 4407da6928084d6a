"""Joint rates and accelerations of the legs (paper Eqs. 13-14), the admissible-velocity map and the
closure bias of the differentiated velocity equation (Eq. 6).

Per-leg joint order: theta (input), psi (about v_i), xi (about w_i). Rates [rad/s], accelerations [rad/s^2].
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from .jacobians import jacobians
from .vec import cross3

__all__ = [
    "leg_rates_given_inputs",
    "leg_accelerations_given_inputs",
    "admissible_velocity_map",
    "closure_bias",
    "platform_acceleration",
    "input_rates",
]

Array = NDArray[Any]


def leg_rates_given_inputs(v: Array, w: Array, omega: Array, theta_dot: Array, u: Array) -> Array:
    """Joint rates [theta_dot, psi_dot, xi_dot] of each leg from the platform and input rates.

    Solves psi_dot v + xi_dot w = omega - theta_dot u (Eq. 13) with a = v x w: psi_dot = ((r x w) . a) /
    |a|^2, xi_dot = ((v x r) . a) / |a|^2, r = omega - theta_dot u. Unlike solving the 3 x 3 system of Eq. 13
    for all three rates, this stays finite at a serial singularity (b_i = 0). v, w: (n, 3, 3); omega: (n, 3)
    [rad/s]; theta_dot: (n, 3) [rad/s] -> (n, 3 legs, 3 joints) [rad/s].
    """
    r = omega[:, None, :] - theta_dot[..., None] * u
    a = cross3(v, w)
    a2 = np.einsum("nli,nli->nl", a, a)
    psi_dot = np.einsum("nli,nli->nl", cross3(r, w), a) / a2
    xi_dot = np.einsum("nli,nli->nl", cross3(v, r), a) / a2
    return np.stack([theta_dot, psi_dot, xi_dot], axis=-1)


def leg_accelerations_given_inputs(
    v: Array, w: Array, omega: Array, omega_dot: Array, rates: Array, theta_ddot: Array, u: Array
) -> Array:
    """Joint accelerations of each leg from the platform and input accelerations (differentiated Eq. 13).

    omega_dot = theta_ddot u + psi_ddot v + xi_ddot w + psi_dot theta_dot (u x v) + xi_dot (omega x w),
    solved for (psi_ddot, xi_ddot) as in :func:`leg_rates_given_inputs`.
    v, w: (n, 3, 3); omega, omega_dot, theta_ddot: (n, 3); rates: (n, 3, 3) -> (n, 3, 3) [rad/s^2].
    """
    bias = rates[..., 1:2] * rates[..., 0:1] * cross3(u, v) + rates[..., 2:3] * cross3(omega[:, None, :], w)
    r = omega_dot[:, None, :] - bias - theta_ddot[..., None] * u
    a = cross3(v, w)
    a2 = np.einsum("nli,nli->nl", a, a)
    psi_dd = np.einsum("nli,nli->nl", cross3(r, w), a) / a2
    xi_dd = np.einsum("nli,nli->nl", cross3(v, r), a) / a2
    return np.stack([theta_ddot, psi_dd, xi_dd], axis=-1)


def admissible_velocity_map(v: Array, w: Array, u: Array) -> tuple[Array, Array]:
    """Per-leg joint rates for unit input rates, and omega per unit input rate.

    omega = A^-1 B theta_dot (Eq. 6); for theta_dot = e_k the rates of leg i follow from
    :func:`leg_rates_given_inputs`. v, w: (n, 3, 3).

    Returns:
        rates: (n, 3 legs, 3 joints, 3 inputs) d(joint rate)/d(theta_dot_k).
        Jinv: (n, 3, 3) J^-1 = A^-1 B, d omega / d theta_dot.
    """
    A, b = jacobians(v, w, u)
    Jinv = np.linalg.solve(A, b[..., None] * np.eye(3))  # A^-1 B, B = diag(b) (Eq. 6)
    n = v.shape[0]
    eye = np.eye(3)
    # r[n, leg, k, :] = omega_k - delta_{leg,k} u
    omega_k = np.swapaxes(Jinv, 1, 2)  # (n, k, xyz)
    r = omega_k[:, None, :, :] - eye[None, :, :, None] * u[None, :, None, :]
    a = cross3(v, w)  # (n, leg, xyz)
    a2 = np.einsum("nli,nli->nl", a, a)
    psi = np.einsum("nlki,nli->nlk", cross3(r, w[:, :, None, :]), a) / a2[..., None]
    xi = np.einsum("nlki,nli->nlk", cross3(v[:, :, None, :], r), a) / a2[..., None]
    theta = np.broadcast_to(eye, (n, 3, 3))
    return np.stack([theta, psi, xi], axis=2).astype(np.float64), np.asarray(Jinv, dtype=np.float64)


def closure_bias(A: Array, v: Array, w: Array, omega: Array, rates: Array, u: Array) -> Array:
    """c of the differentiated velocity equation A omega_dot = B theta_ddot + c (Eq. 6 differentiated).

    Dotting the differentiated Eq. 13 with a_i = v_i x w_i (a_i . v_i = a_i . w_i = 0, a_i . u_i = b_i):
    c_i = psi_dot_i theta_dot_i a_i.(u x v_i) + xi_dot_i a_i.(omega x w_i).
    A, v, w: (n, 3, 3); omega: (n, 3); rates: (n, 3 legs, 3 joints) [theta_dot, psi_dot, xi_dot] -> (n, 3).
    """
    u = np.broadcast_to(u, v.shape)
    return rates[..., 1] * rates[..., 0] * np.einsum("nli,nli->nl", A, cross3(u, v)) + rates[..., 2] * np.einsum(
        "nli,nli->nl", A, cross3(omega[:, None, :], w)
    )


def platform_acceleration(v: Array, w: Array, omega: Array, theta_dot: Array, theta_ddot: Array, u: Array) -> Array:
    """Platform angular acceleration for prescribed input accelerations: A omega_dot = B theta_ddot + c
    (:func:`closure_bias`). v, w: (n, 3, 3); omega, theta_dot, theta_ddot: (n, 3) -> (n, 3) [rad/s^2].
    """
    A, b = jacobians(v, w, u)
    rates = leg_rates_given_inputs(v, w, omega, theta_dot, u)
    return np.linalg.solve(A, (b * theta_ddot + closure_bias(A, v, w, omega, rates, u))[..., None])[..., 0]


def input_rates(v: Array, w: Array, omega: Array, omega_dot: Array, u: Array) -> tuple[Array, Array]:
    """theta_dot = J omega (Eq. 8) and theta_ddot from A omega_dot = B theta_ddot + c (differentiated Eq. 6).

    c_i = psi_dot_i theta_dot_i a_i.(u x v_i) + xi_dot_i a_i.(omega x w_i).
    """
    A, b = jacobians(v, w, u)
    theta_dot = np.einsum("nli,ni->nl", A, omega) / b  # Eq. 8
    rates = leg_rates_given_inputs(v, w, omega, theta_dot, u)
    c = closure_bias(A, v, w, omega, rates, u)
    theta_ddot = (np.einsum("nli,ni->nl", A, omega_dot) - c) / b
    return theta_dot, theta_ddot
