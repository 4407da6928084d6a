"""Compliance of a curved link (paper Appendix B): a uniform circular-arc beam of square section, by
Castigliano's theorem over its elements.

Twists [translation; rotation], wrenches [force; moment], about the centre O (docs/model.md, 'Stiffness
model').
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..design import Design
from ..errors import ConfigError
from ..kinematics.ik import u_axes
from ..kinematics.vec import cross3

__all__ = [
    "TORSION_FACTOR",
    "SHEAR_FACTOR",
    "SectionProperties",
    "section_properties",
    "arc_compliance",
    "arc_stiffness",
    "rotate_compliance",
    "link_frames",
    "link_compliances",
]

Array = NDArray[np.float64]


#: Saint-Venant torsion constant of a square section, J = 0.1406 a^4 (docs/model.md, 'Stiffness model')
TORSION_FACTOR = 0.1406


#: shear form factor of a rectangular section in the complementary energy (1 / (5/6))
SHEAR_FACTOR = 1.2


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


def link_frames(u: Array, v: Array, w: Array) -> tuple[Array, Array]:
    """Local frames of the proximal (u_i -> v_i) and distal (v_i -> w_i) arcs, as rotation matrices.

    Proximal: x = u_i, z = (u_i x v_i)/|.|, y = z x x; distal: x = v_i, z = (v_i x w_i)/|.|, y = z x x. Each
    arc is clamped at R x and loaded at R (cos alpha x + sin alpha y) = R v_i (proximal), R w_i (distal), as
    :func:`arc_compliance` takes it.

    u: the actuated axes, (3, 3) [leg, xyz] (:func:`spm_pin.kinematics.u_axes`) or (n, 3, 3);
    v, w: (n, 3, 3) [sample, leg, xyz] -> two (n, 3, 3, 3) arrays [sample, leg, xyz, local axis].
    """
    u = np.broadcast_to(np.asarray(u, dtype=float), v.shape)

    def frame(x: Array, y_dir: Array) -> Array:
        z = _unit(cross3(x, y_dir))
        return np.stack([x, cross3(z, x), z], axis=-1)

    return frame(u, v), frame(v, w)


def link_compliances(design: Design, v: Array, w: Array) -> tuple[Array, Array]:
    """Proximal and distal link compliances at O in the base frame, (n, 3, 6, 6) each.

    C_L1 is the proximal arc from R u_i (clamped, on the actuator) to R v_i, with the design's actuated axes
    u_i (:func:`spm_pin.kinematics.u_axes`: -z for the coaxial SPM, Eq. 2 for the general one); C_L2 the
    distal arc from R v_i to R w_i. v, w: (n, 3, 3) axes from the inverse kinematics.
    """
    E, G = design.material.E, design.material.G
    C1 = arc_compliance(design.R, design.alpha1, design.a, E, G)
    C2 = arc_compliance(design.R, design.alpha2, design.a, E, G)
    F1, F2 = link_frames(u_axes(design), v, w)
    return rotate_compliance(C1, F1), rotate_compliance(C2, F2)
