"""Torque-driven forward dynamics of the closed loop (``pin.constraintDynamics``, RK4) and the replay of
inverse-dynamics torques.
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from ..design import Design
from ..model.closed_loop import SpmModel
from .inverse import TorqueResult, cached_model
from .trajectory import Trajectory

__all__ = [
    "external_generalized_force",
    "ForwardResult",
    "simulate_forward",
    "TRACKING_TOLERANCE",
    "ReplayResult",
    "replay_forward",
]

Array = NDArray[np.float64]
log = logging.getLogger(__name__)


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

    Replaying the torques open loop is unstable over long horizons (the constant moment acts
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
