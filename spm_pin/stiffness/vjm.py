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
from ..kinematics.vec import SYM_INDEX, Sym, Vec, add, cross, dot, scale, sym_apply, sym_inverse, unit
from ..peaks import first_peak
from .beam import arc_compliance, link_compliances
from .settings import StiffnessSettings

__all__ = [
    "solve_spd",
    "leg_compliance",
    "leg_stiffness",
    "mechanism_stiffness",
    "moment_compliance",
    "cartesian_stiffness",
    "cartesian_compliance",
    "DeflectionResult",
    "worst_deflections",
    "worst_over_moments",
    "strength_constraints",
]

Array = NDArray[np.float64]


#: relative regularization of a (diagonally scaled) singular Cartesian stiffness
_SINGULAR_JITTER = 1e-14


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


#: the entries of a local arc compliance (:func:`arc_compliance`) that the in-plane / out-of-plane decoupling
#: makes zero, which :func:`_leg_blocks` leaves out
_DECOUPLED = np.ones((6, 6), dtype=bool)
for _group in ((0, 1, 5), (2, 3, 4)):
    _DECOUPLED[np.ix_(_group, _group)] = False


def _frame_terms(C: list[list[float]], x: Vec, y: Vec) -> tuple[Vec, Vec]:
    """F C_tt F^T (translational block of an arc compliance in the base frame), F = [x y z] the arc's
    orthonormal local frame, as X' x^T + Y' y^T + c22 I: with C_tt = [[c00, c01, 0], [c01, c11, 0],
    [0, 0, c22]] it is X x^T + Y y^T + c22 z z^T, X = c00 x + c01 y, Y = c01 x + c11 y, and z z^T =
    I - x x^T - y y^T gives X' = X - c22 x, Y' = Y - c22 y. Returns (X', Y'), each component (3, n)."""
    c22 = C[2][2]
    Xp = add(scale(C[0][0] - c22, x), scale(C[0][1], y))
    Yp = add(scale(C[0][1], x), scale(C[1][1] - c22, y))
    return Xp, Yp


def _proximal_share(
    design: Design, C1: list[list[float]], v: Vec, a: Vec
) -> tuple[Sym, Vec, tuple[Array, Array, Array]]:
    """The proximal link's share of M = N^T C_leg N (:func:`_leg_blocks`): F_1 C_tt F_1^T (six entries),
    F_1 C_tr a_1 and a_1 = F_1^T a_hat, with the proximal frame F_1 = [x_1 y_1 z_1], x_1 = u_i, z_1 = (u_i x
    v_i)/|.|, y_1 = z_1 x x_1. For a coaxial SPM u_i = -e_z, so z_1 = (v_y, -v_x, 0)/|.|, y_1 = (-z_1y,
    z_1x, 0), and the products are written with those zeros left out (the same frame and F_1 C_tt F_1^T;
    m_ta's products are associated otherwise, which changes its last bits).

    v, a: v_i and a_hat, components (3 legs, n); C1: the proximal arc's local compliance (6 x 6 lists).
    """
    c22 = C1[2][2]
    k0, k1, c01 = C1[0][0] - c22, C1[1][1] - c22, C1[0][1]  # X_1' = k0 x_1 + c01 y_1, Y_1' = c01 x_1 + k1 y_1
    if design.is_coaxial:
        nrm = np.sqrt(v[1] * v[1] + v[0] * v[0])  # |u_i x v_i| (sin(alpha1) where v_i is on its cone)
        nrm = np.where(nrm > 0.0, nrm, 1.0)
        zx, zy = v[1] / nrm, -v[0] / nrm
        yx, yy = -zy, zx
        a1x, a1y, a1z = -a[2], yx * a[0] + yy * a[1], zx * a[0] + zy * a[1]
        # X_1' x_1^T + Y_1' y_1^T = k0 x_1 x_1^T + c01 (y_1 x_1^T + x_1 y_1^T) + k1 y_1 y_1^T, x_1 = -e_z
        kyx = k1 * yx
        Mtt: Sym = (kyx * yx, kyx * yy, -c01 * yx, k1 * yy * yy, -c01 * yy, k0)  # type: ignore[assignment]
        t = C1[2][3] * a1x + C1[2][4] * a1y
        s15 = C1[1][5] * a1z
        mta: Vec = (s15 * yx + t * zx, s15 * yy + t * zy, -C1[0][5] * a1z)  # type: ignore[assignment]
        return Mtt, mta, (a1x, a1y, a1z)
    n = v[0].shape[-1]
    uc = np.broadcast_to(u_axes(design).T[:, :, None], (3, 3, n)).copy()
    x1: Vec = (uc[0], uc[1], uc[2])
    z1 = unit(cross(x1, v))
    y1 = cross(z1, x1)
    a1x, a1y, a1z = dot(x1, a), dot(y1, a), dot(z1, a)  # a_hat in the proximal frame
    X1, Y1 = _frame_terms(C1, x1, y1)
    Mtt = tuple(X1[i] * x1[j] + Y1[i] * y1[j] for i, j in SYM_INDEX)  # type: ignore[assignment]
    mta = add(scale(a1z, add(scale(C1[0][5], x1), scale(C1[1][5], y1))), scale(C1[2][3] * a1x + C1[2][4] * a1y, z1))
    return Mtt, mta, (a1x, a1y, a1z)


def _leg_blocks(design: Design, settings: StiffnessSettings, v: Array, w: Array) -> tuple[Sym, Vec, Array, Vec]:
    """Reduced leg compliance M = N^T C_leg N of :func:`leg_stiffness`, inverted blockwise, in components.

    Only the 4 x 4 M = N^T C_leg N = [[M_tt, m_ta], [m_ta^T, m_aa]] is formed. With the local frames
    F_1 = [x_1 y_1 z_1], F_2 = [x_2 y_2 z_2] of :func:`spm_pin.stiffness.beam.link_frames`, F_2^T a_hat = e_z
    for the distal link, so its share is [F_2 C_tt F_2^T, F_2 C_tr e_z, (C_rr)_zz]; the proximal share takes
    a_hat in the proximal frame, a_1 = F_1^T a_hat. The arcs' in-plane and out-of-plane groups decouple
    (:func:`arc_compliance`), which leaves C_tr e_z = (c05, c15, 0), C_tr a_1 = (c05 a_1z, c15 a_1z,
    c23 a_1x + c24 a_1y) and a_1^T C_rr a_1 = c33 a_1x^2 + 2 c34 a_1x a_1y + c44 a_1y^2 + c55 a_1z^2. The
    actuator adds (a_hat . u_i)^2 / K_act = a_1x^2 / K_act to m_aa. M is inverted by its Schur complement
    s = m_aa - m^T M_tt^-1 m.

    v, w: (n, 3, 3) [sample, leg, xyz]. Returns M_tt^-1 (six entries), g = M_tt^-1 m, 1/s and a_hat, each
    component (3, n) [leg, sample].
    """
    E, G = design.material.E, design.material.G
    C1a = arc_compliance(design.R, design.alpha1, design.a, E, G)
    C2a = arc_compliance(design.R, design.alpha2, design.a, E, G)
    assert not (np.any(C1a[_DECOUPLED]) or np.any(C2a[_DECOUPLED]))
    C1, C2 = C1a.tolist(), C2a.tolist()  # Python floats: a numpy scalar times an array costs more
    # component- and leg-major arrays (3 xyz, 3 legs, n): contiguous operands, none broadcast along a short
    # axis (numpy's inner loops would then run over 3 elements)
    vc = np.ascontiguousarray(v.transpose(2, 1, 0))  # no copy for the IK's own arrays
    wc = np.ascontiguousarray(w.transpose(2, 1, 0))
    x2: Vec = (vc[0], vc[1], vc[2])  # distal frame: x = v_i, z = (v_i x w_i)/|.| = a_hat, y = z x x
    a = unit(cross(x2, (wc[0], wc[1], wc[2])))
    y2 = cross(a, x2)
    X2, Y2 = _frame_terms(C2, x2, y2)
    c22 = C1[2][2] + C2[2][2]
    Mtt_p, mta_p, (a1x, a1y, a1z) = _proximal_share(design, C1, x2, a)
    Mtt: Sym = tuple(  # type: ignore[assignment]
        Mtt_p[k] + X2[i] * x2[j] + Y2[i] * y2[j] + (c22 if i == j else 0.0) for k, (i, j) in enumerate(SYM_INDEX)
    )
    mta = add(mta_p, add(scale(C2[0][5], x2), scale(C2[1][5], y2)))
    maa = C1[3][3] * a1x**2 + 2.0 * C1[3][4] * a1x * a1y + C1[4][4] * a1y**2 + C1[5][5] * a1z**2 + C2[5][5]
    if math.isfinite(settings.actuator_stiffness):
        maa = maa + a1x**2 / float(settings.actuator_stiffness)  # actuator spring about u_i (a_hat . u_i = a_1x)
    Ainv, _ = sym_inverse(Mtt)
    g = sym_apply(Ainv, mta)  # M_tt^-1 m
    s_inv = 1.0 / (maa - dot(mta, g))  # Schur complement^-1
    return Ainv, g, s_inv, a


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
    Ainv, g, s_inv, a = _leg_blocks(design, settings, v, w)
    K = np.empty((6, 6) + s_inv.shape)  # [row, column, leg, sample]
    sg = scale(s_inv, g)
    for k, (i, j) in enumerate(SYM_INDEX):
        K[i, j] = K[j, i] = Ainv[k] + sg[i] * g[j]
        K[3 + i, 3 + j] = K[3 + j, 3 + i] = s_inv * a[i] * a[j]
    for i in range(3):
        for j in range(3):
            K[i, 3 + j] = K[3 + j, i] = -sg[i] * a[j]
    return K.transpose(3, 2, 0, 1).copy()


def _summed_blocks(design: Design, settings: StiffnessSettings, v: Array, w: Array) -> tuple[Sym, Array, Sym]:
    """K = sum_i K_i (Eq. B.1) as its blocks: K_tt (six entries), K_tr (3, 3, n) and K_rr (six entries),
    each entry (n,), from the leg blocks of :func:`_leg_blocks` (one reduction over the legs)."""
    Ainv, g, s_inv, a = _leg_blocks(design, settings, v, w)
    sg = scale(s_inv, g)
    terms = np.empty((21,) + s_inv.shape)  # [entry, leg, sample]
    for k, (i, j) in enumerate(SYM_INDEX):
        np.add(Ainv[k], sg[i] * g[j], out=terms[k])
        np.multiply(s_inv * a[i], a[j], out=terms[15 + k])
    for i in range(3):
        for j in range(3):
            np.multiply(sg[i], a[j], out=terms[6 + 3 * i + j])
    S = terms[:, 0] + terms[:, 1] + terms[:, 2]  # over the legs
    return tuple(S[:6]), -S[6:15].reshape(3, 3, -1), tuple(S[15:])  # type: ignore[return-value]


def mechanism_stiffness(design: Design, settings: StiffnessSettings, v: Array, w: Array) -> Array:
    """K = sum_i K_i (Eq. B.1) from the IK axes v, w (n, 3, 3), summing the blocks of :func:`leg_stiffness`
    over the legs. (n, 6, 6), base frame, about O, [translation; rotation]."""
    Ktt, Ktr, Krr = _summed_blocks(design, settings, v, w)
    return _assemble(Ktt, Ktr, Krr)


def _assemble(Ktt: Sym, Ktr: Array, Krr: Sym) -> Array:
    """The (n, 6, 6) stiffness of its blocks (entries (n,))."""
    K = np.empty(Ktt[0].shape + (6, 6))
    for k, (i, j) in enumerate(SYM_INDEX):
        K[..., i, j] = K[..., j, i] = Ktt[k]
        K[..., 3 + i, 3 + j] = K[..., 3 + j, 3 + i] = Krr[k]
    K[..., :3, 3:] = np.moveaxis(Ktr, -1, 0)
    K[..., 3:, :3] = np.swapaxes(K[..., :3, 3:], -1, -2)
    return K


#: below this determinant of the diagonally scaled K_tt or rotational Schur complement S (1 for a diagonal
#: matrix, 0 for a singular one), :func:`moment_compliance` hands a point to :func:`solve_spd` (pivoted,
#: regularized); above it both are within 1e-12 relative of the exact inverse
#: (docs/performance.md, 'The kernels of the fourth session (2026-12-20)')
_CONDENSED_MIN_DET = 1e-3


def moment_compliance(design: Design, settings: StiffnessSettings, v: Array, w: Array) -> Array:
    """C_m = K^-1 [0; I] (Eq. 27), the twist [translation; rotation] per unit moment about O: (n, 6, 3).

    By block elimination of K = [[K_tt, K_tr], [K_tr^T, K_rr]] (Eq. B.1, :func:`mechanism_stiffness`):
    S = K_rr - K_tr^T K_tt^-1 K_tr (the rotational stiffness with the translation free), C_m = [-K_tt^-1
    K_tr S^-1; S^-1], with the 3 x 3 inverses by their adjugates. Where K_tt or S is poorly conditioned (a
    determinant below 1e-3 of the product of its diagonal, where the adjugates lose digits to the
    cancellation in S) or the result is not finite, the point goes to :func:`solve_spd` on the assembled K
    instead, so C_m is as accurate as the pivoted solve there and finite at a singularity.

    v, w: (n, 3, 3) axes from the inverse kinematics.
    """
    Ktt, Ktr, Krr = _summed_blocks(design, settings, v, w)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        Cm, ok = _condensed(Ktt, Ktr, Krr)
    if not ok.all():
        bad = ~ok
        rhs = np.zeros((int(bad.sum()), 6, 3))
        rhs[:, 3:, :] = np.eye(3)
        K = _assemble(tuple(e[bad] for e in Ktt), Ktr[..., bad], tuple(e[bad] for e in Krr))  # type: ignore[arg-type]
        Cm[bad] = solve_spd(K, rhs)
    return Cm


def _condensed(Ktt: Sym, Ktr: Array, Krr: Sym) -> tuple[Array, NDArray[np.bool_]]:
    """C_m of :func:`moment_compliance` by block elimination, (n, 6, 3), and where it is trusted, (n,)."""
    T, det_t = sym_inverse(Ktt)
    H = np.empty_like(Ktr)  # K_tt^-1 K_tr
    for j in range(3):
        H[:, j] = sym_apply(T, (Ktr[0, j], Ktr[1, j], Ktr[2, j]))
    S: Sym = tuple(  # type: ignore[assignment]
        Krr[k] - (Ktr[0, i] * H[0, j] + Ktr[1, i] * H[1, j] + Ktr[2, i] * H[2, j]) for k, (i, j) in enumerate(SYM_INDEX)
    )
    Y, det_s = sym_inverse(S)
    Cm = np.empty(Ktt[0].shape + (6, 3))
    for k, (i, j) in enumerate(SYM_INDEX):
        Cm[:, 3 + i, j] = Cm[:, 3 + j, i] = Y[k]
    for i in range(3):
        x = sym_apply(Y, (H[i, 0], H[i, 1], H[i, 2]))  # row i of -C_m's top: (H S^-1)[i, :]
        for j in range(3):
            Cm[:, i, j] = -x[j]
    ok = (det_t > _CONDENSED_MIN_DET * Ktt[0] * Ktt[3] * Ktt[5]) & (det_s > _CONDENSED_MIN_DET * S[0] * S[3] * S[5])
    ok &= np.isfinite(Cm).all(axis=(-2, -1))
    return Cm, np.asarray(ok, dtype=bool)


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
    Cm = np.abs(moment_compliance(design, settings, v, w))  # (n, 6, 3): K^-1 [0; I] (Eq. 27)
    per_point = worst_over_moments((Cm[..., 0], Cm[..., 1], Cm[..., 2]), settings)  # (n, 6)
    per_point = np.where(reachable[:, None], per_point, 0.0)
    worst = per_point.max(axis=0)
    k_t = first_peak(per_point[:, :3].max(axis=1))  # the first point of a tie (grid symmetry)
    k_r = first_peak(per_point[:, 3:].max(axis=1))
    return DeflectionResult(
        worst[:3], worst[3:], ori[k_t].copy(), ori[k_r].copy(), per_point, reachable, settings.moment_set
    )


def worst_over_moments(abs_columns: tuple[Array, Array, Array], settings: StiffnessSettings) -> Array:
    """The largest |Delta x_j| over the moment set (Eq. 28) from |C_m,jk|, the absolute compliance per unit
    moment about axis k (each the same shape): sum_k |C_m,jk| m_k,max over the box (``"box"``), max_k
    |C_m,jk| m_k,max one axis at a time (``"axes"``)."""
    m0, m1, m2 = (float(x) for x in settings.moment_box)
    d0, d1, d2 = abs_columns[0] * m0, abs_columns[1] * m1, abs_columns[2] * m2
    return d0 + d1 + d2 if settings.moment_set == "box" else np.maximum(np.maximum(d0, d1), d2)


def strength_constraints(
    design: Design, settings: StiffnessSettings, orientations_rad: ArrayLike
) -> tuple[float, float]:
    """Normalized strength constraints (Eq. 28): g5 = max translation / epsilon_p - 1,
    g6 = max rotation / epsilon_r - 1 (<= 0 feasible). Unreachable orientations are skipped (g3)."""
    res = worst_deflections(design, settings, orientations_rad, skip_unreachable=True)
    g5 = float(res.translation_m.max()) / settings.max_translation - 1.0
    g6 = float(res.rotation_rad.max()) / settings.max_rotation - 1.0
    return g5, g6
