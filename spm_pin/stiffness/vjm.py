"""Cartesian stiffness of the SPM by the virtual-joint method (paper Sec. 4.3.3, Eqs. B.1-B.5) and the
worst deflections under the moment box (Eqs. 27-28), for both architectures: the actuated axes are the
design's u_i (:func:`spm_pin.kinematics.u_axes`; docs/model.md, 'Legs of the general SPM').

Twists [translation; rotation] and wrenches [force; moment] in the base frame, about O; K (n, 6, 6).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..design import Design
from ..errors import ConfigError
from ..kinematics.ik import inverse_kinematics, require_reachable, u_axes
from ..kinematics.orientation import orientation_matrix
from ..peaks import first_peak
from .beam import arc_compliance, link_compliances, link_frames
from .settings import StiffnessSettings

__all__ = [
    "solve_spd",
    "leg_compliance",
    "leg_stiffness",
    "mechanism_stiffness",
    "cartesian_stiffness",
    "cartesian_compliance",
    "DeflectionResult",
    "worst_deflections",
    "strength_constraints",
]

Array = NDArray[np.float64]


#: relative regularization of a (diagonally scaled) singular Cartesian stiffness
_SINGULAR_JITTER = 1e-14


def _inv3_sym(A: Array) -> Array:
    """Inverse of a stack of symmetric 3 x 3 matrices by the adjugate. (..., 3, 3)."""
    a, b, c = A[..., 0, 0], A[..., 0, 1], A[..., 0, 2]
    d, e, f = A[..., 1, 1], A[..., 1, 2], A[..., 2, 2]
    adj = np.empty(A.shape)
    adj[..., 0, 0] = d * f - e * e
    adj[..., 0, 1] = adj[..., 1, 0] = c * e - b * f
    adj[..., 0, 2] = adj[..., 2, 0] = b * e - c * d
    adj[..., 1, 1] = a * f - c * c
    adj[..., 1, 2] = adj[..., 2, 1] = b * c - a * e
    adj[..., 2, 2] = a * d - b * b
    det = a * adj[..., 0, 0] + b * adj[..., 0, 1] + c * adj[..., 0, 2]
    return adj / det[..., None, None]


def leg_compliance(design: Design, settings: StiffnessSettings, v: Array, w: Array) -> Array:
    """Series compliance of each leg at O, base frame, [translation; rotation], before the passive joints.

    C_leg = s_A s_A^T / K_act + C_L1 + C_L2, s_A = [0; u_i] (u_i of :func:`spm_pin.kinematics.u_axes`), the
    proximal arc C_L1 from R u_i to R v_i and the distal arc C_L2 from R v_i to R w_i
    (:func:`spm_pin.stiffness.link_compliances`). The same for both architectures: in the coaxial SPM the
    proximal arc is the curved link carried by the sliding unit, in the general SPM the link driven by the
    motor fixed to the base. v, w: (n, 3, 3) axes from the inverse kinematics -> (n, 3, 6, 6).
    """
    C1, C2 = link_compliances(design, v, w)
    C = C1 + C2
    if math.isfinite(settings.actuator_stiffness):
        u = np.broadcast_to(u_axes(design), v.shape)
        C[..., 3:, 3:] += u[..., :, None] * u[..., None, :] / settings.actuator_stiffness
    return C


def _leg_blocks(design: Design, settings: StiffnessSettings, v: Array, w: Array) -> tuple[Array, Array, Array, Array]:
    """Reduced leg compliance M = N^T C_leg N of :func:`leg_stiffness`, inverted blockwise.

    Only the 4 x 4 M = N^T C_leg N = [[M_tt, m_ta], [m_ta^T, m_aa]] is formed. With the local
    frames of :func:`link_frames`, R_2^T a_hat = e_z for the distal link, so its share is
    [R_2 C_tt R_2^T, R_2 C_tr e_z, (C_rr)_zz]; the proximal share takes a_hat in the proximal frame,
    a_1 = R_1^T a_hat. The actuator adds (a_hat . u_i)^2 / K_act to m_aa. M is inverted by its Schur
    complement s = m_aa - m^T M_tt^-1 m.

    Returns M_tt^-1 (n, 3, 3, 3), g = M_tt^-1 m (n, 3, 3), 1/s (n, 3), a_hat (n, 3, 3).
    """
    E, G = design.material.E, design.material.G
    C1 = arc_compliance(design.R, design.alpha1, design.a, E, G)
    C2 = arc_compliance(design.R, design.alpha2, design.a, E, G)
    u = u_axes(design)  # (3, 3) [leg, xyz]; exactly -z for the coaxial SPM
    F1, F2 = link_frames(u, v, w)  # (n, 3, 3, 3)
    a_hat = F2[..., 2]  # (v x w)/|v x w|, (n, 3, 3)
    a1 = np.einsum("nlji,nlj->nli", F1, a_hat)  # a_hat in the proximal frame
    F1T, F2T = np.swapaxes(F1, -1, -2), np.swapaxes(F2, -1, -2)
    Mtt = F1 @ C1[:3, :3] @ F1T + F2 @ C2[:3, :3] @ F2T
    mta = np.einsum("nlij,jk,nlk->nli", F1, C1[:3, 3:], a1) + np.einsum("nlij,j->nli", F2, C2[:3, 5])
    maa = np.einsum("nli,ij,nlj->nl", a1, C1[3:, 3:], a1) + C2[5, 5]
    if math.isfinite(settings.actuator_stiffness):
        a_u = np.einsum("nli,li->nl", a_hat, u)  # a_hat . u_i, leg by leg
        maa = maa + a_u**2 / settings.actuator_stiffness  # actuator spring about u_i
    Ainv = _inv3_sym(Mtt)
    g = np.einsum("nlij,nlj->nli", Ainv, mta)  # M_tt^-1 m
    s_inv = 1.0 / (maa - np.einsum("nli,nli->nl", mta, g))  # Schur complement^-1, (n, 3)
    return Ainv, g, s_inv, a_hat


def leg_stiffness(design: Design, settings: StiffnessSettings, v: Array, w: Array) -> Array:
    """Cartesian stiffness of each leg at O, base frame, [translation; rotation]. (n, 3, 6, 6).

    C_leg = s_A s_A^T / K_act + C_L1 + C_L2 (:func:`leg_compliance`; springs in series, all about O: the sum
    of J_theta K_theta^-1 J_theta^T of Eq. B.2 over the 13 virtual springs of Eqs. B.3a-B.5), then
    K_leg = top-left block of [[C_leg, J_q], [J_q^T, 0]]^-1 (Eq. B.2) = N (N^T C_leg N)^-1 N^T,
    N = [[I_3, 0], [0, a_i/|a_i|]] (the wrenches doing no work on J_q = [[0, 0], [v_i, w_i]], Eq. B.3b).
    With M = N^T C_leg N = [[M_tt, m], [m^T, m_aa]], s = m_aa - m^T M_tt^-1 m, g = M_tt^-1 m:
    K_leg = [[M_tt^-1 + g g^T / s, -g a^T / s], [-a g^T / s, a a^T / s]].

    v, w: (n, 3, 3) axes from the inverse kinematics.
    """
    Ainv, g, s_inv, a_hat = _leg_blocks(design, settings, v, w)
    K = np.empty(v.shape[:-1] + (6, 6))
    K[..., :3, :3] = Ainv + s_inv[..., None, None] * g[..., :, None] * g[..., None, :]
    K[..., :3, 3:] = -(s_inv[..., None] * g)[..., :, None] * a_hat[..., None, :]
    K[..., 3:, :3] = np.swapaxes(K[..., :3, 3:], -1, -2)
    K[..., 3:, 3:] = s_inv[..., None, None] * a_hat[..., :, None] * a_hat[..., None, :]
    return K


def mechanism_stiffness(design: Design, settings: StiffnessSettings, v: Array, w: Array) -> Array:
    """K = sum_i K_i (Eq. B.1) from the IK axes v, w (n, 3, 3), summing the blocks of :func:`leg_stiffness`
    over the legs. (n, 6, 6), base frame, about O, [translation; rotation]."""
    Ainv, g, s_inv, a_hat = _leg_blocks(design, settings, v, w)
    K = np.empty(v.shape[:1] + (6, 6))
    K[:, :3, :3] = Ainv.sum(axis=1) + np.einsum("nl,nli,nlj->nij", s_inv, g, g)
    K[:, :3, 3:] = -np.einsum("nl,nli,nlj->nij", s_inv, g, a_hat)
    K[:, 3:, :3] = np.swapaxes(K[:, :3, 3:], -1, -2)
    K[:, 3:, 3:] = np.einsum("nl,nli,nlj->nij", s_inv, a_hat, a_hat)
    return K


def _ik(design: Design, orientations_rad: ArrayLike, check_reachable: bool) -> tuple[Array, Array, Array]:
    ori = np.asarray(orientations_rad, dtype=float).reshape(-1, 3)
    ik = inverse_kinematics(design, orientation_matrix(ori[:, 0], ori[:, 1], ori[:, 2]))
    if check_reachable:
        require_reachable(ik, ori)
    return ik.v, ik.w, ik.reachable


def cartesian_stiffness(
    design: Design, settings: StiffnessSettings, orientations_rad: ArrayLike, *, check_reachable: bool = True
) -> Array:
    """K = sum_i K_i (Eq. B.1) at O in the base frame, [translation; rotation]. -> (n, 6, 6).

    Args:
        orientations_rad: (3,) or (n, 3) (phi, tilt, sigma) [rad].
        check_reachable: raise :class:`UnreachableError` for an orientation without real IK (default);
            False computes a finite but meaningless K there (with the clamped IK).
    Units: [N/m] translational block, [N/rad] coupling, [N m/rad] rotational block.
    """
    v, w, _ = _ik(design, orientations_rad, check_reachable)
    return mechanism_stiffness(design, settings, v, w)


def solve_spd(K: Array, rhs: Array) -> Array:
    """K X = rhs for a stack of symmetric PSD 6 x 6 K, finite even where K is singular.

    K is diagonally scaled to unit diagonal first; where the plain solve fails or is not finite, a
    relative jitter of 1e-14 is added (compliance then bounded by about 1e14 / diag(K)).
    """
    diag = np.einsum("nii->ni", K)
    top = diag.max(axis=-1, keepdims=True)
    diag = np.where(diag > 1e-300 * top, diag, np.where(top > 0.0, top, 1.0))  # a free DOF: scale like the rest
    d = 1.0 / np.sqrt(diag)
    Ks = K * d[:, :, None] * d[:, None, :]
    b = d[:, :, None] * rhs
    try:
        Y = np.linalg.solve(Ks, b)
        bad = ~np.all(np.isfinite(Y), axis=(-2, -1))
    except np.linalg.LinAlgError:
        Y = np.zeros(b.shape)
        bad = np.ones(K.shape[0], dtype=bool)
    if np.any(bad):
        Y[bad] = np.linalg.solve(Ks[bad] + _SINGULAR_JITTER * np.eye(6), b[bad])
    return d[:, :, None] * Y


def cartesian_compliance(
    design: Design, settings: StiffnessSettings, orientations_rad: ArrayLike, *, check_reachable: bool = True
) -> Array:
    """K^-1 at O in the base frame (twist [translation; rotation] per wrench [force; moment]). (n, 6, 6).

    Finite (large) at a singular K. See :func:`cartesian_stiffness` for the arguments.
    """
    K = cartesian_stiffness(design, settings, orientations_rad, check_reachable=check_reachable)
    return solve_spd(K, np.broadcast_to(np.eye(6), K.shape).copy())


@dataclass(frozen=True)
class DeflectionResult:
    """Worst deflections of the platform under the moment set, over a set of orientations (Eq. 27, 28).

    Attributes:
        translation_m: (3,) worst |dx|, |dy|, |dz| of O [m].
        rotation_rad: (3,) worst |phi_x|, |phi_y|, |phi_z| [rad].
        at_translation: (3,) orientation (phi, tilt, sigma) [rad] of the largest translation component.
        at_rotation: (3,) orientation [rad] of the largest rotation component.
        per_point: (n, 6) worst |Delta x_j| per orientation [m, rad] (0 at skipped unreachable points).
        reachable: (n,) orientations that were evaluated.
        moment_set: the reading of the moment range used.
    """

    translation_m: Array
    rotation_rad: Array
    at_translation: Array
    at_rotation: Array
    per_point: Array
    reachable: Array
    moment_set: str


def worst_deflections(
    design: Design,
    settings: StiffnessSettings,
    orientations_rad: ArrayLike,
    *,
    skip_unreachable: bool = False,
) -> DeflectionResult:
    """Worst-case deflections at every orientation (Eq. 27) and over all of them (Eq. 28).

    Delta x = K^-1 [0; m] = C_m m, C_m = (K^-1)[:, 3:] (6 x 3). Over the box |m_k| <= m_k,max the largest
    |Delta x_j| is sum_k |C_m,jk| m_k,max (a linear function is extreme at a corner; ``"box"``); one axis at
    a time it is max_k |C_m,jk| m_k,max (``"axes"``).

    Args:
        orientations_rad: (n, 3) (phi, tilt, sigma) [rad], e.g. :func:`spm_pin.kinematics.workspace_grid`.
        skip_unreachable: False (default) raises :class:`UnreachableError` naming the first unreachable
            orientation; True leaves unreachable points out (the optimizer's g3 covers reachability).
    """
    ori = np.asarray(orientations_rad, dtype=float).reshape(-1, 3)
    if ori.shape[0] == 0:
        raise ConfigError("workspace", "no orientations to evaluate")
    v, w, reachable = _ik(design, ori, not skip_unreachable)
    K = mechanism_stiffness(design, settings, v, w)
    rhs = np.zeros(K.shape[:-2] + (6, 3))
    rhs[..., 3:, :] = np.eye(3)
    Cm = np.abs(solve_spd(K, rhs))  # (n, 6, 3): K^-1 [0; I] (Eq. 27)
    m = np.asarray(settings.moment_box)
    weighted = Cm * m
    per_point = weighted.sum(axis=-1) if settings.moment_set == "box" else weighted.max(axis=-1)
    per_point = np.where(reachable[:, None], per_point, 0.0)
    worst = per_point.max(axis=0)
    k_t = first_peak(per_point[:, :3].max(axis=1))  # the first point of a tie (grid symmetry)
    k_r = first_peak(per_point[:, 3:].max(axis=1))
    return DeflectionResult(
        worst[:3], worst[3:], ori[k_t].copy(), ori[k_r].copy(), per_point, reachable, settings.moment_set
    )


def strength_constraints(
    design: Design, settings: StiffnessSettings, orientations_rad: ArrayLike
) -> tuple[float, float]:
    """Normalized strength constraints (Eq. 28): g5 = max translation / epsilon_p - 1,
    g6 = max rotation / epsilon_r - 1 (<= 0 feasible). Unreachable orientations are skipped (g3)."""
    res = worst_deflections(design, settings, orientations_rad, skip_unreachable=True)
    g5 = float(res.translation_m.max()) / settings.max_translation - 1.0
    g6 = float(res.rotation_rad.max()) / settings.max_rotation - 1.0
    return g5, g6
