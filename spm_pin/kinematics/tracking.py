"""Branch tracking: forward kinematics along a path of input angles, stopping at a parallel singularity
and reporting the serial ones.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..design import Design
from ..errors import AssemblyError, SingularityError
from .forward import newton_closure
from .ik import u_axes, v_axes, w_axes, w_star
from .jacobians import jacobians, normalized_det_a
from .orientation import rotation_exp

__all__ = ["track_forward", "serial_events"]

Array = NDArray[Any]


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
    path = np.asarray(theta_path, dtype=float).reshape(-1, 3)
    times = np.arange(len(path), dtype=float) if t is None else np.asarray(t, dtype=float)
    V = v_axes(design, path)
    U = u_axes(design)
    ws = w_star(design.beta)
    Q, ok = newton_closure(design, V[0], np.asarray(Q0, dtype=float))
    if not ok:
        raise AssemblyError("the initial orientation is not an assembly of the initial input angles")
    out = np.empty((len(path), 3, 3))
    out[0] = Q
    det_prev = normalized_det_a(V[:1], (ws @ Q.T)[None])[0]
    if abs(det_prev) < singular_tol:
        raise SingularityError(float(times[0]), "parallel", f"normalized det A = {det_prev:.2e} at the start")
    for k in range(1, len(path)):
        w = ws @ Q.T
        A = np.cross(V[k - 1], w)
        b = np.einsum("li,li->l", np.cross(U, V[k - 1]), w)
        dtheta = path[k] - path[k - 1]
        try:
            omega_dt = np.linalg.solve(A, b * dtheta)  # Eq. 6 predictor
        except np.linalg.LinAlgError:
            raise SingularityError(float(times[k]), "parallel", "A is singular") from None
        Qp = rotation_exp(omega_dt) @ Q
        Qn, ok = newton_closure(design, V[k], Qp)
        det_k = normalized_det_a(V[k : k + 1], (ws @ Qn.T)[None])[0] if ok else 0.0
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
    _, b = jacobians(V, W, u_axes(design))
    events = []
    for leg in range(3):
        s = np.sign(b[:, leg])
        for k in np.nonzero(s[1:] * s[:-1] < 0)[0]:
            b0, b1 = b[k, leg], b[k + 1, leg]
            tk = times[k] + (times[k + 1] - times[k]) * b0 / (b0 - b1)
            events.append({"time": float(tk), "leg": leg + 1, "from_mode": int(s[k]), "to_mode": int(s[k + 1])})
    return sorted(events, key=lambda e: e["time"])
