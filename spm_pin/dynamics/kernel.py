"""The fused torque kernel of the evaluation's g7: closed-loop inverse dynamics (Eq. 18) along the Eq. 30
trajectories of one design, all trajectories in one batch.

The platform's motion (Q, omega, omega_dot) is the same for every design and is computed once. Both Eq. 30
trajectories are functions of cos t, so the sample at 2 pi - t repeats the orientation and the acceleration of
the one at t with the velocity reversed; the torques of a frictionless rigid-body system are even in the
velocity (the velocity terms are quadratic) and the external moment's share depends on the orientation only,
so the second half of each trajectory repeats the first half's torques and only the first half is computed
(the symmetry is checked on the samples, not assumed).

Per design the kernel takes the inverse kinematics of those samples (which the evaluation's g3 already needs),
writes the per-sample algebra of Eqs. 6-8 and 13-14 and of the joint angles out in components, runs one
``rneaInParallel`` on the cut tree and contracts with the admissible-velocity map without forming it. The
physics is :func:`spm_pin.dynamics.trajectory_torques`'s; ``tests/test_fast_evaluation.py`` checks every
output against it (docs/performance.md, 'The fast evaluation').
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from ..design import Design
from ..errors import UnreachableError
from ..kinematics import vec
from ..kinematics.ik import ETA, IKResult, require_reachable, u_axes
from ..peaks import first_peak
from .inverse import cached_model
from .trajectory import eq30_motion

__all__ = ["TrajectoryPeak", "TorqueKernel"]

Array = NDArray[np.float64]

#: legs k + 1 and k + 2 of leg k (0-based): column k of A^-1 det A is a_(k+1) x a_(k+2)
_NEXT, _AFTER_NEXT = np.array([1, 2, 0]), np.array([2, 0, 1])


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
        # Q Rz(eta_i) e_x, the platform's reference direction of leg i's xi joint (N, 3 legs) per component
        ex = np.stack([np.cos(ETA), np.sin(ETA), np.zeros(3)], axis=-1)  # (leg, xyz)
        self._p = vec.split(np.einsum("nij,lj->nli", self.Q, ex))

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
            if not np.all(ik.reachable[start:stop]):
                sub = IKResult(*(f[start:stop] for f in (ik.theta_in, ik.excess, ik.reachable, ik.w, ik.v)))
                require_reachable(sub, self.orientation[start:stop])
        spm = cached_model(design)
        u = u_axes(design)
        U: vec.Vec = (u[:, 0], u[:, 1], u[:, 2])  # (3 legs,) per component
        V, W = vec.split(ik.v), vec.split(ik.w)
        om, omd = self._omega, self._omega_dot
        with np.errstate(divide="ignore", invalid="ignore"):
            A = vec.cross(V, W)  # a_i = v_i x w_i (Eq. 7a)
            uxv = vec.cross(U, V)
            b = vec.dot(uxv, W)  # b_i = (u_i x v_i) . w_i (Eq. 7b)
            a2 = vec.dot(A, A)
            # psi_dot = ((r x w) . a) / |a|^2 = r . P and xi_dot = ((v x r) . a) / |a|^2 = r . X (Eq. 13)
            P = vec.scale(1.0 / a2, vec.cross(W, A))
            X = vec.scale(1.0 / a2, vec.cross(A, V))
            th_d = vec.dot(A, om) / b  # theta_dot = J omega (Eq. 8)
            r = vec.sub(om, vec.scale(th_d, U))
            psi_d, xi_d = vec.dot(r, P), vec.dot(r, X)
            oxw = vec.cross(om, W)
            c = psi_d * th_d * vec.dot(A, uxv) + xi_d * vec.dot(A, oxw)  # closure bias (Eq. 6 differentiated)
            th_dd = (vec.dot(A, omd) - c) / b
            r2 = vec.sub(vec.sub(omd, vec.add(vec.scale(psi_d * th_d, uxv), vec.scale(xi_d, oxw))), vec.scale(th_dd, U))
            psi_dd, xi_dd = vec.dot(r2, P), vec.dot(r2, X)  # Eq. 14
            psi, xi = self._joint_angles(design, U, V, W)
            n = len(self)
            q, vq, aq = np.zeros((n, spm.model.nq)), np.zeros((n, spm.model.nv)), np.zeros((n, spm.model.nv))
            iq, iv = spm.idx_q, spm.idx_v
            q[:, iq[:, 0]], q[:, iq[:, 1]], q[:, iq[:, 2]] = ik.theta_in, psi, xi
            vq[:, iv[:, 0]], vq[:, iv[:, 1]], vq[:, iv[:, 2]] = th_d, psi_d, xi_d
            aq[:, iv[:, 0]], aq[:, iv[:, 1]], aq[:, iv[:, 2]] = th_dd, psi_dd, xi_dd
            tau = np.zeros((spm.model.nv, n), order="F")
            pin.rneaInParallel(1, spm.pool(1), q.T, vq.T, aq.T, tau)  # the cut tree, with gravity
            t_th, t_psi, t_xi = tau[iv[:, 0]].T, tau[iv[:, 1]].T, tau[iv[:, 2]].T  # (N, 3 legs)
            # tau_a = G^T tau_tree - J^-T m (Eq. 18). G's column k holds the joint rates for theta_dot = e_k:
            # omega_k = J^-1 e_k, then psi_dot_l = (omega_k - delta_lk u_l) . P_l, the same for xi_dot. With
            # f_l = tau_psi_l P_l + tau_xi_l X_l and F = sum_l f_l:
            # (G^T tau)_k = tau_theta_k + omega_k . F - u_k . f_k
            f = vec.add(vec.scale(t_psi, P), vec.scale(t_xi, X))
            F = tuple(x[:, 0:1] + x[:, 1:2] + x[:, 2:3] for x in f)  # sum over the legs, (N, 1) per component
            # J^-1 = A^-1 B: column k of A^-1 is a_{k+1} x a_{k+2} / det A
            col = vec.cross(tuple(x[:, _NEXT] for x in A), tuple(x[:, _AFTER_NEXT] for x in A))  # type: ignore[arg-type]
            det = vec.dot(A, col)[:, :1]
            omk = vec.scale(b / det, col)
            tau_dyn = t_th + vec.dot(omk, F) - vec.dot(U, f)
            m = np.asarray(external_moment, dtype=float)
            tau_ext = -(omk[0] * m[0] + omk[1] * m[1] + omk[2] * m[2])  # -J^-T m
            bound = np.abs(tau_dyn) + np.abs(tau_ext)  # g7: |tau| + |J^-T m| (Sec. 4.3.4)
            total = tau_dyn + tau_ext
        out = []
        for which, (start, stop) in zip(self.trajectories, self._segments, strict=True):
            ok = np.all(np.isfinite(total[start:stop]), axis=1)
            if not np.all(ok):
                bad = start + int(np.argmax(~ok))
                raise UnreachableError(np.degrees(self.orientation[bad]), 1, 0.0)
            k, leg = (int(i) for i in np.unravel_index(first_peak(bound[start:stop]), (stop - start, 3)))
            out.append(TrajectoryPeak(which, float(bound[start + k, leg]), leg + 1, float(self.t[start + k])))
        return out

    def _joint_angles(self, design: Design, U: vec.Vec, V: vec.Vec, W: vec.Vec) -> tuple[Array, Array]:
        """psi_i and xi_i [rad] (N, 3 legs) of :func:`spm_pin.kinematics.joint_angles`, in the base frame.

        With S_i the proximal body's frame, N = S_i n_leg = (v_i - cos(a1) u_i) / sin(a1) completes u_i to
        the leg's plane and w_ref = cos(a1 + a2) u_i + sin(a1 + a2) N is S_i w_ref. psi_i is the signed angle
        about v_i from w_ref to w_i. xi_i is the angle about w* of Rx(-eps) D_i^T Q Rz(eta_i), read off its
        action on e_x (perpendicular to w*): D_i^T p = the components of Rot(v_i, -psi_i) p on S_i e_x,
        S_i e_y, S_i e_z, with p = Q Rz(eta_i) e_x (docs/conventions.md, 'Joint names and joint angles').
        """
        a1, a2, b, g = design.alpha1, design.alpha2, design.beta, design.gamma
        eps = g + a1 + a2 + b - math.pi
        Nv = vec.scale(1.0 / math.sin(a1), vec.sub(V, vec.scale(math.cos(a1), U)))
        Wref = vec.add(vec.scale(math.cos(a1 + a2), U), vec.scale(math.sin(a1 + a2), Nv))
        psi = np.arctan2(vec.dot(vec.cross(Wref, W), V), vec.dot(W, Wref) - vec.dot(V, Wref) * vec.dot(W, V))
        cp, sp = np.cos(psi), np.sin(psi)
        p = self._p
        vp = vec.dot(V, p)
        pr = vec.add(vec.sub(vec.scale(cp, p), vec.scale(sp, vec.cross(V, p))), vec.scale(vp * (1.0 - cp), V))
        sg, cg = math.sin(g), math.cos(g)
        ex = vec.cross(U, Nv)
        ey = vec.add(vec.scale(sg, U), vec.scale(cg, Nv))
        ez = vec.sub(vec.scale(sg, Nv), vec.scale(cg, U))
        yy, yz = vec.dot(pr, ey), vec.dot(pr, ez)
        ce, se = math.cos(eps), math.sin(eps)
        zx, zy, zz = vec.dot(pr, ex), ce * yy + se * yz, ce * yz - se * yy  # Rx(-eps) y
        xi = np.arctan2(zy * math.cos(b) - zz * math.sin(b), zx)
        return psi, xi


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
