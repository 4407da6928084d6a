"""The loop-closure error of the SPM's tree: how far the stubs of legs 2 and 3 are from their closure frames
on the platform, at given configurations (of the programmatic or the URDF model)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

__all__ = ["ClosureResidual", "closure_residual"]

Array = NDArray[np.float64]


@dataclass(frozen=True)
class ClosureResidual:
    """Loop-closure error of n configurations (legs 2 and 3 welded to the platform).

    Attributes:
        position: (n, 2) distance between ``closure{i}_stub`` and ``closure{i}_platform`` [m].
        rotation: (n, 2) angle of their relative rotation [rad].
    """

    position: Array
    rotation: Array

    @property
    def max_position(self) -> float:
        """Largest position error [m]."""
        return float(np.max(self.position)) if self.position.size else 0.0

    @property
    def max_rotation(self) -> float:
        """Largest rotation error [rad]."""
        return float(np.max(self.rotation)) if self.rotation.size else 0.0


def closure_residual(
    model: pin.Model, data: pin.Data, closure_frames: Sequence[tuple[int, int]], q: ArrayLike
) -> ClosureResidual:
    """Distance [m] and relative rotation angle [rad] between each pair (stub frame, platform frame) of
    ``closure_frames`` at configurations q (n, nq) of ``model`` (the URDF or the programmatic one)."""
    qs = np.atleast_2d(np.asarray(q, dtype=float))
    pos = np.empty((qs.shape[0], len(closure_frames)))
    rot = np.empty_like(pos)
    for k, qk in enumerate(qs):
        pin.framesForwardKinematics(model, data, qk)
        for c, (f_stub, f_plat) in enumerate(closure_frames):
            rel = data.oMf[f_stub].actInv(data.oMf[f_plat])
            pos[k, c] = np.linalg.norm(rel.translation)
            rot[k, c] = np.linalg.norm(pin.log3(rel.rotation))
    return ClosureResidual(pos, rot)
