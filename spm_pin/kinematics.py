"""Kinematics of the coaxial SPM (paper Sec. 3, Eqs. 1-9, 13-14), batched over orientations.

Shapes: ``n`` orientations, 3 legs, 3 components. Axes arrays are ``(n, 3, 3)`` indexed
``[sample, leg, xyz]``. Orientation angles are (phi, tilt, sigma) = azimuth, tilt, torsion [rad];
the input angles are ``theta_in`` [rad] (never called ``theta``, which is the tilt in the paper).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .design import Design
from .errors import UnreachableError

__all__ = [
    "ETA",
    "U_AXES",
    "orientation_matrix",
    "orientation_angles",
    "rate_map",
    "rate_map_dot",
    "w_star",
    "w_axes",
    "v_axes",
    "IKResult",
    "inverse_kinematics",
    "solve_ik",
    "jacobians",
    "kinematic_jacobian",
    "inverse_condition",
    "leg_joint_rates",
    "leg_joint_accelerations",
    "platform_acceleration",
    "closure_bias",
    "workspace_grid",
    "guide_azimuths",
    "min_unit_gap",
    "forward_kinematics",
    "track_forward",
    "serial_events",
    "assembles_somewhere",
]

Array = NDArray[Any]

#: eta_i = 2 (i - 1) pi / 3 [rad]
ETA: Array = np.array([0.0, 2.0 * np.pi / 3.0, 4.0 * np.pi / 3.0])
#: u_i = [0, 0, -1] for every leg (Eq. 2 with gamma = 0), shape (3, 3)
U_AXES: Array = np.tile(np.array([0.0, 0.0, -1.0]), (3, 1))


def _as_angles(*angles: ArrayLike) -> list[Array]:
    arrs = np.broadcast_arrays(*[np.asarray(x, dtype=float) for x in angles])
    return [np.atleast_1d(a) for a in arrs]


def orientation_matrix(phi: ArrayLike, tilt: ArrayLike, sigma: ArrayLike) -> Array:
    """Q = Rz(phi) Ry(tilt) Rz(sigma - phi) (Eq. 1). Angles [rad], shape (n,) -> (n, 3, 3)."""
    phi, tilt, sigma = _as_angles(phi, tilt, sigma)
    cp, sp = np.cos(phi), np.sin(phi)
    ct, st = np.cos(tilt), np.sin(tilt)
    psi = sigma - phi
    cs, ss = np.cos(psi), np.sin(psi)
    Q = np.empty(phi.shape + (3, 3))
    # Rz(phi) Ry(tilt) = [[cp ct, -sp, cp st], [sp ct, cp, sp st], [-st, 0, ct]]
    Q[..., 0, 0] = cp * ct * cs - sp * ss
    Q[..., 0, 1] = -cp * ct * ss - sp * cs
    Q[..., 0, 2] = cp * st
    Q[..., 1, 0] = sp * ct * cs + cp * ss
    Q[..., 1, 1] = -sp * ct * ss + cp * cs
    Q[..., 1, 2] = sp * st
    Q[..., 2, 0] = -st * cs
    Q[..., 2, 1] = st * ss
    Q[..., 2, 2] = ct
    return Q


def orientation_angles(Q: ArrayLike) -> Array:
    """Inverse of Eq. 1: (n, 3, 3) -> (n, 3) [phi, tilt, sigma] [rad], tilt in [0, pi].

    At tilt = 0 the azimuth is undefined; phi = 0 is returned there and sigma carries the rotation.
    """
    Q = np.asarray(Q, dtype=float).reshape(-1, 3, 3)
    tilt = np.arccos(np.clip(Q[:, 2, 2], -1.0, 1.0))
    st = np.hypot(Q[:, 0, 2], Q[:, 1, 2])
    small = st < 1e-12
    phi = np.where(small, 0.0, np.arctan2(Q[:, 1, 2], Q[:, 0, 2]))
    psi = np.arctan2(Q[:, 2, 1], -Q[:, 2, 0])  # sigma - phi
    sigma_small = np.arctan2(Q[:, 1, 0], Q[:, 0, 0])
    sigma = np.where(small, sigma_small, phi + psi)
    sigma = (sigma + np.pi) % (2.0 * np.pi) - np.pi
    return np.stack([phi, tilt, sigma], axis=-1)


def rate_map(phi: ArrayLike, tilt: ArrayLike) -> Array:
    """Phi(phi, tilt) of Eq. 9: omega = Phi [phi_dot, tilt_dot, sigma_dot]. Shape (n, 3, 3)."""
    phi, tilt = _as_angles(phi, tilt)
    cp, sp, ct, st = np.cos(phi), np.sin(phi), np.cos(tilt), np.sin(tilt)
    M = np.zeros(phi.shape + (3, 3))
    M[..., 0, 0], M[..., 0, 1], M[..., 0, 2] = -st * cp, -sp, st * cp
    M[..., 1, 0], M[..., 1, 1], M[..., 1, 2] = -st * sp, cp, st * sp
    M[..., 2, 0], M[..., 2, 1], M[..., 2, 2] = 1.0 - ct, 0.0, ct
    return M


def rate_map_dot(phi: ArrayLike, tilt: ArrayLike, phi_dot: ArrayLike, tilt_dot: ArrayLike) -> Array:
    """Time derivative of Phi (Eq. 9), for omega_dot = Phi phi_ddot + Phi_dot phi_dot. Shape (n, 3, 3)."""
    phi, tilt, pd, td = _as_angles(phi, tilt, phi_dot, tilt_dot)
    cp, sp, ct, st = np.cos(phi), np.sin(phi), np.cos(tilt), np.sin(tilt)
    M = np.zeros(phi.shape + (3, 3))
    M[..., 0, 0] = -ct * cp * td + st * sp * pd
    M[..., 0, 1] = -cp * pd
    M[..., 0, 2] = ct * cp * td - st * sp * pd
    M[..., 1, 0] = -ct * sp * td - st * cp * pd
    M[..., 1, 1] = -sp * pd
    M[..., 1, 2] = ct * sp * td + st * cp * pd
    M[..., 2, 0] = st * td
    M[..., 2, 2] = -st * td
    return M


def w_star(beta: float) -> Array:
    """w_i* = [-sin eta_i sin beta, cos eta_i sin beta, cos beta] (Eq. 5). Shape (3, 3) [leg, xyz]."""
    sb, cb = np.sin(beta), np.cos(beta)
    return np.stack([-np.sin(ETA) * sb, np.cos(ETA) * sb, np.full(3, cb)], axis=-1)


def w_axes(design: Design, Q: ArrayLike) -> Array:
    """w_i = Q w_i* (Eq. 4): (n, 3, 3) rotations -> (n, 3, 3) [sample, leg, xyz]."""
    Q = np.asarray(Q, dtype=float).reshape(-1, 3, 3)
    return np.einsum("nij,lj->nli", Q, w_star(design.beta))


def v_axes(design: Design, theta_in: ArrayLike) -> Array:
    """v_i = [sin(theta_i - eta_i) sin a1, cos(theta_i - eta_i) sin a1, -cos a1] (Eq. 3, gamma = 0).

    theta_in: (n, 3) input angles [rad] -> (n, 3, 3).
    """
    th = np.asarray(theta_in, dtype=float).reshape(-1, 3) - ETA
    s1, c1 = np.sin(design.alpha1), np.cos(design.alpha1)
    return np.stack([np.sin(th) * s1, np.cos(th) * s1, np.full(th.shape, -c1)], axis=-1)


@dataclass(frozen=True)
class IKResult:
    """Inverse kinematics of n orientations.

    Attributes:
        theta_in: (n, 3) input angles [rad] in (-pi, pi] (clamped where unreachable).
        excess: (n, 3) how far |cos argument| exceeds 1 per leg (0 where the leg closes).
        reachable: (n,) True where all three legs close.
        w: (n, 3, 3) top axes w_i.
        v: (n, 3, 3) intermediate axes v_i.
    """

    theta_in: Array
    excess: Array
    reachable: Array
    w: Array
    v: Array


def inverse_kinematics(design: Design, Q: ArrayLike, working_mode: ArrayLike | None = None) -> IKResult:
    """Input angles for given platform orientations (closure v_i . w_i = cos a2).

    With v_i from Eq. 3, v_i . w_i = s1 rho_i cos(theta_i - eta_i - mu_i) - c1 w_iz, where
    rho_i, mu_i are the polar coordinates of (w_ix, w_iy) measured from +y. The root
    theta_i = eta_i + mu_i - m_i acos(c) gives b_i = m_i s1 rho_i sqrt(1 - c^2), so the working mode
    m_i = +1 selects b_i > 0 (DESIGN.md section 1).

    Args:
        design: the design.
        Q: (n, 3, 3) orientations.
        working_mode: (3,) or (n, 3) modes; default ``design.working_mode``.
    """
    mode = np.asarray(design.working_mode if working_mode is None else working_mode, dtype=float)
    w = w_axes(design, Q)
    s1, c1, c2 = np.sin(design.alpha1), np.cos(design.alpha1), np.cos(design.alpha2)
    rho = np.hypot(w[..., 0], w[..., 1])
    mu = np.arctan2(w[..., 0], w[..., 1])
    with np.errstate(divide="ignore", invalid="ignore"):
        c = (c2 + c1 * w[..., 2]) / (s1 * rho)
    c = np.where(np.isfinite(c), c, np.inf)
    excess = np.maximum(np.abs(c) - 1.0, 0.0)
    excess = np.where(np.isfinite(excess), excess, 1e6)
    theta = ETA + mu - mode * np.arccos(np.clip(c, -1.0, 1.0))
    theta = (theta + np.pi) % (2.0 * np.pi) - np.pi
    return IKResult(theta, excess, np.all(excess == 0.0, axis=-1), w, v_axes(design, theta))


def solve_ik(design: Design, orientation: ArrayLike) -> Array:
    """Input angles [rad] of one or many orientations (phi, tilt, sigma) [rad]; raises when unreachable.

    Args:
        orientation: (3,) or (n, 3) [rad].

    Returns:
        (3,) or (n, 3) input angles [rad].

    Raises:
        UnreachableError: naming the first unreachable orientation (in degrees) and its leg.
    """
    ori = np.asarray(orientation, dtype=float)
    flat = ori.reshape(-1, 3)
    ik = inverse_kinematics(design, orientation_matrix(flat[:, 0], flat[:, 1], flat[:, 2]))
    if not np.all(ik.reachable):
        k = int(np.argmin(ik.reachable))
        leg = int(np.argmax(ik.excess[k] > 0.0))
        raise UnreachableError(np.degrees(flat[k]), leg + 1, float(ik.excess[k, leg]))
    return ik.theta_in.reshape(ori.shape)


def jacobians(v: Array, w: Array) -> tuple[Array, Array]:
    """A = [v_i x w_i]^T and b_i = (u_i x v_i) . w_i (Eq. 7). v, w: (n, 3, 3) -> A (n, 3, 3), b (n, 3)."""
    A = np.cross(v, w)
    b = np.einsum("nli,nli->nl", np.cross(U_AXES, v), w)
    return A, b


def kinematic_jacobian(v: Array, w: Array) -> Array:
    """J = B^-1 A (Eq. 8), theta_dot = J omega. (n, 3, 3); rows a_i / b_i (inf at a serial singularity)."""
    A, b = jacobians(v, w)
    with np.errstate(divide="ignore", invalid="ignore"):
        return A / b[..., None]


def inverse_condition(J: Array) -> Array:
    """2-norm inverse condition number 1/kappa(J) = s_min / s_max, in [0, 1]. (n, 3, 3) -> (n,).

    Non-finite Jacobians (a serial singularity, b_i = 0) give 0.
    """
    J = np.asarray(J, dtype=float)
    finite = np.all(np.isfinite(J), axis=(-2, -1))
    Jf = np.where(finite[..., None, None], J, 0.0)
    lam = np.linalg.eigvalsh(np.einsum("...ji,...jk->...ik", Jf, Jf))
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.sqrt(np.clip(lam[..., 0], 0.0, None) / lam[..., 2])
    return np.where(finite & (lam[..., 2] > 0), ratio, 0.0)


def leg_joint_rates(v: Array, w: Array, omega: Array) -> Array:
    """Joint rates [theta_dot_i, psi_dot_i, xi_dot_i] of each leg for a platform angular velocity.

    Solves omega = theta_dot u + psi_dot v + xi_dot w (Eq. 13) per leg; psi_dot equals Eq. 14.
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


def closure_bias(A: Array, v: Array, w: Array, omega: Array, rates: Array) -> Array:
    """c of the differentiated velocity equation A omega_dot = B theta_ddot + c (Eq. 6 differentiated).

    Dotting the differentiated Eq. 13 with a_i = v_i x w_i (a_i . v_i = a_i . w_i = 0, a_i . u_i = b_i):
    c_i = psi_dot_i theta_dot_i a_i.(u x v_i) + xi_dot_i a_i.(omega x w_i).
    A, v, w: (n, 3, 3); omega: (n, 3); rates: (n, 3 legs, 3 joints) [theta_dot, psi_dot, xi_dot] -> (n, 3).
    """
    u = np.broadcast_to(U_AXES, v.shape)
    return rates[..., 1] * rates[..., 0] * np.einsum("nli,nli->nl", A, np.cross(u, v)) + rates[..., 2] * np.einsum(
        "nli,nli->nl", A, np.cross(omega[:, None, :], w)
    )


def platform_acceleration(v: Array, w: Array, omega: Array, theta_dot: Array, theta_ddot: Array) -> Array:
    """Platform angular acceleration for prescribed input accelerations: A omega_dot = B theta_ddot + c
    (:func:`closure_bias`). v, w: (n, 3, 3); omega, theta_dot, theta_ddot: (n, 3) -> (n, 3) [rad/s^2].
    """
    A, b = jacobians(v, w)
    rates = leg_joint_rates(v, w, omega)
    return np.linalg.solve(A, (b * theta_ddot + closure_bias(A, v, w, omega, rates))[..., None])[..., 0]


def workspace_grid(n_phi: int = 12, n_tilt: int = 10, n_sigma: int = 12, tilt_max: float = np.pi / 4) -> Array:
    """The workspace grid of Eq. 22: n_phi azimuths x n_tilt tilts x n_sigma torsions. -> (n, 3) [rad].

    Azimuth and torsion are spread uniformly over (-pi, pi] (endpoint pi included, -pi excluded);
    tilts from 0 to ``tilt_max`` inclusive.
    """
    phis = np.pi - 2.0 * np.pi * np.arange(n_phi) / n_phi
    sigmas = np.pi - 2.0 * np.pi * np.arange(n_sigma) / n_sigma
    tilts = np.linspace(0.0, tilt_max, n_tilt) if n_tilt > 1 else np.array([tilt_max])
    P, T, S = np.meshgrid(phis, tilts, sigmas, indexing="ij")
    return np.stack([P.ravel(), T.ravel(), S.ravel()], axis=-1)


def guide_azimuths(theta_in: Array) -> Array:
    """Azimuth of sliding unit i on the guide: pi/2 + eta_i - theta_i (the azimuth of v_i). (n, 3) [rad]."""
    return np.pi / 2.0 + ETA - np.asarray(theta_in)


def min_unit_gap(theta_in: Array) -> Array:
    """Smallest angular gap [rad] between neighbouring sliding units on the guide. (n, 3) -> (n,).

    The three azimuths split the circle into three arcs; the gap is the shortest arc.
    """
    az = np.sort(np.mod(guide_azimuths(theta_in), 2.0 * np.pi), axis=-1)
    gaps = np.diff(np.concatenate([az, az[:, :1] + 2.0 * np.pi], axis=-1), axis=-1)
    return gaps.min(axis=-1)


# ---------------------------------------------------------------------------------------------
# Forward kinematics (input angles -> platform orientation)
# ---------------------------------------------------------------------------------------------


def _closure_residual(design: Design, v: Array, Q: Array) -> Array:
    """F_i = v_i . (Q w_i*) - cos a2 for one configuration: v (3, 3), Q (3, 3) -> (3,)."""
    return np.einsum("li,ij,lj->l", v, Q, w_star(design.beta)) - np.cos(design.alpha2)


def _rotation_exp(delta: Array) -> Array:
    """Rotation matrix of the rotation vector delta (3,) (Rodrigues)."""
    angle = float(np.linalg.norm(delta))
    K = np.array([[0.0, -delta[2], delta[1]], [delta[2], 0.0, -delta[0]], [-delta[1], delta[0], 0.0]])
    if angle < 1e-12:
        return np.eye(3) + K
    return np.eye(3) + np.sin(angle) / angle * K + (1.0 - np.cos(angle)) / angle**2 * (K @ K)


def _newton_closure(design: Design, v: Array, Q: Array, tol: float = 1e-13, max_iter: int = 30) -> tuple[Array, bool]:
    """Newton's method on the closure F(Q) = 0 with Q <- exp(delta) Q, dF/d delta = -A (Eq. 7a)."""
    ws = w_star(design.beta)
    for _ in range(max_iter):
        F = _closure_residual(design, v, Q)
        if np.max(np.abs(F)) < tol:
            return Q, True
        w = ws @ Q.T
        A = np.cross(v, w)
        try:
            delta = np.linalg.solve(A, F)
        except np.linalg.LinAlgError:
            return Q, False
        step = np.linalg.norm(delta)
        if step > 0.5:
            delta *= 0.5 / step
        Q = _rotation_exp(delta) @ Q
    F = _closure_residual(design, v, Q)
    return Q, bool(np.max(np.abs(F)) < 1e-10)


def _frame_from_pair(a: Array, b: Array) -> Array:
    """Orthonormal frame [a, n, a x n] with n the part of b normal to a. a, b: (..., 3) -> (..., 3, 3)."""
    n = b - np.sum(a * b, axis=-1, keepdims=True) * a
    n = n / np.linalg.norm(n, axis=-1, keepdims=True)
    return np.stack([a, n, np.cross(a, n)], axis=-1)


def forward_kinematics(design: Design, theta_in: ArrayLike, n_scan: int = 1440) -> Array:
    """All assembly solutions (platform orientations) of one configuration of the input angles.

    The top axis w_1 is swept around the cone of half-angle alpha2 about v_1 (parameter t). For each t,
    w_2 follows in closed form as an intersection of the cones (v_2, alpha2) and (w_1, angle(w_1*, w_2*))
    (two branches), which fixes Q; the roots of F_3(t) = v_3 . Q w_3* - cos a2 are bracketed on a scan and
    polished with Newton's method on the full closure. Up to 8 solutions (the classical bound).

    Args:
        theta_in: (3,) input angles [rad].
        n_scan: samples of t over the full turn.

    Returns:
        (k, 3, 3) orientations, k >= 0 (empty when the configuration cannot be assembled), sorted by
        their residual-free distance from the identity (deterministic order).
    """
    v = v_axes(design, np.asarray(theta_in, dtype=float).reshape(1, 3))[0]
    ws = w_star(design.beta)
    c2, s2 = np.cos(design.alpha2), np.sin(design.alpha2)
    c12 = float(ws[0] @ ws[1])
    # basis normal to v_1
    e1 = np.cross(v[0], [0.0, 0.0, 1.0])
    if np.linalg.norm(e1) < 1e-9:
        e1 = np.cross(v[0], [1.0, 0.0, 0.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(v[0], e1)
    frame_star = _frame_from_pair(ws[0], ws[1])  # (3, 3)

    def residuals(t: Array) -> tuple[Array, Array]:
        w1 = c2 * v[0] + s2 * (np.cos(t)[:, None] * e1 + np.sin(t)[:, None] * e2)
        g = w1 @ v[1]
        den = 1.0 - g * g
        x = (c2 - g * c12) / den
        y = (c12 - g * c2) / den
        z2 = (1.0 - (x * x + y * y + 2.0 * x * y * g)) / den
        ok = (z2 >= 0.0) & (den > 1e-12)
        z = np.sqrt(np.where(ok, z2, 0.0))
        n12 = np.cross(v[1], w1)
        out_F = np.full((2, t.size), np.nan)
        out_Q = np.zeros((2, t.size, 3, 3))
        for k, sgn in enumerate((1.0, -1.0)):
            w2 = x[:, None] * v[1] + y[:, None] * w1 + (sgn * z)[:, None] * n12
            frame = _frame_from_pair(w1, w2)
            Q = frame @ frame_star.T
            F3 = np.einsum("i,nij,j->n", v[2], Q, ws[2]) - c2
            out_F[k] = np.where(ok, F3, np.nan)
            out_Q[k] = Q
        return out_F, out_Q

    t = np.linspace(0.0, 2.0 * np.pi, n_scan, endpoint=False)
    F, Qs = residuals(t)
    candidates = []
    for k in range(2):
        f0, f1 = F[k], np.roll(F[k], -1)
        idx = np.nonzero(np.isfinite(f0) & np.isfinite(f1) & (np.sign(f0) != np.sign(f1)))[0]
        # near-tangent roots: local minima of |F| close to zero
        absf = np.abs(np.nan_to_num(F[k], nan=np.inf))
        near = np.nonzero((absf < 1e-3) & (absf <= np.roll(absf, 1)) & (absf <= np.roll(absf, -1)))[0]
        for i in np.concatenate([idx, near]):
            candidates.append(Qs[k, i])
    sols: list[Array] = []
    for Q0 in candidates:
        Q, ok = _newton_closure(design, v, Q0)
        if not ok:
            continue
        if all(np.linalg.norm(Q - S) > 1e-6 for S in sols):
            sols.append(Q)
    if not sols:
        return np.zeros((0, 3, 3))
    out = np.array(sols)
    order = np.argsort([np.arccos(np.clip((np.trace(S) - 1.0) / 2.0, -1.0, 1.0)) for S in out], kind="stable")
    return out[order]


def _normalized_det_a(v: Array, w: Array) -> Array:
    """det A with the rows a_i = v_i x w_i normalized: in [-1, 1], 0 at a parallel singularity. (n,)."""
    A = np.cross(v, w)
    A = A / np.linalg.norm(A, axis=-1, keepdims=True)
    return np.linalg.det(A)


def track_forward(
    design: Design,
    theta_path: ArrayLike,
    Q0: ArrayLike,
    t: ArrayLike | None = None,
    singular_tol: float = 1e-3,
) -> Array:
    """Forward kinematics along a path of input angles, staying on the assembly branch of ``Q0``.

    Each sample is solved by Newton's method on the closure from the previous orientation, with a
    first-order predictor omega = A^-1 B theta_dot (Eq. 6). The branch is a connected component of
    the non-singular set {det A != 0}: a sign change or a vanishing normalized det A (below
    ``singular_tol``) is a parallel singularity and stops the tracking. Serial singularities (b_i = 0)
    do not stop it: the platform motion stays smooth while leg i changes working mode
    (see :func:`serial_events`).

    Args:
        theta_path: (n, 3) input angles [rad]; consecutive samples should be close (steps of
            a few degrees at most).
        Q0: (3, 3) orientation at the first sample (it is polished onto the closure first).
        t: (n,) sample times [s] for the messages; default the sample index.

    Returns:
        (n, 3, 3) orientations.

    Raises:
        AssemblyError: Q0 is not near an assembly of theta_path[0].
        SingularityError: a parallel singularity is met (the message gives the time and det A).
    """
    from .errors import AssemblyError, SingularityError

    path = np.asarray(theta_path, dtype=float).reshape(-1, 3)
    times = np.arange(len(path), dtype=float) if t is None else np.asarray(t, dtype=float)
    V = v_axes(design, path)
    ws = w_star(design.beta)
    Q, ok = _newton_closure(design, V[0], np.asarray(Q0, dtype=float))
    if not ok:
        raise AssemblyError("the initial orientation is not an assembly of the initial input angles")
    out = np.empty((len(path), 3, 3))
    out[0] = Q
    det_prev = _normalized_det_a(V[:1], (ws @ Q.T)[None])[0]
    if abs(det_prev) < singular_tol:
        raise SingularityError(float(times[0]), "parallel", f"normalized det A = {det_prev:.2e} at the start")
    for k in range(1, len(path)):
        w = ws @ Q.T
        A = np.cross(V[k - 1], w)
        b = np.einsum("li,li->l", np.cross(U_AXES, V[k - 1]), w)
        dtheta = path[k] - path[k - 1]
        try:
            omega_dt = np.linalg.solve(A, b * dtheta)  # Eq. 6 predictor
        except np.linalg.LinAlgError:
            raise SingularityError(float(times[k]), "parallel", "A is singular") from None
        Qp = _rotation_exp(omega_dt) @ Q
        Qn, ok = _newton_closure(design, V[k], Qp)
        det_k = _normalized_det_a(V[k : k + 1], (ws @ Qn.T)[None])[0] if ok else 0.0
        jump = np.arccos(np.clip((np.trace(Qn.T @ Qp) - 1.0) / 2.0, -1.0, 1.0)) if ok else np.inf
        if not ok or np.sign(det_k) != np.sign(det_prev) or abs(det_k) < singular_tol or jump > 0.05:
            raise SingularityError(
                float(times[k]),
                "parallel",
                f"the platform reaches det A = 0 between t = {times[k - 1]:.4f} and {times[k]:.4f} "
                f"(normalized det A {det_prev:.2e} -> {det_k:.2e}); the motion cannot continue on its branch",
            )
        out[k] = Q = Qn
        det_prev = det_k
    return out


def serial_events(design: Design, theta_path: ArrayLike, Q: ArrayLike, t: ArrayLike | None = None) -> list[dict]:
    """Serial singularities (b_i = 0, a leg changes working mode) along a tracked motion.

    Returns a list of ``{"time": t*, "leg": i (1-based), "from_mode": s, "to_mode": -s}`` with t* linearly
    interpolated between the samples around the sign change of b_i.
    """
    path = np.asarray(theta_path, dtype=float).reshape(-1, 3)
    times = np.arange(len(path), dtype=float) if t is None else np.asarray(t, dtype=float)
    V = v_axes(design, path)
    W = w_axes(design, np.asarray(Q))
    _, b = jacobians(V, W)
    events = []
    for leg in range(3):
        s = np.sign(b[:, leg])
        for k in np.nonzero(s[1:] * s[:-1] < 0)[0]:
            b0, b1 = b[k, leg], b[k + 1, leg]
            tk = times[k] + (times[k + 1] - times[k]) * b0 / (b0 - b1)
            events.append({"time": float(tk), "leg": leg + 1, "from_mode": int(s[k]), "to_mode": int(s[k + 1])})
    return sorted(events, key=lambda e: e["time"])


def assembles_somewhere(design: Design, n_phi: int = 12, n_tilt: int = 19, n_sigma: int = 12) -> bool:
    """Whether the design closes its three legs at some orientation of a grid over every tilt in [0, 180] deg.

    A design for which this is False cannot be assembled at all (no platform orientation closes every leg).
    """
    g = workspace_grid(n_phi, n_tilt, n_sigma, tilt_max=np.pi)
    return bool(np.any(inverse_kinematics(design, orientation_matrix(*g.T)).reachable))
