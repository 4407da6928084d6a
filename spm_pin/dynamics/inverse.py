"""Closed-loop inverse dynamics (paper Eq. 18): tau_a = G^T tau_tree - J^-T m, with Pinocchio's RNEA on the
cut tree and the admissible-velocity map G.

Torques [N m], shapes (n, 3); gravity 9.81 m/s^2 along -z.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from ..design import Design
from ..errors import UnreachableError
from ..kinematics.ik import u_axes, v_axes, w_axes
from ..kinematics.rates import admissible_velocity_map, leg_accelerations_given_inputs, leg_rates_given_inputs
from ..model.closed_loop import SpmModel
from ..peaks import first_peak
from .trajectory import Trajectory, eq30_trajectory

__all__ = [
    "GRAVITY",
    "TorqueResult",
    "tree_torques",
    "inverse_dynamics",
    "cached_model",
    "trajectory_torques",
    "multiplier_solve",
]

Array = NDArray[np.float64]


#: gravity [m/s^2], along -z (docs/conventions.md, 'Base frame and gravity'); Pinocchio's default
#: model.gravity
GRAVITY = 9.81


@dataclass(frozen=True)
class TorqueResult:
    """Actuator torques along a trajectory (Eq. 18).

    Attributes:
        t: (n,) time [s].
        tau_dynamic: (n, 3) inertia + gravity part, without the external moment [N m].
        tau_external: (n, 3) -J^-T m, the static part of the external moment [N m].
        tau: (n, 3) tau_a = tau_dynamic + tau_external (Eq. 18) [N m].
        tau_a_max: max over samples and legs of |tau_dynamic| + |tau_external| (g7, Eq. 29) [N m].
        argmax: (sample, leg) of ``tau_a_max``, 0-based: the first within 1e-9 of it
            (:func:`spm_pin.peaks.first_peak`).
    """

    t: Array
    tau_dynamic: Array
    tau_external: Array
    tau: Array
    tau_a_max: float
    argmax: tuple[int, int]


def _threads() -> int:
    return max(1, min(4, os.cpu_count() or 1))


def tree_torques(spm: SpmModel, q: Array, v: Array, a: Array, num_threads: int | None = None) -> Array:
    """RNEA of the cut tree for n samples (with gravity): (n, nv) each -> (n, nv) [N m].

    Uses ``pin.rneaInParallel(num_threads, ModelPool, Q, V, A, TAU)`` (columns = samples).
    """
    n = q.shape[0]
    # one thread below 500 samples: 200 samples take ~0.2 ms, thread hand-off costs more under load
    threads = (_threads() if n >= 500 else 1) if num_threads is None else int(num_threads)
    if n < 8:
        out = np.empty_like(v)
        for k in range(n):
            out[k] = pin.rnea(spm.model, spm.data, q[k], v[k], a[k])
        return out
    pool = spm.pool(threads)
    tau = np.zeros((spm.model.nv, n), order="F")
    pin.rneaInParallel(threads, pool, np.asfortranarray(q.T), np.asfortranarray(v.T), np.asfortranarray(a.T), tau)
    return tau.T


def inverse_dynamics(
    spm: SpmModel,
    traj: Trajectory,
    external_moment: ArrayLike = (0.0, 0.0, 0.0),
    num_threads: int | None = None,
) -> TorqueResult:
    """Closed-loop inverse dynamics along a trajectory: tau_a = G^T tau_tree - J^-T m (Eq. 18).

    Args:
        spm: the model (its design must be the trajectory's).
        traj: the motion.
        external_moment: (3,) or (n, 3) moment on the platform [N m], base frame.
    """
    Q, th = traj.Q, traj.theta_in
    v_ax, w_ax = v_axes(spm.design, th), w_axes(spm.design, Q)
    u = u_axes(spm.design)
    rates = leg_rates_given_inputs(v_ax, w_ax, traj.omega, traj.theta_dot, u)

    acc = leg_accelerations_given_inputs(v_ax, w_ax, traj.omega, traj.omega_dot, rates, traj.theta_ddot, u)
    n, nv = len(traj), spm.model.nv
    q = spm.configuration(Q, th)
    vq = np.zeros((n, nv))
    aq = np.zeros((n, nv))
    vq[:, spm.idx_v] = rates
    aq[:, spm.idx_v] = acc
    tau_tree = tree_torques(spm, q, vq, aq, num_threads)
    G_legs, Jinv = admissible_velocity_map(v_ax, w_ax, u)  # (n, leg, joint, k), A^-1 B
    tau_dyn = np.einsum("nljk,nlj->nk", G_legs, tau_tree[:, spm.idx_v])  # tau = G^T tau_tree
    m = np.broadcast_to(np.asarray(external_moment, dtype=float), (n, 3))
    tau_ext = -np.einsum("nik,ni->nk", Jinv, m)  # -J^-T m (Eq. 18), J^-1 = A^-1 B
    return _torque_result(traj.t, tau_dyn, tau_ext)


def _torque_result(t: Array, tau_dyn: Array, tau_ext: Array) -> TorqueResult:
    tau = tau_dyn + tau_ext  # Eq. 18
    bound = np.abs(tau_dyn) + np.abs(tau_ext)  # g7: |tau| + |J^-T m| (Sec. 4.3.4)
    k, leg = np.unravel_index(first_peak(bound), bound.shape)  # the first sample of a tie (time symmetry)
    return TorqueResult(t, tau_dyn, tau_ext, tau, float(bound[k, leg]), (int(k), int(leg)))


_CACHE: dict[str, SpmModel] = {}


def cached_model(design: Design) -> SpmModel:
    """The module's cached :class:`SpmModel`, updated in place for ``design`` when it differs.

    Not thread-safe: use one process (or one thread) per model, as the optimizer's workers do.
    """
    spm = _CACHE.get("model")
    if spm is None or spm.design.architecture != design.architecture:  # link names differ
        spm = _CACHE["model"] = SpmModel.build(design)
    elif spm.design != design:
        spm.update(design)
    return spm


def trajectory_torques(
    design: Design,
    which: int,
    n_samples: int = 200,
    external_moment: Sequence[float] = (5.0, 5.0, 5.0),
    num_threads: int | None = None,
) -> TorqueResult:
    """Actuator torques along Eq. 30 trajectory ``which`` with an external moment (base frame) [N m].

    For the optimizer's g7 (``tau_a_max``); reuses the module's cached model structure. ``num_threads``
    of ``rneaInParallel`` (default all cores); use 1 inside worker processes, where all cores are busy
    (``rneaInParallel`` then costs about 20 times more than one thread for 200 samples).

    Raises:
        UnreachableError: the trajectory leaves the reachable set (no NaN is ever returned).
    """
    traj = eq30_trajectory(design, which, n_samples)
    res = inverse_dynamics(cached_model(design), traj, external_moment, num_threads=num_threads)
    if not (np.all(np.isfinite(res.tau))):
        k = int(np.argmax(~np.all(np.isfinite(res.tau), axis=1)))
        raise UnreachableError(np.degrees(traj.orientation[k]), 1, 0.0)
    return res


def multiplier_solve(spm: SpmModel, q: ArrayLike, tau_tree: ArrayLike) -> tuple[Array, Array, float]:
    """Actuator torques and closure multipliers from tau_tree = S^T tau_act + J_c^T lambda.

    The passive rows give J_c[:, passive]^T lambda = tau_tree[passive], solved in the least-squares sense
    (lambda is not unique: J_c has 12 rows of rank 6); the actuated rows then give
    tau_act = tau_tree[actuated] - J_c[:, actuated]^T lambda, which is unique.

    Returns:
        tau_act (3,) [N m], lambda (12,) (minimum norm), residual of the passive rows [N m] (a numerical
        check only: the 6 passive columns of J_c have rank 6, so the passive rows are always solvable).
    """
    Jc = spm.constraint_jacobian(q)
    tau_tree = np.asarray(tau_tree, dtype=float)
    p, act = spm.passive_v, spm.actuated_v
    lam, *_ = np.linalg.lstsq(Jc[:, p].T, tau_tree[p], rcond=None)
    resid = float(np.max(np.abs(Jc[:, p].T @ lam - tau_tree[p])))
    return tau_tree[act] - Jc[:, act].T @ lam, lam, resid
