"""The placement of the SPM on its host and the host configurations to check (``[mount]``).

The SPM base frame B (origin O, z along the SPM's axis) sits in the host's mount frame F at ``xyz`` [m] and
``rpy`` [rad] (as in a URDF ``<origin>``: R = Rz(yaw) Ry(pitch) Rx(roll)); host configurations [rad], (nq,)
or (n, nq).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from ..errors import ConfigError
from .hosts import Host, load_host

__all__ = ["MountSettings"]

Array = NDArray[np.float64]


@dataclass(frozen=True)
class MountSettings:
    """The SPM on a host robot (``[mount]``, docs/configuration.md).

    Attributes:
        robot: a name of :data:`~spm_pin.mount.HOSTS`.
        frame: the mount link or joint of the host (``None``: the robot's flange, replaced by its name).
        xyz: position of O in the mount frame [m].
        rpy: orientation of the SPM base frame in the mount frame [rad] (URDF roll, pitch, yaw).
        host_configuration: the host's nominal joint values [rad] (``None``: the robot's ``home_deg``).
        configurations: number of random host configurations (within the URDF limits) besides the nominal one.
        seed: seed of the random configurations.
        trajectory_samples: samples of each Eq. 30 trajectory.
        external_moment: moment on the platform along the trajectories [N m], SPM base frame.

    Raises:
        ConfigError: naming the key: unknown robot or frame, a host configuration of the wrong length or out
            of the joint limits, a count out of range.
    """

    robot: str
    frame: str | None = None
    xyz: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)
    host_configuration: tuple[float, ...] | None = None
    configurations: int = 200
    seed: int = 0
    trajectory_samples: int = 200
    external_moment: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        host = load_host(self.robot, self.frame)
        if self.frame is None:
            object.__setattr__(self, "frame", host.robot.frame)
        for key, vec in (("xyz", self.xyz), ("rpy_deg", self.rpy), ("external_moment", self.external_moment)):
            if len(vec) != 3 or not np.all(np.isfinite(vec)):
                raise ConfigError(f"mount.{key}", f"must be 3 finite numbers, got {list(vec)}")
        q = self.host_configuration
        if q is not None:
            key, n = "mount.host_configuration_deg", host.model.nq
            if len(q) != n:
                raise ConfigError(
                    key, f"must have {n} values, one per joint of {self.robot} ({', '.join(host.joints)})"
                )
            lo, hi = host.model.lowerPositionLimit, host.model.upperPositionLimit
            for k, (x, a, b) in enumerate(zip(q, lo, hi, strict=True)):
                if not a - 1e-9 <= x <= b + 1e-9:
                    raise ConfigError(
                        key,
                        f"{host.joints[k]} must lie in [{math.degrees(a):.6g}, {math.degrees(b):.6g}] deg, got "
                        f"{math.degrees(x):.6g}",
                    )
        if not 0 <= self.configurations <= 100_000:
            raise ConfigError("mount.configurations", f"must lie in [0, 100000], got {self.configurations}")
        if not 2 <= self.trajectory_samples <= 100_000:
            raise ConfigError("mount.trajectory_samples", f"must lie in [2, 100000], got {self.trajectory_samples}")

    @property
    def host(self) -> Host:
        """The host robot cut at the mount frame."""
        return load_host(self.robot, self.frame)

    @property
    def placement(self) -> pin.SE3:
        """Placement of the SPM base frame in the mount frame."""
        return pin.SE3(pin.rpy.rpyToMatrix(*self.rpy), np.asarray(self.xyz, dtype=float))

    @property
    def nominal(self) -> Array:
        """The host's nominal configuration [rad]."""
        q = self.host.robot.home_deg if self.host_configuration is None else np.degrees(self.host_configuration)
        return np.radians(np.asarray(q, dtype=float))

    def samples(self) -> Array:
        """(1 + configurations, nq) host configurations [rad]: the nominal one, then uniform random ones
        within the URDF's joint limits (``seed``)."""
        m = self.host.model
        rng = np.random.default_rng(self.seed)
        lo, hi = np.asarray(m.lowerPositionLimit), np.asarray(m.upperPositionLimit)
        return np.vstack([self.nominal, lo + rng.random((self.configurations, m.nq)) * (hi - lo)])
