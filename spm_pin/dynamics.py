"""Closed-loop dynamics of the SPM with Pinocchio: trajectories (Eq. 30), inverse dynamics (Eq. 18),
multiplier solve, torque-driven forward simulation, and the Table 1 validation motion.

Inverse dynamics: tau_act = G^T tau_tree(q, v, a), with tau_tree from Pinocchio's RNEA on the cut tree
(gravity 9.81 m/s^2 along -z) and G (9 x 3) the admissible-velocity map of :mod:`spm_pin.model`; exact,
because the closure forces do no work on admissible motions. An external moment m (base frame) on the
platform adds tau_ext = -J^-T m (Eq. 18), J = B^-1 A (Eq. 8), so tau_a = tau - J^-T m.

Shapes: n samples; per-sample vectors (n, 3); orientations (n, 3, 3); angles in radians, torques in N m.
"""

from __future__ import annotations

import logging
import math
import os
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from .config import check_keys, get_float, get_str, get_vector
from .design import Design
from .errors import ConfigError, SingularityError, UnreachableError
from .kinematics import (
    closure_bias,
    inverse_kinematics,
    jacobians,
    orientation_angles,
    orientation_matrix,
    rate_map,
    rate_map_dot,
    serial_events,
    solve_ik,
    track_forward,
    v_axes,
    w_axes,
)
from .model import SpmModel, admissible_velocity_map, leg_accelerations_given_inputs, leg_rates_given_inputs

__all__ = [
    "GRAVITY",
    "Trajectory",
    "eq30_orientation",
    "eq30_trajectory",
    "input_driven_trajectory",
    "TorqueResult",
    "inverse_dynamics",
    "tree_torques",
    "trajectory_torques",
    "cached_model",
    "multiplier_solve",
    "ForwardResult",
    "simulate_forward",
    "external_generalized_force",
    "SimulationSettings",
    "ValidationResult",
    "validation_motion",
    "ReplayResult",
    "replay_forward",
]

log = logging.getLogger(__name__)

Array = NDArray[np.float64]

#: gravity [m/s^2], along -z (DESIGN.md section 1); Pinocchio's default model.gravity
GRAVITY = 9.81


# ------------------------------------------------------------------------------------------ trajectories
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


def _input_rates(v: Array, w: Array, omega: Array, omega_dot: Array) -> tuple[Array, Array]:
    """theta_dot = J omega (Eq. 8) and theta_ddot from A omega_dot = B theta_ddot + c (differentiated Eq. 6).

    c_i = psi_dot_i theta_dot_i a_i.(u x v_i) + xi_dot_i a_i.(omega x w_i).
    """
    A, b = jacobians(v, w)
    theta_dot = np.einsum("nli,ni->nl", A, omega) / b  # Eq. 8
    rates = leg_rates_given_inputs(v, w, omega, theta_dot)
    c = closure_bias(A, v, w, omega, rates)
    theta_ddot = (np.einsum("nli,ni->nl", A, omega_dot) - c) / b
    return theta_dot, theta_ddot


def eq30_trajectory(design: Design, which: int, n_samples: int = 200, t: ArrayLike | None = None) -> Trajectory:
    """Trajectory ``which`` of Eq. 30 over t in [0, 2 pi] s (``n_samples`` points, both ends included).

    omega = Phi phi_dot (Eq. 9), omega_dot = Phi phi_ddot + Phi_dot phi_dot; inputs by inverse kinematics
    in the design's working modes.

    Raises:
        UnreachableError: some sample has no real inverse kinematics (the first one is named).
    """
    times = np.linspace(0.0, 2.0 * math.pi, int(n_samples)) if t is None else np.asarray(t, dtype=float)
    ang, rate, acc = eq30_orientation(which, times)
    Q = orientation_matrix(ang[:, 0], ang[:, 1], ang[:, 2])
    ik = inverse_kinematics(design, Q)
    if not np.all(ik.reachable):
        k = int(np.argmin(ik.reachable))
        leg = int(np.argmax(ik.excess[k] > 0.0))
        raise UnreachableError(np.degrees(ang[k]), leg + 1, float(ik.excess[k, leg]))
    Phi = rate_map(ang[:, 0], ang[:, 1])
    omega = np.einsum("nij,nj->ni", Phi, rate)  # Eq. 9
    Phi_dot = rate_map_dot(ang[:, 0], ang[:, 1], rate[:, 0], rate[:, 1])
    omega_dot = np.einsum("nij,nj->ni", Phi, acc) + np.einsum("nij,nj->ni", Phi_dot, rate)
    theta_dot, theta_ddot = _input_rates(ik.v, ik.w, omega, omega_dot)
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
    A, b = jacobians(v, w)
    omega = np.linalg.solve(A, (b * thd)[..., None])[..., 0]  # Eq. 6
    rates = leg_rates_given_inputs(v, w, omega, thd)
    c = closure_bias(A, v, w, omega, rates)
    omega_dot = np.linalg.solve(A, (b * thdd + c)[..., None])[..., 0]
    ori = orientation_angles(Q)
    if len(ori) > 1:
        ori[:, 0] = np.unwrap(ori[:, 0])
        ori[:, 2] = np.unwrap(ori[:, 2])
    return Trajectory(np.asarray(t, dtype=float), ori, Q, omega, omega_dot, th, thd, thdd)


# ------------------------------------------------------------------------------------------ inverse dynamics
@dataclass(frozen=True)
class TorqueResult:
    """Actuator torques along a trajectory (Eq. 18).

    Attributes:
        t: (n,) time [s].
        tau_dynamic: (n, 3) inertia + gravity part, without the external moment [N m].
        tau_external: (n, 3) -J^-T m, the static part of the external moment [N m].
        tau: (n, 3) tau_a = tau_dynamic + tau_external (Eq. 18) [N m].
        tau_a_max: max over samples and legs of |tau_dynamic| + |tau_external| (g7, Eq. 29) [N m].
        argmax: (sample, leg) of ``tau_a_max``, 0-based.
    """

    t: Array
    tau_dynamic: Array
    tau_external: Array
    tau: Array
    tau_a_max: float
    argmax: tuple[int, int]

    @property
    def static_share(self) -> float:
        """RMS of -J^-T m over RMS of tau_a: the share of the actuator torque due to the external moment."""
        return float(np.sqrt(np.mean(self.tau_external**2)) / np.sqrt(np.mean(self.tau**2)))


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
    rates = leg_rates_given_inputs(v_ax, w_ax, traj.omega, traj.theta_dot)

    acc = leg_accelerations_given_inputs(v_ax, w_ax, traj.omega, traj.omega_dot, rates, traj.theta_ddot)
    n, nv = len(traj), spm.model.nv
    q = spm.configuration(Q, th)
    vq = np.zeros((n, nv))
    aq = np.zeros((n, nv))
    vq[:, spm.idx_v] = rates
    aq[:, spm.idx_v] = acc
    tau_tree = tree_torques(spm, q, vq, aq, num_threads)
    G_legs, Jinv = admissible_velocity_map(v_ax, w_ax)  # (n, leg, joint, k), A^-1 B
    tau_dyn = np.einsum("nljk,nlj->nk", G_legs, tau_tree[:, spm.idx_v])  # tau = G^T tau_tree
    m = np.broadcast_to(np.asarray(external_moment, dtype=float), (n, 3))
    tau_ext = -np.einsum("nik,ni->nk", Jinv, m)  # -J^-T m (Eq. 18), J^-1 = A^-1 B
    return _torque_result(traj.t, tau_dyn, tau_ext)


def _torque_result(t: Array, tau_dyn: Array, tau_ext: Array) -> TorqueResult:
    tau = tau_dyn + tau_ext  # Eq. 18
    bound = np.abs(tau_dyn) + np.abs(tau_ext)  # g7: |tau| + |J^-T m| (Sec. 4.3.4)
    k, leg = np.unravel_index(int(np.argmax(bound)), bound.shape)
    return TorqueResult(t, tau_dyn, tau_ext, tau, float(bound[k, leg]), (int(k), int(leg)))


_CACHE: dict[str, SpmModel] = {}


def cached_model(design: Design) -> SpmModel:
    """The module's cached :class:`SpmModel`, updated in place for ``design`` when it differs.

    Not thread-safe: use one process (or one thread) per model, as the optimizer's workers do.
    """
    spm = _CACHE.get("model")
    if spm is None:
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


# ------------------------------------------------------------------------------------------ multipliers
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


# ------------------------------------------------------------------------------------------ forward dynamics
def external_generalized_force(spm: SpmModel, q: Array, moment: ArrayLike) -> Array:
    """Generalized force (nv,) of a pure moment m (base frame) [N m] on the platform.

    The wrench is (0, m) at the platform joint in LOCAL_WORLD_ALIGNED axes; its generalized force is
    J_angular^T m (the angular rows of the platform joint's Jacobian in world axes).
    """
    pin.computeJointJacobians(spm.model, spm.data, q)  # also updates data.oMi
    J = pin.getJointJacobian(spm.model, spm.data, spm.platform_joint, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
    return J[3:].T @ np.asarray(moment, dtype=float)


@dataclass(frozen=True)
class ForwardResult:
    """A torque-driven forward simulation.

    Attributes:
        t: (n,) [s].
        q, v: (n, nv) joint positions [rad] and velocities [rad/s].
        theta_in: (n, 3) input angles [rad]; Q: (n, 3, 3) platform orientations (leg-1 chain).
        tau: (n, 3) applied actuator torques [N m] (feed-forward + PD).
        tau_pd: (n, 3) the PD part [N m].
        drift_position: (n,) max closure position error [m]; drift_rotation: (n,) rotation error [rad].
        diverged_at: time [s] at which the state stopped being finite (the run is cut there), or None.
    """

    t: Array
    q: Array
    v: Array
    theta_in: Array
    Q: Array
    tau: Array
    tau_pd: Array
    drift_position: Array
    drift_rotation: Array
    diverged_at: float | None = None

    @property
    def max_drift(self) -> tuple[float, float]:
        """(max position drift [m], max rotation drift [rad])."""
        return float(np.max(self.drift_position)), float(np.max(self.drift_rotation))

    @property
    def pd_share(self) -> float:
        """max |tau_pd| / max |tau| over the run."""
        return float(np.max(np.abs(self.tau_pd)) / max(np.max(np.abs(self.tau)), 1e-300))


def simulate_forward(
    spm: SpmModel,
    q0: ArrayLike,
    v0: ArrayLike,
    dt: float,
    n_steps: int,
    torque: Callable[[float], Array],
    external_moment: ArrayLike = (0.0, 0.0, 0.0),
    reference: Callable[[float], tuple[Array, Array]] | None = None,
    pd_gains: tuple[float, float] = (0.0, 0.0),
    t0: float = 0.0,
) -> ForwardResult:
    """Integrate the closed-loop dynamics with ``pin.constraintDynamics`` and classical RK4 (on the
    configuration manifold through ``pin.integrate``), actuator torques on the theta joints only.

    Args:
        q0, v0: (nv,) initial state (consistent with the closures).
        dt: step [s]; n_steps: number of steps.
        torque: t [s] -> (3,) feed-forward actuator torques [N m] (called at t, t + dt/2, t + dt).
        external_moment: (3,) moment on the platform [N m], base frame.
        reference: t -> (theta_ref (3,), theta_dot_ref (3,)) for the optional PD on the inputs.
        pd_gains: (Kp [N m/rad], Kd [N m s/rad]); (0, 0) = open loop.
    """
    if dt <= 0.0 or n_steps < 0:
        raise ValueError("dt must be > 0 and n_steps >= 0")
    model = spm.model
    act = spm.actuated_v
    m_ext = np.asarray(external_moment, dtype=float)
    kp, kd = pd_gains

    def actuator(t: float, q: Array, v: Array) -> tuple[Array, Array]:
        ff = np.asarray(torque(t), dtype=float)
        pd = np.zeros(3)
        if reference is not None and (kp or kd):
            th_ref, thd_ref = reference(t)
            pd = kp * (th_ref - q[act]) + kd * (thd_ref - v[act])
        return ff + pd, pd

    def deriv(t: float, q: Array, v: Array) -> Array:
        tau_act, _ = actuator(t, q, v)
        tau = external_generalized_force(spm, q, m_ext) if np.any(m_ext) else np.zeros(model.nv)
        tau[act] += tau_act
        return spm.forward_dynamics(q, v, tau)

    q = np.asarray(q0, dtype=float).copy()
    v = np.asarray(v0, dtype=float).copy()
    ts: Array = (t0 + dt * np.arange(n_steps + 1)).astype(np.float64)
    Qs = np.empty((n_steps + 1, model.nq))
    Vs = np.empty((n_steps + 1, model.nv))
    taus = np.empty((n_steps + 1, 3))
    pds = np.empty((n_steps + 1, 3))
    diverged_at = None
    for k in range(n_steps + 1):
        t = ts[k]
        if not (np.all(np.isfinite(q)) and np.all(np.isfinite(v))):
            diverged_at = float(t)
            log.warning("forward dynamics diverged at t = %.4f s (unstable open-loop replay? use a PD)", t)
            ts, Qs, Vs, taus, pds = ts[:k], Qs[:k], Vs[:k], taus[:k], pds[:k]
            break
        Qs[k], Vs[k] = q, v
        taus[k], pds[k] = actuator(t, q, v)
        if k == n_steps:
            break
        h = dt
        a1 = deriv(t, q, v)
        q2, v2 = pin.integrate(model, q, 0.5 * h * v), v + 0.5 * h * a1
        a2 = deriv(t + 0.5 * h, q2, v2)
        q3, v3 = pin.integrate(model, q, 0.5 * h * v2), v + 0.5 * h * a2
        a3 = deriv(t + 0.5 * h, q3, v3)
        q4, v4 = pin.integrate(model, q, h * v3), v + h * a3
        a4 = deriv(t + h, q4, v4)
        q = pin.integrate(model, q, h / 6.0 * (v + 2.0 * v2 + 2.0 * v3 + v4))
        v = v + h / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4)
    res = spm.closure_residual(Qs)
    Rs = np.empty((len(Qs), 3, 3))
    for k, qk in enumerate(Qs):
        Rs[k] = spm.state_from_q(qk)[0]
    return ForwardResult(
        ts,
        Qs,
        Vs,
        Qs[:, act].copy(),
        Rs,
        taus,
        pds,
        res.position.max(axis=1),
        res.rotation.max(axis=1),
        diverged_at,
    )


# ------------------------------------------------------------------------------------------ validation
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

    KEYS = ("orientation0", "input_speed", "external_moment", "duration", "dt", "on_singularity")

    @classmethod
    def from_table(cls, table: Mapping[str, Any]) -> SimulationSettings:
        """Parse a [simulation] table; unknown keys and non-positive duration or dt raise ConfigError."""
        where = "simulation"
        if not isinstance(table, Mapping):
            raise ConfigError(where, "must be a table")
        check_keys(table, cls.KEYS, where)
        ori = get_vector(table, "orientation0", where, 3)
        speed = get_vector(table, "input_speed", where, 3)
        moment = get_vector(table, "external_moment", where, 3, (0.0, 0.0, 0.0))
        duration = get_float(table, "duration", where, 0.17, lo=0.0, lo_open=True)
        dt = get_float(table, "dt", where, 0.0005, lo=0.0, lo_open=True)
        if dt > duration:
            raise ConfigError(f"{where}.dt", f"must not exceed the duration {duration:g} s, got {dt:g}")
        mode = get_str(table, "on_singularity", where, "error", choices=("error", "truncate"))
        return cls(
            tuple(math.radians(x) for x in ori),  # type: ignore[arg-type]
            speed,  # type: ignore[arg-type]
            moment,  # type: ignore[arg-type]
            duration,
            dt,
            mode,
        )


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
    A, b = jacobians(v, w)
    det_a = np.linalg.det(A / np.linalg.norm(A, axis=-1, keepdims=True))
    return ValidationResult(traj, torques, events, parallel, b, det_a)


#: a forward replay whose inputs leave the prescribed ones by more than this [rad] has lost the motion
TRACKING_TOLERANCE = 0.01


@dataclass(frozen=True)
class ReplayResult:
    """Forward dynamics driven by inverse-dynamics torques, compared with the prescribed motion.

    Attributes:
        forward: the integrated motion (:class:`ForwardResult`).
        input_error: (n,) max over legs of |theta_fd - theta_ref| [rad].
        orientation_error: (n,) rotation angle between the simulated and prescribed platform [rad].
        pd_gains: (Kp [N m/rad], Kd [N m s/rad]) of the input PD ((0, 0): open loop).
    """

    forward: ForwardResult
    input_error: Array
    orientation_error: Array
    pd_gains: tuple[float, float]
    substeps: int = 1

    def summary(self) -> dict[str, Any]:
        """JSON-ready figures: errors, closure drift, PD share."""
        pos, rot = self.forward.max_drift
        return {
            "pd_gains": list(self.pd_gains),
            "max_input_error_rad": float(np.max(self.input_error)),
            "max_orientation_error_rad": float(np.max(self.orientation_error)),
            "max_closure_drift_m": pos,
            "max_closure_drift_rad": rot,
            "pd_share": self.forward.pd_share,
            "samples": len(self.forward.t),
            "diverged_at_s": self.forward.diverged_at,
            "tracking_lost_at_s": self.tracking_lost_at,
        }

    @property
    def tracking_lost_at(self) -> float | None:
        """First time [s] the simulated inputs leave the prescribed ones by more than
        :data:`TRACKING_TOLERANCE`, or None."""
        lost = np.nonzero(self.input_error > TRACKING_TOLERANCE)[0]
        return float(self.forward.t[:: self.substeps][lost[0]]) if lost.size else None


def replay_forward(
    design: Design,
    trajectory: Trajectory,
    torques: TorqueResult,
    external_moment: ArrayLike = (0.0, 0.0, 0.0),
    pd_gains: tuple[float, float] = (0.0, 0.0),
    substeps: int = 1,
) -> ReplayResult:
    """Integrate the closed-loop forward dynamics (``pin.constraintDynamics``, RK4) from the first state of
    ``trajectory``, driven by its inverse-dynamics torques ``torques.tau`` (linearly interpolated in time)
    and the external moment, optionally with a PD on the inputs tracking the prescribed inputs.

    DESIGN.md 3b: replaying the torques open loop is unstable over long horizons (the constant moment acts
    as a negative stiffness), so compare on short horizons or with a small PD whose share is reported.

    Args:
        trajectory: the prescribed motion (uniform time samples).
        torques: its inverse dynamics (``tau`` includes the external moment).
        substeps: integration steps per sample interval.
    """
    spm = cached_model(design)
    t = trajectory.t
    dt = float(t[1] - t[0]) / substeps
    q0 = spm.configuration(trajectory.Q[:1], trajectory.theta_in[:1])[0]
    v0 = spm.velocity(trajectory.Q[:1], trajectory.theta_in[:1], trajectory.omega[:1], trajectory.theta_dot[:1])[0]
    tau = torques.tau

    def torque(tk: float) -> Array:
        return np.array([np.interp(tk, t, tau[:, j]) for j in range(3)])

    def reference(tk: float) -> tuple[Array, Array]:
        th = np.array([np.interp(tk, t, trajectory.theta_in[:, j]) for j in range(3)])
        thd = np.array([np.interp(tk, t, trajectory.theta_dot[:, j]) for j in range(3)])
        return th, thd

    n_steps = (len(t) - 1) * substeps
    fwd = simulate_forward(
        spm, q0, v0, dt, n_steps, torque, external_moment, reference if any(pd_gains) else None, pd_gains, float(t[0])
    )
    sl = slice(None, None, substeps)
    n_ok = len(fwd.theta_in[sl])
    d_in = fwd.theta_in[sl] - trajectory.theta_in[:n_ok]
    input_error = np.max(np.abs((d_in + np.pi) % (2.0 * np.pi) - np.pi), axis=1)
    rel = np.einsum("nji,njk->nik", fwd.Q[sl], trajectory.Q[:n_ok])
    orientation_error = np.arccos(np.clip((np.trace(rel, axis1=1, axis2=2) - 1.0) / 2.0, -1.0, 1.0))
    return ReplayResult(fwd, input_error, orientation_error, (float(pd_gains[0]), float(pd_gains[1])), substeps)
