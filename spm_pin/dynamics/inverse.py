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
from ..kinematics import vec
from ..kinematics.ik import u_axes, v_axes, w_axes
from ..kinematics.legs import passive_angles_from_products, platform_x
from ..model.closed_loop import SpmModel
from ..peaks import first_peak
from .trajectory import Trajectory, eq30_trajectory

__all__ = [
    "GRAVITY",
    "TorqueResult",
    "tree_torques",
    "inverse_dynamics",
    "closed_loop_torques",
    "cached_model",
    "trajectory_torques",
    "multiplier_solve",
]

Array = NDArray[np.float64]


#: legs k + 1 and k + 2 of leg k (0-based): column k of A^-1 det A is a_(k+1) x a_(k+2)
_NEXT, _AFTER_NEXT = np.array([1, 2, 0]), np.array([2, 0, 1])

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

    By :func:`closed_loop_torques` with the trajectory's input rates.

    Args:
        spm: the model (its design must be the trajectory's).
        traj: the motion.
        external_moment: (3,) or (n, 3) moment on the platform [N m], base frame.
        num_threads: of ``rneaInParallel`` (default: 1 below 500 samples, else up to 4 cores).

    Returns non-finite torques at a parallel singularity on the trajectory (:func:`trajectory_torques`
    raises there).
    """
    u = u_axes(spm.design)
    U: vec.Vec = (u[:, 0], u[:, 1], u[:, 2])
    V, W = vec.split(v_axes(spm.design, traj.theta_in)), vec.split(w_axes(spm.design, traj.Q))
    omega, omega_dot = vec.split(traj.omega[:, None, :]), vec.split(traj.omega_dot[:, None, :])
    tau_dyn, tau_ext = closed_loop_torques(
        spm, traj.theta_in, U, V, W, omega, omega_dot, platform_x(traj.Q), external_moment,
        (traj.theta_dot, traj.theta_ddot), num_threads,
    )  # fmt: skip
    return _torque_result(traj.t, tau_dyn, tau_ext)


def closed_loop_torques(
    spm: SpmModel,
    theta_in: Array,
    U: vec.Vec,
    V: vec.Vec,
    W: vec.Vec,
    omega: vec.Vec,
    omega_dot: vec.Vec,
    p: vec.Vec,
    external_moment: ArrayLike,
    input_rates: tuple[Array, Array] | None = None,
    num_threads: int | None = None,
) -> tuple[Array, Array]:
    """Eq. 18 for n mechanism states, written out in components: (tau_dynamic, tau_external), (n, 3) [N m].

    The joint rates and accelerations (Eqs. 13, 14), the joint angles
    (:func:`spm_pin.kinematics.legs.passive_angles_from_products`), one ``rneaInParallel`` on the cut tree
    (:func:`tree_torques`) and tau_a = G^T tau_tree - J^-T m without
    forming G: column k of G holds the joint rates for theta_dot = e_k, omega_k = J^-1 e_k, so with
    f_l = tau_psi_l P_l + tau_xi_l X_l and F = sum_l f_l, (G^T tau)_k = tau_theta_k + omega_k . F - u_k . f_k,
    and J^-1 = A^-1 B with column k of A^-1 equal to a_(k+1) x a_(k+2) / det A.

    Args:
        spm: the model of the design.
        theta_in: (n, 3) input angles [rad].
        U: the actuated axes, components (3 legs,); V, W: the axes v_i, w_i, components (n, 3).
        omega, omega_dot: the platform's angular velocity [rad/s] and acceleration [rad/s^2], components
            (n, 1).
        p: :func:`spm_pin.kinematics.legs.platform_x` of the orientations.
        external_moment: (3,), (n, 3) or a scalar (every component) moment on the platform [N m], base
            frame.
        input_rates: (theta_dot, theta_ddot), (n, 3) each; None: from omega and omega_dot by the closure
            (Eqs. 6, 8), infinite at a serial singularity.
        num_threads: of ``rneaInParallel`` (:func:`tree_torques`).

    Returns non-finite torques at a parallel singularity (det A = 0), where J^-1 does not exist.
    """
    om, omd = omega, omega_dot
    # a coaxial SPM's u_i = -e_z: its products written out (u x v = (v_y, -v_x, 0)), the same numbers as the
    # general expressions, whose other terms are exact zeros
    coax = spm.design.is_coaxial
    with np.errstate(divide="ignore", invalid="ignore"):
        A = vec.cross(V, W)  # a_i = v_i x w_i (Eq. 7a)
        if coax:
            nvx = -V[0]
            b = V[1] * W[0] + nvx * W[1]  # b_i = (u_i x v_i) . w_i (Eq. 7b)
        else:
            uxv = vec.cross(U, V)
            b = vec.dot(uxv, W)
        a2 = vec.dot(A, A)
        # psi_dot = ((r x w) . a) / |a|^2 = r . P and xi_dot = ((v x r) . a) / |a|^2 = r . X (Eq. 13)
        wxa = vec.cross(W, A)
        P = vec.scale(1.0 / a2, wxa)
        X = vec.scale(1.0 / a2, vec.cross(A, V))
        th_d = vec.dot(A, om) / b if input_rates is None else input_rates[0]  # theta_dot = J omega (Eq. 8)
        r = (om[0], om[1], om[2] + th_d) if coax else vec.sub(om, vec.scale(th_d, U))  # omega - theta_dot u
        psi_d, xi_d = vec.dot(r, P), vec.dot(r, X)
        oxw = vec.cross(om, W)
        if input_rates is None:
            a_uxv = A[0] * V[1] + A[1] * nvx if coax else vec.dot(A, uxv)
            c = psi_d * th_d * a_uxv + xi_d * vec.dot(A, oxw)  # closure bias (Eq. 6 differentiated)
            th_dd = (vec.dot(A, omd) - c) / b
        else:
            th_dd = input_rates[1]
        s = psi_d * th_d
        if coax:  # omega_dot - (psi_dot theta_dot (u x v) + xi_dot (omega x w)) - theta_ddot u
            r2 = (
                omd[0] - (s * V[1] + xi_d * oxw[0]),
                omd[1] - (s * nvx + xi_d * oxw[1]),
                omd[2] - xi_d * oxw[2] + th_dd,
            )
        else:
            r2 = vec.sub(vec.sub(omd, vec.add(vec.scale(s, uxv), vec.scale(xi_d, oxw))), vec.scale(th_dd, U))
        psi_dd, xi_dd = vec.dot(r2, P), vec.dot(r2, X)  # Eq. 14
        psi, xi = passive_angles_from_products(  # the joint angles, from the products above
            spm.design, b, vec.dot(V, W), -W[2] if coax else vec.dot(U, W), vec.dot(p, wxa), vec.dot(A, p)
        )
        n = theta_in.shape[0]
        q = _tree_vector(spm.idx_q, spm.model.nq, spm.leg_major, (theta_in, psi, xi))
        vq = _tree_vector(spm.idx_v, spm.model.nv, spm.leg_major, (th_d, psi_d, xi_d))
        aq = _tree_vector(spm.idx_v, spm.model.nv, spm.leg_major, (th_dd, psi_dd, xi_dd))
        tau = tree_torques(spm, q, vq, aq, num_threads)  # the cut tree, with gravity
        if spm.leg_major:
            tl = tau.reshape(n, 3, 3)
            t_th, t_psi, t_xi = tl[..., 0], tl[..., 1], tl[..., 2]  # (n, 3 legs)
        else:
            iv = spm.idx_v
            t_th, t_psi, t_xi = tau[:, iv[:, 0]], tau[:, iv[:, 1]], tau[:, iv[:, 2]]
        # tau_a = G^T tau_tree - J^-T m (Eq. 18), G never formed (docstring)
        f = vec.add(vec.scale(t_psi, P), vec.scale(t_xi, X))
        F = tuple(x[:, 0:1] + x[:, 1:2] + x[:, 2:3] for x in f)  # sum over the legs, (n, 1) per component
        col = vec.cross(tuple(x[:, _NEXT] for x in A), tuple(x[:, _AFTER_NEXT] for x in A))  # type: ignore[arg-type]
        det = vec.dot(A, col)[:, :1]
        omk = vec.scale(b / det, col)
        tau_dyn = t_th + vec.dot(omk, F) - (-f[2] if coax else vec.dot(U, f))  # type: ignore[arg-type]
        m = np.asarray(external_moment, dtype=float)
        if m.shape == (3,):
            mx, my, mz = m[0], m[1], m[2]
        else:  # a scalar or (n, 3): (n, 1) per component
            mb = np.broadcast_to(m, (n, 3))
            mx, my, mz = mb[:, 0:1], mb[:, 1:2], mb[:, 2:3]
        tau_ext = -(omk[0] * mx + omk[1] * my + omk[2] * mz)  # -J^-T m
    return tau_dyn, tau_ext


def _tree_vector(idx: NDArray[np.int_], size: int, leg_major: bool, per_kind: tuple[Array, Array, Array]) -> Array:
    """The tree's (n, size) configurations, velocities or accelerations of the per-leg values of the
    (theta, psi, xi) joints, (n, 3 legs) each, at the indices ``idx`` (3 legs, 3 kinds); a reshape when the
    tree is leg-major (``idx`` = 0..8 in order)."""
    per = np.stack(per_kind, axis=-1)  # (n, 3 legs, 3 kinds)
    if leg_major:
        return per.reshape(per.shape[0], 9)
    out = np.zeros((per.shape[0], size))
    out[:, idx] = per
    return out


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
