"""The [mount] section, the SPM on a host robot of example-robot-data: TOML table ->
:class:`spm_pin.mount.MountSettings`."""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from ..errors import ConfigError
from ..mount import HOSTS, MountSettings, load_host
from .toml import check_keys, get_int, get_str, get_vector

__all__ = ["MOUNT_KEYS", "mount_from_table", "mount_settings"]

#: the keys of [mount]
MOUNT_KEYS = (
    "robot",
    "frame",
    "xyz",
    "rpy_deg",
    "host_configuration_deg",
    "configurations",
    "seed",
    "trajectory_samples",
    "external_moment",
)


def mount_from_table(table: Any) -> MountSettings:
    """Parse [mount]: ``robot`` (required, a name of :data:`spm_pin.mount.HOSTS`), ``frame`` (a link or
    joint of the host, default its flange), ``xyz`` [m] and ``rpy_deg`` [deg] (the SPM base frame in that
    frame), ``host_configuration_deg`` (one value per host joint, default the robot's home),
    ``configurations`` (random host configurations, default 200), ``seed`` (0), ``trajectory_samples`` (200),
    ``external_moment`` [N m] (0, SPM base frame).

    Raises:
        ConfigError: naming the key (unknown robot: the valid ones; unknown frame: a few valid ones; a vector
            of the wrong length).
    """
    where = "mount"
    if not isinstance(table, Mapping):
        raise ConfigError(where, 'must be a table such as { robot = "ur10" }')
    check_keys(table, MOUNT_KEYS, where)
    robot = get_str(table, "robot", where, choices=HOSTS)
    frame = get_str(table, "frame", where) if "frame" in table else None
    config = None
    if "host_configuration_deg" in table:
        n = load_host(robot, frame).model.nq
        config = tuple(math.radians(x) for x in get_vector(table, "host_configuration_deg", where, n))
    return MountSettings(
        robot=robot,
        frame=frame,
        xyz=get_vector(table, "xyz", where, 3, (0.0, 0.0, 0.0)),  # type: ignore[arg-type]
        rpy=tuple(math.radians(x) for x in get_vector(table, "rpy_deg", where, 3, (0.0, 0.0, 0.0))),  # type: ignore[arg-type]
        host_configuration=config,
        configurations=get_int(table, "configurations", where, 200, lo=0, hi=100_000),
        seed=get_int(table, "seed", where, 0, lo=0),
        trajectory_samples=get_int(table, "trajectory_samples", where, 200, lo=2, hi=100_000),
        external_moment=get_vector(table, "external_moment", where, 3, (0.0, 0.0, 0.0)),  # type: ignore[arg-type]
    )


def mount_settings(cfg: Mapping[str, Any]) -> MountSettings | None:
    """The [mount] settings of a whole config, or None when it has no [mount] section."""
    return mount_from_table(cfg["mount"]) if "mount" in cfg else None
