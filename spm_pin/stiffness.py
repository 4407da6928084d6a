"""Cartesian stiffness of the SPM (paper Sec. 4.3.3, Appendix B): curved-beam links, VJM legs, deflections.

Conventions (public API): twists are ``[translation; rotation]`` and wrenches ``[force; moment]``, in the
base frame, about the centre O of the sphere (the origin, where every joint axis meets). The paper writes
its screws ``[rotation; translation]`` (Eq. B.4); the conversion is a swap of the two 3-blocks.

Link model (DESIGN.md section 4). A link is a uniform circular-arc beam of mid-curve radius R and arc angle
alpha, square section a x a: A = a^2, I = a^4 / 12 about both principal axes, Saint-Venant torsion constant
J = 0.1406 a^4, shear form factor kappa = 6/5, moduli E, G. In its *local frame* the arc lies in the x-y
plane, centred on the origin (which is O), from the clamped end R e_x (angle 0) to the loaded end
R [cos alpha, sin alpha, 0]. The compliance C (6 x 6) maps a wrench ``[F; M_O]`` applied to the loaded end
(M_O its moment about O) to the twist ``[d_O; phi]`` of the loaded end relative to the clamped one (d_O the
displacement of the end body's point at O), by Castigliano / unit load over the arc's elements (see
:func:`arc_compliance`). Because the reference point is O for every link, a link's compliance in the base
frame is a pure rotation of the local one: C_base = diag(R_l, R_l) C diag(R_l, R_l)^T.

Leg (virtual-joint method, Eqs. B.1-B.5). The springs of a leg are in series and carry the same wrench,
so at O the leg compliance is the sum C_leg = C_act + C_L1 + C_L2 (C_act = s_A s_A^T / K_act, s_A = [0; u]).
The passive revolutes about v_i (at B) and w_i (at C) pass through O: their twists are [0; v_i], [0; w_i].
The top-left block of [[C_leg, J_q], [J_q^T, 0]]^-1 (Eq. B.2) equals N (N^T C_leg N)^-1 N^T with N (6 x 4)
a basis of the wrenches that do no work on the passive twists: [f; m] with m parallel to
a_i = v_i x w_i (both forms are compared in ``tests/test_stiffness.py``, also against the paper's 13-spring
form). K = sum of the three legs (Eq. B.1). Deflections Delta x = K^-1 [0; m] (Eq. 27).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .config import check_keys, get_float, get_str, get_vector
from .design import Design
from .errors import ConfigError, UnreachableError
from .kinematics import U_AXES, inverse_kinematics, orientation_matrix

__all__ = [
    "TORSION_FACTOR",
    "SHEAR_FACTOR",
    "MOMENT_SETS",
    "SectionProperties",
    "section_properties",
    "arc_compliance",
    "arc_stiffness",
    "rotate_compliance",
    "link_frames",
    "link_compliances",
    "leg_stiffness",
    "StiffnessSettings",
    "cartesian_stiffness",
    "cartesian_compliance",
    "DeflectionResult",
    "worst_deflections",
    "strength_constraints",
]

Array = NDArray[np.float64]

#: Saint-Venant torsion constant of a square section, J = 0.1406 a^4 (DESIGN.md section 4)
TORSION_FACTOR = 0.1406
#: shear form factor of a rectangular section in the complementary energy (1 / (5/6))
SHEAR_FACTOR = 1.2
#: readings of "within the range" of Eq. 28
MOMENT_SETS = ("box", "axes")
#: relative regularization of a (diagonally scaled) singular Cartesian stiffness
_SINGULAR_JITTER = 1e-14


# --------------------------------------------------------------------------------------------- links
@dataclass(frozen=True)
class SectionProperties:
    """Square cross-section of side a.

    Attributes:
        A: area a^2 [m^2].
        I: second moment about either principal axis a^4 / 12 [m^4].
        J: Saint-Venant torsion constant 0.1406 a^4 [m^4].
    """

    A: float
    I: float
    J: float


def section_properties(a: float) -> SectionProperties:
    """Section properties of a square a x a [m]."""
    if not (math.isfinite(a) and a > 0.0):
        raise ConfigError("design.a", f"must be a finite number > 0, got {a!r}")
    return SectionProperties(a * a, a**4 / 12.0, TORSION_FACTOR * a**4)


def arc_compliance(
    R: float,
    alpha: float,
    a: float,
    E: float,
    G: float,
    *,
    axial_shear: bool = True,
    shear_factor: float = SHEAR_FACTOR,
) -> Array:
    """6 x 6 compliance of a clamped circular-arc beam, local frame, reference point O (the arc centre).

    Frame: arc in the x-y plane, centre at the origin O, clamped at angle 0 (point R e_x), loaded at angle
    alpha. Input: wrench [Fx, Fy, Fz, Mx, My, Mz] on the free end, moment about O. Output: twist
    [dx, dy, dz, phix, phiy, phiz] of the free end, translation of its point at O.

    Derivation (unit load / Castigliano). At the section at angle s, p = R n, n = [c, s, 0],
    t = [-s, c, 0] (tangent), b = e_z; the part beyond s carries the applied wrench, i.e. a force F and a
    moment M_p = M_O - p x F about p. With n x t = e_z, the resultants are
        N = F.t = -s Fx + c Fy,  V_n = F.n = c Fx + s Fy,  V_b = Fz,
        T = M_p.t = -s Mx + c My + R Fz,  M_n = M_p.n = c Mx + s My,  M_b = M_p.b = Mz + R s Fx - R c Fy,
    and the complementary energy is U = (1/2) int_0^alpha [N^2/EA + kappa (V_n^2 + V_b^2)/GA + T^2/GJ
    + (M_n^2 + M_b^2)/EI] R ds; C = d^2 U / dW^2. The integrals are closed form (below). The in-plane
    group (Fx, Fy, Mz) and the out-of-plane group (Fz, Mx, My) decouple.

    Args:
        R: mid-curve radius [m]; alpha: arc angle [rad] in (0, 2 pi); a: section side [m];
        E, G: Young's and shear moduli [Pa].
        axial_shear: include the axial and transverse-shear energy (default); False gives the
            bending + torsion (Euler-Bernoulli) compliance.
        shear_factor: kappa, 6/5 for a rectangle.

    Returns:
        (6, 6) symmetric positive-definite compliance [m/N, 1/N, 1/(N m) blocks].
    """
    for name, val in (("R", R), ("alpha", alpha), ("E", E), ("G", G)):
        if not (math.isfinite(val) and val > 0.0):
            raise ConfigError(f"stiffness.{name}", f"must be a finite number > 0, got {val!r}")
    sec = section_properties(a)
    aN = 1.0 / (E * sec.A) if axial_shear else 0.0  # axial
    aV = shear_factor / (G * sec.A) if axial_shear else 0.0  # transverse shear
    aT = 1.0 / (G * sec.J)  # torsion
    aB = 1.0 / (E * sec.I)  # bending (both axes)
    sa, ca = math.sin(alpha), math.cos(alpha)
    i1 = alpha  # int ds
    ic = sa  # int cos
    is_ = 1.0 - ca  # int sin
    icc = alpha / 2.0 + math.sin(2.0 * alpha) / 4.0  # int cos^2
    iss = alpha / 2.0 - math.sin(2.0 * alpha) / 4.0  # int sin^2
    ics = sa * sa / 2.0  # int sin cos
    R2 = R * R
    C = np.zeros((6, 6))
    # in-plane: Fx (0), Fy (1), Mz (5)
    C[0, 0] = R * (aN * iss + aV * icc + aB * R2 * iss)
    C[1, 1] = R * (aN * icc + aV * iss + aB * R2 * icc)
    C[0, 1] = C[1, 0] = R * (-aN * ics + aV * ics - aB * R2 * ics)
    C[0, 5] = C[5, 0] = R2 * aB * is_
    C[1, 5] = C[5, 1] = -R2 * aB * ic
    C[5, 5] = R * aB * i1
    # out-of-plane: Fz (2), Mx (3), My (4)
    C[2, 2] = R * (aV * i1 + aT * R2 * i1)
    C[2, 3] = C[3, 2] = -R2 * aT * is_
    C[2, 4] = C[4, 2] = R2 * aT * ic
    C[3, 3] = R * (aT * iss + aB * icc)
    C[4, 4] = R * (aT * icc + aB * iss)
    C[3, 4] = C[4, 3] = R * (aB - aT) * ics
    return C


def arc_stiffness(R: float, alpha: float, a: float, E: float, G: float, **kwargs: Any) -> Array:
    """Inverse of :func:`arc_compliance` (same frame, reference point O). (6, 6)."""
    K: Array = np.linalg.inv(arc_compliance(R, alpha, a, E, G, **kwargs)).astype(np.float64)
    return K


def rotate_compliance(C_local: Array, rot: Array) -> Array:
    """diag(rot, rot) C diag(rot, rot)^T: a 6 x 6 compliance or stiffness about O into another frame.

    C_local: (6, 6) or (..., 6, 6); rot: (..., 3, 3), columns = local axes in the new frame -> (..., 6, 6).
    """
    R6 = np.zeros(rot.shape[:-2] + (6, 6))
    R6[..., :3, :3] = rot
    R6[..., 3:, 3:] = rot
    return R6 @ C_local @ np.swapaxes(R6, -1, -2)


def _unit(x: Array) -> Array:
    nrm = np.linalg.norm(x, axis=-1, keepdims=True)
    return x / np.where(nrm > 0.0, nrm, 1.0)


def link_frames(v: Array, w: Array) -> tuple[Array, Array]:
    """Local frames of the proximal (u_i -> v_i) and distal (v_i -> w_i) arcs, as rotation matrices.

    Proximal: x = u_i, z = (u_i x v_i)/|.|, y = z x x; distal: x = v_i, z = (v_i x w_i)/|.|, y = z x x.
    v, w: (n, 3, 3) [sample, leg, xyz] -> two (n, 3, 3, 3) arrays [sample, leg, xyz, local axis].
    """
    u = np.broadcast_to(U_AXES, v.shape)

    def frame(x: Array, y_dir: Array) -> Array:
        z = _unit(np.cross(x, y_dir))
        return np.stack([x, np.cross(z, x), z], axis=-1)

    return frame(u, v), frame(v, w)


def link_compliances(design: Design, v: Array, w: Array) -> tuple[Array, Array]:
    """Proximal and distal link compliances at O in the base frame, (n, 3, 6, 6) each.

    Returns M_tt^-1 (n, 3, 3, 3), g = M_tt^-1 m (n, 3, 3), 1/s (n, 3), a_hat (n, 3, 3).
    """
    E, G = design.material.E, design.material.G
    C1 = arc_compliance(design.R, design.alpha1, design.a, E, G)
    C2 = arc_compliance(design.R, design.alpha2, design.a, E, G)
    F1, F2 = link_frames(v, w)
    return rotate_compliance(C1, F1), rotate_compliance(C2, F2)


# --------------------------------------------------------------------------------------------- settings
@dataclass(frozen=True)
class StiffnessSettings:
    """Stiffness and strength-constraint settings (paper Sec. 5.2; DESIGN.md section 4).

    Attributes:
        actuator_stiffness: K_act [N m/rad], > 0; ``math.inf`` for rigid actuators.
        moment_box: (mx, my, mz) [N m], > 0: the moment range m = [+-mx, +-my, +-mz] of Eq. 27.
        moment_set: ``"box"`` (worst corner of the box) or ``"axes"`` (one axis at a time).
        max_translation: epsilon_p [m] of Eq. 28a.
        max_rotation: epsilon_r [rad] of Eq. 28b.
    """

    actuator_stiffness: float = 1e6
    moment_box: tuple[float, float, float] = (10.0, 10.0, 10.0)
    moment_set: str = "box"
    max_translation: float = 1e-3
    max_rotation: float = 0.0349

    def __post_init__(self) -> None:
        k = float(self.actuator_stiffness)
        if math.isnan(k) or k <= 0.0:
            raise ConfigError("stiffness.actuator_stiffness", f"must be > 0 (or inf), got {k!r}")
        box = tuple(float(m) for m in self.moment_box)
        if len(box) != 3 or not all(math.isfinite(m) and m > 0.0 for m in box):
            raise ConfigError("stiffness.moment_box", f"needs 3 finite values > 0, got {list(box)}")
        object.__setattr__(self, "moment_box", box)
        if self.moment_set not in MOMENT_SETS:
            raise ConfigError("stiffness.moment_set", f"must be one of 'box', 'axes', got {self.moment_set!r}")
        for name in ("max_translation", "max_rotation"):
            val = float(getattr(self, name))
            if not (math.isfinite(val) and val > 0.0):
                raise ConfigError(f"stiffness.{name}", f"must be a finite number > 0, got {val!r}")

    @classmethod
    def from_table(cls, table: Mapping[str, Any], where: str = "stiffness") -> StiffnessSettings:
        """Parse a TOML [stiffness] table.

        Keys: ``E``, ``G`` (the design's material, read by :func:`spm_pin.config.design_from_table`; only
        checked here), ``actuator_stiffness`` (number or ``"inf"``), ``moment_box`` (3 numbers > 0),
        ``moment_set`` (``"box"`` | ``"axes"``), ``max_translation`` [m], ``max_rotation`` [rad].
        Unknown keys raise :class:`ConfigError`.
        """
        d = cls()
        check_keys(
            table,
            ("E", "G", "actuator_stiffness", "moment_box", "moment_set", "max_translation", "max_rotation"),
            where,
        )
        for key in ("E", "G"):
            if key in table:
                get_float(table, key, where, lo=0.0, lo_open=True)
        return cls(
            actuator_stiffness=get_float(
                table, "actuator_stiffness", where, d.actuator_stiffness, lo=0.0, lo_open=True, allow_inf=True
            ),
            moment_box=get_vector(table, "moment_box", where, 3, d.moment_box, lo=0.0, lo_open=True),  # type: ignore[arg-type]
            moment_set=get_str(table, "moment_set", where, d.moment_set, choices=MOMENT_SETS),
            max_translation=get_float(table, "max_translation", where, d.max_translation, lo=0.0, lo_open=True),
            max_rotation=get_float(table, "max_rotation", where, d.max_rotation, lo=0.0, lo_open=True),
        )


# --------------------------------------------------------------------------------------------- legs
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


def _leg_blocks(design: Design, settings: StiffnessSettings, v: Array, w: Array) -> tuple[Array, Array, Array, Array]:
    """Reduced leg compliance M = N^T C_leg N of :func:`leg_stiffness`, inverted blockwise.

    Only the 4 x 4 M = N^T C_leg N = [[M_tt, m_ta], [m_ta^T, m_aa]] is formed. With the local
    frames of :func:`link_frames`, R_2^T a_hat = e_z for the distal link, so its share is
    [R_2 C_tt R_2^T, R_2 C_tr e_z, (C_rr)_zz]. M is inverted by its Schur complement s = m_aa - m^T M_tt^-1 m.

    Returns M_tt^-1 (n, 3, 3, 3), g = M_tt^-1 m (n, 3, 3), 1/s (n, 3), a_hat (n, 3, 3).
    """
    E, G = design.material.E, design.material.G
    C1 = arc_compliance(design.R, design.alpha1, design.a, E, G)
    C2 = arc_compliance(design.R, design.alpha2, design.a, E, G)
    F1, F2 = link_frames(v, w)  # (n, 3, 3, 3)
    a_hat = F2[..., 2]  # (v x w)/|v x w|, (n, 3, 3)
    a1 = np.einsum("nlji,nlj->nli", F1, a_hat)  # a_hat in the proximal frame
    F1T, F2T = np.swapaxes(F1, -1, -2), np.swapaxes(F2, -1, -2)
    Mtt = F1 @ C1[:3, :3] @ F1T + F2 @ C2[:3, :3] @ F2T
    mta = np.einsum("nlij,jk,nlk->nli", F1, C1[:3, 3:], a1) + np.einsum("nlij,j->nli", F2, C2[:3, 5])
    maa = np.einsum("nli,ij,nlj->nl", a1, C1[3:, 3:], a1) + C2[5, 5]
    if math.isfinite(settings.actuator_stiffness):
        maa = maa + (a_hat @ U_AXES[0]) ** 2 / settings.actuator_stiffness  # actuator spring about u_i
    Ainv = _inv3_sym(Mtt)
    g = np.einsum("nlij,nlj->nli", Ainv, mta)  # M_tt^-1 m
    s_inv = 1.0 / (maa - np.einsum("nli,nli->nl", mta, g))  # Schur complement^-1, (n, 3)
    return Ainv, g, s_inv, a_hat


def leg_stiffness(design: Design, settings: StiffnessSettings, v: Array, w: Array) -> Array:
    """Cartesian stiffness of each leg at O, base frame, [translation; rotation]. (n, 3, 6, 6).

    C_leg = s_A s_A^T / K_act + C_L1 + C_L2 (springs in series, all about O: the sum of
    J_theta K_theta^-1 J_theta^T of Eq. B.2 over the 13 virtual springs of Eqs. B.3a-B.5), then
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


def _mechanism_stiffness(design: Design, settings: StiffnessSettings, v: Array, w: Array) -> Array:
    """K = sum_i K_i (Eq. B.1), summing the blocks of :func:`leg_stiffness` over the legs. (n, 6, 6)."""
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
    if check_reachable and not np.all(ik.reachable):
        k = int(np.argmin(ik.reachable))
        leg = int(np.argmax(ik.excess[k] > 0.0))
        raise UnreachableError(np.degrees(ori[k]), leg + 1, float(ik.excess[k, leg]))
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
    return _mechanism_stiffness(design, settings, v, w)


def _solve_spd(K: Array, rhs: Array) -> Array:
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
    return _solve_spd(K, np.broadcast_to(np.eye(6), K.shape).copy())


# --------------------------------------------------------------------------------------------- deflections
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
    K = _mechanism_stiffness(design, settings, v, w)
    rhs = np.zeros(K.shape[:-2] + (6, 3))
    rhs[..., 3:, :] = np.eye(3)
    Cm = np.abs(_solve_spd(K, rhs))  # (n, 6, 3): K^-1 [0; I] (Eq. 27)
    m = np.asarray(settings.moment_box)
    weighted = Cm * m
    per_point = weighted.sum(axis=-1) if settings.moment_set == "box" else weighted.max(axis=-1)
    per_point = np.where(reachable[:, None], per_point, 0.0)
    worst = per_point.max(axis=0)
    k_t = int(np.argmax(per_point[:, :3].max(axis=1)))
    k_r = int(np.argmax(per_point[:, 3:].max(axis=1)))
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
