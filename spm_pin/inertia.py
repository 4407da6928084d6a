"""Mass properties of the SPM bodies (paper Appendix A, Eq. 20) and the derived mass model (Sec. 5.2).

Body frames (docs/conventions.md, 'Body frames'), all with origin at O:
- platform: the columns of Q; COM at R cos(beta) on its z axis;
- distal link: e_x = bisector of v and w, e_z = v x w / |v x w|, e_y = e_z x e_x (the right-handed
  form of Eq. 16); COM at xbar_2 e_x;
- proximal body (the sliding unit of a coaxial SPM, the proximal link of a general one): e_x = h =
  (u + v)/|u + v|, e_z = u x v / |u x v|, e_y = e_z x e_x; the curved link lies in its x-y plane, from u
  (at -alpha1/2) to v (at +alpha1/2).
A curved link lies in the x-y plane of its frame, symmetric about e_x, from angle -alpha/2 to +alpha/2.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .design import BodyMass, Design
from .errors import ConfigError

__all__ = [
    "STUB_MASS",
    "STUB_INERTIA",
    "BodyInertia",
    "MassProperties",
    "arc_mass",
    "arc_com_distance",
    "arc_inertia_com",
    "arc_inertia_about_o",
    "arc_inertia_about_end_axis",
    "platform_plate",
    "mass_properties",
    "total_mass",
    "checked_tensor",
]

Array = NDArray[Any]

#: mass [kg] and isotropic inertia about O [kg m^2] of each stub body ``leg2_stub``, ``leg3_stub`` (the cut
#: ends of legs 2 and 3, welded to the platform; COM at O, so gravity does no work on them). Exactly
#: massless stubs leave the tree's joint-space inertia singular in the leg2_xi / leg3_xi rows (pin 4.1's
#: ``aba`` and ``constraintDynamics`` return NaN, and simulators such as Gazebo drop massless links);
#: 1e-10 kg m^2 changes closed-loop accelerations by about 3e-8 relative on design ID-I.
STUB_MASS: float = 1e-8
STUB_INERTIA: float = 1e-10


@dataclass(frozen=True)
class BodyInertia:
    """Mass, centre of mass and inertia of a body, in its body frame (origin O).

    Attributes:
        mass: [kg].
        com: (3,) centre of mass [m] in the body frame.
        inertia: (3, 3) inertia tensor about the COM [kg m^2] in the body frame.
    """

    mass: float
    com: Array
    inertia: Array

    def about_origin(self) -> Array:
        """Inertia tensor about O in the body frame (parallel-axis theorem, as Eqs. A.1, A.3) [kg m^2]."""
        c = self.com
        return self.inertia + self.mass * (float(c @ c) * np.eye(3) - np.outer(c, c))


@dataclass(frozen=True)
class MassProperties:
    """Mass properties of the three body types of a design (all legs are identical).

    Attributes:
        platform, distal: the bodies, in their body frames.
        slider: the proximal body (sliding unit of a coaxial SPM, proximal link of a general one), with the
            actuator's rotor inertia about u_i.
    """

    platform: BodyInertia
    distal: BodyInertia
    slider: BodyInertia

    @property
    def proximal(self) -> BodyInertia:
        """The proximal body (the same as :attr:`slider`)."""
        return self.slider

    @property
    def total(self) -> float:
        """m_spm = m_p + 3 m_l + 3 m_s (Eq. 20) [kg]: the moving mass (motors on the base do not count)."""
        return self.platform.mass + 3.0 * self.distal.mass + 3.0 * self.slider.mass


def arc_mass(density: float, a: float, R: float, alpha: float) -> float:
    """Mass [kg] of a curved link of square section a x a on mid-curve radius R and angle alpha [rad].

    The volume of a toroidal sector is exactly a^2 R alpha (Pappus).
    """
    return density * a * a * R * alpha


def _section_moments(R: float, a: float) -> tuple[float, float, float]:
    """Mass-weighted means over a square section a x a at mid radius R of a curved beam:
    <r> and <r^2> of the distance r from the bending axis, and <z^2> of the out-of-plane offset."""
    r1 = R + a * a / (12.0 * R)  # int (R+s)^2 ds / int (R+s) ds over s in [-a/2, a/2]
    r2 = R * R + a * a / 4.0  # int (R+s)^3 ds / int (R+s) ds
    z2 = a * a / 12.0
    return r1, r2, z2


def arc_com_distance(R: float, alpha: float, a: float = 0.0) -> float:
    """Distance xbar [m] of a curved link's COM from O along its bisector (Eq. A.2: (2R/alpha) sin(alpha/2)).

    With a > 0, the exact value for the square section, (R + a^2/(12 R)) (2/alpha) sin(alpha/2).
    """
    r1, _, _ = _section_moments(R, a)
    return r1 * 2.0 / alpha * math.sin(alpha / 2.0)


def arc_inertia_com(mass: float, R: float, alpha: float, a: float = 0.0) -> Array:
    """Principal inertia [kg m^2] (Ixx, Iyy, Izz) of a curved link about its COM, frame of the module doc.

    Thin arc (a = 0): Ixx = m R^2 (1 - sin(alpha)/alpha)/2 (A.4a), Iyy = m R^2 (1 + sin(alpha)/alpha)/2
    - m xbar^2 (A.4b), Izz = m R^2 - m xbar^2 = Ixx + Iyy. The paper's A.4c prints half of Izz
    (erratum: docs/model.md, 'Errata in the paper'). a > 0 adds the exact terms of the square section.
    """
    r1, r2, z2 = _section_moments(R, a)
    sinc = math.sin(alpha) / alpha
    xbar = arc_com_distance(R, alpha, a)
    x2 = r2 * (1.0 + sinc) / 2.0  # <x^2>
    y2 = r2 * (1.0 - sinc) / 2.0  # <y^2>
    del r1
    return mass * np.array([y2 + z2, x2 - xbar * xbar + z2, x2 - xbar * xbar + y2])


def arc_inertia_about_o(mass: float, R: float, alpha: float, a: float = 0.0) -> Array:
    """Principal inertia [kg m^2] of a curved link about O in its frame (Eq. A.3)."""
    xbar = arc_com_distance(R, alpha, a)
    return arc_inertia_com(mass, R, alpha, a) + mass * xbar * xbar * np.array([0.0, 1.0, 1.0])


def arc_inertia_about_end_axis(mass: float, R: float, alpha: float) -> float:
    """Moment of inertia [kg m^2] of a thin arc about the axis from O through one of its ends.

    A point at angle phi from the end lies R sin(phi) from that axis, so
    I = (m / alpha) R^2 int_0^alpha sin^2 = m R^2 (1/2 - sin(2 alpha)/(4 alpha)).
    The paper's Eq. A.5 adds a term m (xbar sin(alpha/2))^2 to this integral, which is already the
    whole moment about the axis (a second erratum; tests check this against numerical integration).
    """
    return mass * R * R * (0.5 - math.sin(2.0 * alpha) / (4.0 * alpha))


def platform_plate(design: Design) -> BodyInertia:
    """Equilateral triangular steel plate of circumradius R sin(beta) and the model's thickness,
    its plane at R cos(beta) along the platform z axis (docs/model.md, 'Derived model')."""
    r = design.R * math.sin(design.beta)
    t = design.mass.platform_thickness
    m = design.material.density * (3.0 * math.sqrt(3.0) / 4.0) * r * r * t
    i_plane = m * r * r / 8.0 + m * t * t / 12.0  # side s = r sqrt(3): m s^2 / 24
    i_polar = m * r * r / 4.0
    return BodyInertia(m, np.array([0.0, 0.0, design.R * math.cos(design.beta)]), np.diag([i_plane, i_plane, i_polar]))


def _explicit(body: BodyMass, com: Array, fallback: Array) -> BodyInertia:
    """A body given by the user: its COM (or ``com``) and its tensor (or the principal ``fallback``)."""
    inertia = np.array(body.tensor) if body.inertia is not None else np.diag(fallback)
    c = np.asarray(body.com, dtype=float) if body.com is not None else com
    return BodyInertia(body.mass, c, inertia)


def _with_rotor(body: BodyInertia, design: Design) -> BodyInertia:
    """The proximal body with the reflected rotor inertia J about u_i added (J u u^T; u_i in the body frame
    is (cos(alpha1/2), -sin(alpha1/2), 0)). The rotor adds inertia, not mass: the body's COM and the
    parallel-axis terms stay as they are."""
    J = design.mass.rotor_inertia
    if J == 0.0:
        return body
    u_b = np.array([math.cos(design.alpha1 / 2.0), -math.sin(design.alpha1 / 2.0), 0.0])
    return BodyInertia(body.mass, body.com, body.inertia + J * np.outer(u_b, u_b))


#: the last design's mass properties: an evaluation asks for them twice (the mass, Eq. 20, and the Pinocchio
#: model's inertias); matched by identity (a Design is frozen), so never a stale result
_LAST: list[tuple[Design, MassProperties]] = []


def mass_properties(design: Design) -> MassProperties:
    """The bodies' mass properties of a design, from its explicit values or the derived model.

    Derived model (paper Sec. 5.2; docs/model.md, 'Derived model'): steel distal links of square section a;
    for a coaxial SPM the sliding unit lumped at R v_i (or ``sliding_unit.radius`` along v_i) with an
    isotropic inertia of the given radius of gyration, for a general SPM a steel proximal link of section a
    (its motor sits on the base); triangular plate platform (:func:`platform_plate`).
    Explicit model (e.g. paper Table 2, or a CAD model): the given masses, COMs and inertia tensors; a body
    given without inertia is a thin circular arc (links) of radius R or the scaled plate (platform), and
    without a COM it sits where the derived model puts it.
    The rotor inertia ``mass.rotor_inertia`` is added to the proximal body about u_i in both cases.
    The arrays of the result are shared with later calls for the same design object: do not modify them.
    """
    last = _LAST[0] if _LAST else None
    if last is not None and last[0] is design:
        return last[1]
    mp = _mass_properties(design)
    _LAST[:] = [(design, mp)]
    return mp


def _mass_properties(design: Design) -> MassProperties:
    R, a1, a2 = design.R, design.alpha1, design.alpha2
    mm = design.mass
    if mm.is_explicit:
        assert mm.platform is not None and mm.distal is not None and mm.proximal is not None
        if mm.platform.inertia is None:
            plate = platform_plate(design)
            ip = np.diag(plate.inertia) * (mm.platform.mass / plate.mass)
        else:
            ip = np.diag(np.array(mm.platform.tensor))
        platform = _explicit(mm.platform, np.array([0.0, 0.0, R * math.cos(design.beta)]), ip)
        distal = _explicit(
            mm.distal, np.array([arc_com_distance(R, a2), 0.0, 0.0]), arc_inertia_com(mm.distal.mass, R, a2)
        )
        slider = _explicit(
            mm.proximal, np.array([arc_com_distance(R, a1), 0.0, 0.0]), arc_inertia_com(mm.proximal.mass, R, a1)
        )
        return MassProperties(platform, distal, _with_rotor(slider, design))
    m_l = arc_mass(design.material.density, design.a, R, a2)
    distal = BodyInertia(
        m_l, np.array([arc_com_distance(R, a2, design.a), 0.0, 0.0]), np.diag(arc_inertia_com(m_l, R, a2, design.a))
    )
    if design.is_coaxial:
        su = mm.sliding_unit
        rad = R if su.radius is None else su.radius
        # v_i = cos(alpha1/2) e_x + sin(alpha1/2) e_y in the sliding unit's frame
        slider = BodyInertia(
            su.mass,
            rad * np.array([math.cos(a1 / 2.0), math.sin(a1 / 2.0), 0.0]),
            su.mass * su.gyration_radius**2 * np.eye(3),
        )
    else:
        m_p = arc_mass(design.material.density, design.a, R, a1)
        slider = BodyInertia(
            m_p,
            np.array([arc_com_distance(R, a1, design.a), 0.0, 0.0]),
            np.diag(arc_inertia_com(m_p, R, a1, design.a)),
        )
    return MassProperties(platform_plate(design), distal, _with_rotor(slider, design))


def total_mass(design: Design) -> float:
    """m_spm = m_p + 3 m_l + 3 m_s (Eq. 20) [kg]."""
    return mass_properties(design).total


def checked_tensor(where: str, inertia: Array) -> Array:
    """``inertia`` as a finite, symmetric, positive definite (3, 3) tensor [kg m^2] (raises
    :class:`~spm_pin.errors.ConfigError` naming ``mass.<where>.inertia`` otherwise)."""
    tensor = np.asarray(inertia, dtype=float)
    if tensor.shape != (3, 3) or not np.all(np.isfinite(tensor)):
        raise ConfigError(f"mass.{where}.inertia", "must be a finite 3 x 3 tensor")
    if not np.allclose(tensor, tensor.T, rtol=1e-12, atol=1e-15):
        raise ConfigError(f"mass.{where}.inertia", "must be symmetric")
    eig = np.linalg.eigvalsh(tensor)
    if eig[0] <= 0.0:
        raise ConfigError(f"mass.{where}.inertia", f"must be positive definite, principal moments {eig.tolist()}")
    return tensor
