"""Forward kinematics: every assembly of the platform for given input angles, and Newton's method on the
loop closure.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..design import Design
from .ik import v_axes, w_star
from .orientation import rotation_exp

__all__ = ["newton_closure", "forward_kinematics"]

Array = NDArray[Any]


def _closure_residual(design: Design, v: Array, Q: Array) -> Array:
    """F_i = v_i . (Q w_i*) - cos a2 for one configuration: v (3, 3), Q (3, 3) -> (3,)."""
    return np.einsum("li,ij,lj->l", v, Q, w_star(design.beta)) - np.cos(design.alpha2)


def newton_closure(design: Design, v: Array, Q: Array, tol: float = 1e-13, max_iter: int = 30) -> tuple[Array, bool]:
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
        Q = rotation_exp(delta) @ Q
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
        Q, ok = newton_closure(design, v, Q0)
        if not ok:
            continue
        if all(np.linalg.norm(Q - S) > 1e-6 for S in sols):
            sols.append(Q)
    if not sols:
        return np.zeros((0, 3, 3))
    out = np.array(sols)
    order = np.argsort([np.arccos(np.clip((np.trace(S) - 1.0) / 2.0, -1.0, 1.0)) for S in out], kind="stable")
    return out[order]
