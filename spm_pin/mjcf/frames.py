"""Rotation matrices of the MJCF's frames: axis-angle, the URDF's rpy, the body frames, unit quaternions."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..kinematics import rodrigues_batch

__all__ = ["rotation", "rpy_rotation", "quaternion"]

Array = NDArray[Any]

_EX, _EY, _EZ = (1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)


def rotation(axis: Sequence[float] | Array, angle: float) -> Array:
    """Rot(axis, angle) (3, 3) for a unit axis (3,) and an angle [rad] (Rodrigues)."""
    return rodrigues_batch(np.asarray(axis, dtype=float), np.asarray(float(angle)))


def rpy_rotation(roll: float, pitch: float, yaw: float) -> Array:
    """The URDF's rpy [rad] as a rotation (3, 3): Rz(yaw) Ry(pitch) Rx(roll)."""
    return rotation(_EZ, yaw) @ rotation(_EY, pitch) @ rotation(_EX, roll)


def quaternion(R: Array) -> Array:
    """Unit quaternion (w, x, y, z) (4,) of a rotation matrix (3, 3), w >= 0 (Shepperd's method)."""
    m = np.asarray(R, dtype=float)
    tr = float(np.trace(m))
    diag = (tr, m[0, 0], m[1, 1], m[2, 2])
    k = int(np.argmax(diag))
    if k == 0:
        s = 2.0 * math.sqrt(1.0 + tr)
        q = np.array([s / 4.0, (m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s])
    elif k == 1:
        s = 2.0 * math.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2])
        q = np.array([(m[2, 1] - m[1, 2]) / s, s / 4.0, (m[0, 1] + m[1, 0]) / s, (m[0, 2] + m[2, 0]) / s])
    elif k == 2:
        s = 2.0 * math.sqrt(1.0 - m[0, 0] + m[1, 1] - m[2, 2])
        q = np.array([(m[0, 2] - m[2, 0]) / s, (m[0, 1] + m[1, 0]) / s, s / 4.0, (m[1, 2] + m[2, 1]) / s])
    else:
        s = 2.0 * math.sqrt(1.0 - m[0, 0] - m[1, 1] + m[2, 2])
        q = np.array([(m[1, 0] - m[0, 1]) / s, (m[0, 2] + m[2, 0]) / s, (m[1, 2] + m[2, 1]) / s, s / 4.0])
    q /= np.linalg.norm(q)
    return -q if q[0] < 0.0 else q
