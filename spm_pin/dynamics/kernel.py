"""The fused torque kernel of the evaluation's g7: closed-loop inverse dynamics (Eq. 18) along the Eq. 30
trajectories of one design, all trajectories in one batch.

The platform's motion (Q, omega, omega_dot) is the same for every design and is computed once. Both Eq. 30
trajectories are functions of cos t, so the sample at 2 pi - t repeats the orientation and the acceleration of
the one at t with the velocity reversed; the torques of a frictionless rigid-body system are even in the
velocity (the velocity terms are quadratic) and the external moment's share depends on the orientation only,
so the second half of each trajectory repeats the first half's torques and only the first half is computed
(the symmetry is checked on the samples, not assumed).

Per design the kernel takes the inverse kinematics of those samples (which the evaluation's g3 already needs)
and computes Eq. 18 by :func:`spm_pin.dynamics.closed_loop_torques` (the per-sample algebra of Eqs. 6-8 and
13-14 and of the joint angles in components, one ``rneaInParallel`` on the cut tree, the admissible-velocity
map contracted without forming it), the code of :func:`spm_pin.dynamics.inverse_dynamics` too.
``tests/test_fast_evaluation.py`` checks every output against :func:`spm_pin.dynamics.trajectory_torques` (its
own trajectory, IK and rates, every sample: the samples and the mirror symmetry are checked, the algebra is
shared); the algebra itself is checked against virtual power, the energy balance and Pinocchio's constraint
multipliers in ``tests/test_dynamics.py``, the joint angles by the tree's closure in ``tests/test_model.py``
(docs/performance.md, 'The fast evaluation').
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..design import Design
from ..errors import UnreachableError
from ..kinematics import vec
from ..kinematics.ik import IKResult, require_reachable, u_axes
from ..kinematics.legs import platform_x
from ..peaks import first_peak
from .inverse import cached_model, closed_loop_torques
from .trajectory import eq30_motion

__all__ = ["TrajectoryPeak", "TorqueKernel"]

Array = NDArray[np.float64]


@dataclass(frozen=True)
class TrajectoryPeak:
    """The g7 bound of one trajectory: max over samples and legs of |tau_dynamic| + |tau_external| (Eq. 29).

    Attributes:
        which: the Eq. 30 trajectory (1 or 2).
        peak: the bound [N m].
        leg: its leg, 1-3.
        time: its time [s].
    """

    which: int
    peak: float
    leg: int
    time: float


class TorqueKernel:
    """Actuator-torque peaks along a fixed set of Eq. 30 trajectories, for one design after another.

    Args:
        trajectories: the Eq. 30 trajectories (1, 2), in the order their peaks are returned.
        n_samples: samples per trajectory (uniform over [0, 2 pi] s, both ends included).

    Attributes:
        Q: (N, 3, 3) the orientations of the samples computed, trajectory after trajectory: the first
            ceil(n_samples / 2) of each when its second half mirrors the first (module docstring), else all;
            :meth:`peaks` takes the inverse kinematics of exactly these.
    """

    def __init__(self, trajectories: Sequence[int], n_samples: int) -> None:
        motions = [_first_half(eq30_motion(which, n_samples)) for which in trajectories]
        self.trajectories = tuple(int(k) for k in trajectories)
        self.t = np.concatenate([m[0] for m in motions])
        self.orientation = np.concatenate([m[1] for m in motions])
        self.Q = np.concatenate([m[2] for m in motions])
        stops = np.cumsum([len(m[0]) for m in motions])
        self._segments = [(int(a), int(b)) for a, b in zip(np.r_[0, stops[:-1]], stops, strict=True)]
        # (N, 1) per component: broadcast against the (N, 3 legs) fields
        self._omega = vec.split(np.concatenate([m[3] for m in motions])[:, None, :])
        self._omega_dot = vec.split(np.concatenate([m[4] for m in motions])[:, None, :])
        self._p = platform_x(self.Q)  # Q Rz(eta_i) e_x per leg (N, 3 legs), the xi joints' reference

    def __len__(self) -> int:
        return int(self.t.shape[0])

    def peaks(self, design: Design, ik: IKResult, external_moment: ArrayLike) -> list[TrajectoryPeak]:
        """The g7 bound of each trajectory for ``design`` under the constant moment ``external_moment``
        (3,) [N m] on the platform (base frame).

        Args:
            ik: ``inverse_kinematics(design, self.Q)``.

        Raises:
            UnreachableError: a sample has no real inverse kinematics, or the torques are not finite there (a
                singularity on the trajectory); the first such sample of the first such trajectory is named,
                as :func:`spm_pin.dynamics.trajectory_torques` does.
        """
        for start, stop in self._segments:
            if not ik.reachable[start:stop].all():
                require_reachable(ik.rows(slice(start, stop)), self.orientation[start:stop])
        spm = cached_model(design)
        u = u_axes(design)
        U: vec.Vec = (u[:, 0], u[:, 1], u[:, 2])  # (3 legs,) per component
        tau_dyn, tau_ext = closed_loop_torques(
            spm, ik.theta_in, U, vec.split(ik.v), vec.split(ik.w), self._omega, self._omega_dot, self._p,
            external_moment, num_threads=1,
        )  # fmt: skip
        bound = np.abs(tau_dyn) + np.abs(tau_ext)  # g7: |tau| + |J^-T m| (Sec. 4.3.4)
        total = tau_dyn + tau_ext
        out = []
        for which, (start, stop) in zip(self.trajectories, self._segments, strict=True):
            ok = np.isfinite(total[start:stop]).all(axis=1)
            if not ok.all():
                bad = start + int(np.argmax(~ok))
                raise UnreachableError(np.degrees(self.orientation[bad]), 1, 0.0)
            k, leg = (int(i) for i in np.unravel_index(first_peak(bound[start:stop]), (stop - start, 3)))
            out.append(TrajectoryPeak(which, float(bound[start + k, leg]), leg + 1, float(self.t[start + k])))
        return out


def _first_half(motion: tuple[Array, Array, Array, Array, Array]) -> tuple[Array, Array, Array, Array, Array]:
    """The first ceil(n / 2) samples of (t, angles, Q, omega, omega_dot) when sample n - 1 - k has the angles
    and omega_dot of sample k and -omega (within 1e-12), else the whole motion."""
    t, ang, Q, omega, omega_dot = motion
    mirrored = (
        np.allclose(ang, ang[::-1], rtol=0.0, atol=1e-12)
        and np.allclose(omega, -omega[::-1], rtol=0.0, atol=1e-12)
        and np.allclose(omega_dot, omega_dot[::-1], rtol=0.0, atol=1e-12)
    )
    if not mirrored:
        return motion
    h = (len(t) + 1) // 2
    return t[:h], ang[:h], Q[:h], omega[:h], omega_dot[:h]
