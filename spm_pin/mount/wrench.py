"""The reaction wrench of the SPM's moving bodies on its base along a motion (Eq. 30 and other trajectories).

Wrenches [force; moment] at O in the SPM base frame [N, N m], (n, 6) or (n, 3) each; gravity [m/s^2] in the
SPM base frame, 9.81 m/s^2 along -z of the host's world frame when mounted.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from ..dynamics import GRAVITY, Trajectory
from ..model import SpmModel
from .settings import MountSettings

__all__ = ["BaseWrench", "base_wrench", "simulation_base_wrench"]

Array = NDArray[np.float64]


@dataclass(frozen=True)
class BaseWrench:
    """The wrench the SPM's moving bodies exert on its base along a motion, at O, SPM base frame.

    W = E + G - dh/dt: the external moment on the platform E, the weight G = (m g, m c x g) and the rate of
    momentum dh/dt about O of the moving bodies (RNEA without gravity: the forces through the root joints).

    Attributes:
        t: (n,) time [s].
        force: (n, 3) [N].
        moment: (n, 3) at O [N m].
        inertial: (n, 6) -dh/dt [N, N m] (the part of W that depends on neither gravity nor E).
        com: (n, 3) centre of mass of the moving bodies [m].
        mass: their mass [kg].
        gravity: (3,) gravity in the SPM base frame [m/s^2].
    """

    t: Array
    force: Array
    moment: Array
    inertial: Array
    com: Array
    mass: float
    gravity: Array

    def summary(self) -> dict[str, Any]:
        """Peaks of the force and moment (JSON-ready)."""
        f, m = np.linalg.norm(self.force, axis=1), np.linalg.norm(self.moment, axis=1)
        kf, km = int(np.argmax(f)), int(np.argmax(m))
        return {
            "max_force_N": float(f[kf]),
            "max_force_time_s": float(self.t[kf]),
            "max_moment_Nm": float(m[km]),
            "max_moment_time_s": float(self.t[km]),
            "max_inertial_force_N": float(np.max(np.linalg.norm(self.inertial[:, :3], axis=1))),
            "max_inertial_moment_Nm": float(np.max(np.linalg.norm(self.inertial[:, 3:], axis=1))),
            "weight_N": self.mass * float(np.linalg.norm(self.gravity)),
            "gravity_in_base_mps2": self.gravity.tolist(),
        }

    def with_gravity(self, gravity: ArrayLike, external_moment: ArrayLike = (0.0, 0.0, 0.0)) -> Array:
        """(n, 6) [force; moment] of the same motion under another gravity vector (SPM base frame)."""
        g = np.asarray(gravity, dtype=float)
        out = self.inertial.copy()
        out[:, :3] += self.mass * g
        out[:, 3:] += self.mass * np.cross(self.com, g) + np.asarray(external_moment, dtype=float)
        return out


def base_wrench(
    spm: SpmModel,
    traj: Trajectory,
    external_moment: ArrayLike = (0.0, 0.0, 0.0),
    gravity: ArrayLike = (0.0, 0.0, -GRAVITY),
) -> BaseWrench:
    """The base reaction wrench of a standalone SPM tree along ``traj`` (:class:`BaseWrench`).

    Joint rates and accelerations as in :func:`spm_pin.dynamics.inverse_dynamics` (Eq. 13 and its derivative).
    The closures' internal forces cancel in the sum over the root joints, so the tree's RNEA gives the closed
    mechanism's rate of momentum.

    Args:
        spm: the model (its base at the universe; not a combined model).
        traj: the motion.
        external_moment: (3,) moment on the platform [N m], base frame.
        gravity: (3,) gravity in the base frame [m/s^2] (default -9.81 along z).
    """
    Q, th = traj.Q, traj.theta_in
    q = spm.configuration(Q, th)
    v = spm.velocity(Q, th, traj.omega, traj.theta_dot)
    a = spm.acceleration(Q, th, traj.omega, traj.omega_dot, traj.theta_dot, traj.theta_ddot)
    model = pin.Model(spm.model)
    model.gravity = pin.Motion.Zero()
    data = model.createData()
    roots = [j for j in range(1, model.njoints) if model.parents[j] == 0]
    dh = np.empty((len(traj), 6))
    com = np.empty((len(traj), 3))
    for k in range(len(traj)):
        pin.rnea(model, data, q[k], v[k], a[k])
        # data.f: the force through each joint, local frame; a root's liMi is its placement in the base
        dh[k] = sum((data.liMi[j].act(data.f[j]) for j in roots), pin.Force.Zero()).vector
        com[k] = pin.centerOfMass(model, data, q[k])
    mass = float(pin.computeTotalMass(model))
    w = BaseWrench(traj.t, dh[:, :3], dh[:, 3:], -dh, com, mass, np.asarray(gravity, dtype=float))
    total = w.with_gravity(gravity, external_moment)
    return BaseWrench(traj.t, total[:, :3], total[:, 3:], -dh, com, mass, w.gravity)


def _base_gravity(mount: MountSettings, q_host: ArrayLike) -> Array:
    """Gravity in the SPM base frame at a host configuration."""
    host = mount.host
    data = host.model.createData()
    pin.framesForwardKinematics(host.model, data, np.asarray(q_host, dtype=float))
    R = data.oMf[host.frame_id].rotation @ mount.placement.rotation
    return R.T @ np.array([0.0, 0.0, -GRAVITY])


def simulation_base_wrench(
    spm: SpmModel, traj: Trajectory, external_moment: ArrayLike, mount: MountSettings | None = None
) -> dict[str, Any]:
    """The base wrench summary of a motion for ``spm-pin simulate``: gravity along -z of the base, or, when
    mounted, the gravity of the host's nominal configuration."""
    g = (0.0, 0.0, -GRAVITY) if mount is None else _base_gravity(mount, mount.nominal)
    out = base_wrench(spm, traj, external_moment, g).summary()
    out["mount"] = None if mount is None else {"robot": mount.robot, "frame": mount.frame}
    return out
