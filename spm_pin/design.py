"""Design of an SPM, coaxial (unlimited roll, gamma = 0) or general: geometry, working mode, material, masses.

Angles are stored in radians and lengths in metres; files and the CLI use degrees (see
:func:`Design.from_degrees`). All mass properties are resolved into :class:`BodyMass` values
(mass, centre of mass and inertia about it, in the body frames of docs/conventions.md, 'Body frames') by
:func:`spm_pin.inertia.mass_properties`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field, replace

from .errors import ConfigError

__all__ = ["ARCHITECTURES", "Material", "BodyMass", "SlidingUnit", "MassModel", "Design"]

#: the two architectures of docs/conventions.md, 'Architectures'
ARCHITECTURES = ("coaxial", "general")


def _check_positive(name: str, value: float) -> float:
    value = float(value)
    if not math.isfinite(value) or value <= 0.0:
        raise ConfigError(name, f"must be a finite number > 0, got {value!r}")
    return value


def _check_angle(name: str, value_rad: float, lo_deg: float = 0.0, hi_deg: float = 180.0) -> float:
    value_rad = float(value_rad)
    deg = math.degrees(value_rad)
    if not math.isfinite(value_rad) or not (lo_deg < deg < hi_deg):
        raise ConfigError(name, f"must lie in ({lo_deg:g}, {hi_deg:g}) deg, got {deg:.6g} deg")
    return value_rad


@dataclass(frozen=True)
class Material:
    """Isotropic link material.

    Attributes:
        density: [kg/m^3] (steel 7850).
        E: Young's modulus [Pa] (steel 210 GPa).
        G: shear modulus [Pa] (steel 81 GPa).
    """

    density: float = 7850.0
    E: float = 210e9
    G: float = 81e9

    def __post_init__(self) -> None:
        _check_positive("material.density", self.density)
        _check_positive("stiffness.E", self.E)
        _check_positive("stiffness.G", self.G)


@dataclass(frozen=True)
class BodyMass:
    """Explicit mass properties of one body, as a CAD tool gives them.

    Attributes:
        mass: [kg], > 0.
        inertia: about the COM in the body frame (docs/conventions.md, 'Body frames') [kg m^2]: the three
            principal moments (Ixx, Iyy, Izz), or the six values (Ixx, Iyy, Izz, Ixy, Ixz, Iyz) with the
            products as the tensor's entries (as URDF writes them, I_xy = -integral of x y dm), or ``None``
            to derive it from the body's geometry (a thin arc for a link).
        com: (x, y, z) centre of mass [m] in the body frame, or ``None`` for the derived position (on the
            platform axis at R cos(beta); on a link's bisector at its arc's centroid).
    """

    mass: float
    inertia: tuple[float, ...] | None = None
    com: tuple[float, float, float] | None = None

    def __post_init__(self) -> None:
        _check_positive("mass", self.mass)
        if self.inertia is not None:
            vals = tuple(float(x) for x in self.inertia)
            if len(vals) not in (3, 6):
                raise ConfigError(
                    "mass.inertia", f"needs 3 values [Ixx, Iyy, Izz] or 6 [.., Ixy, Ixz, Iyz], got {len(vals)}"
                )
            if not all(math.isfinite(x) for x in vals):
                raise ConfigError("mass.inertia", f"must be finite, got {list(vals)}")
            for k, val in zip("xyz", vals[:3], strict=True):
                _check_positive(f"mass.inertia.I{k}{k}", val)
            eig = sorted(_eigvals_sym3(self.tensor))
            if eig[0] <= 0.0 or eig[2] > eig[0] + eig[1] * (1.0 + 1e-9):
                raise ConfigError(
                    "mass.inertia",
                    f"is not the inertia of a body: principal moments {[round(e, 12) for e in eig]} must be > 0 and "
                    "each at most the sum of the other two",
                )
            object.__setattr__(self, "inertia", vals)
        if self.com is not None:
            com = tuple(float(x) for x in self.com)
            if len(com) != 3 or not all(math.isfinite(x) for x in com):
                raise ConfigError("mass.com", f"needs 3 finite values [x, y, z] in metres, got {list(self.com)}")
            object.__setattr__(self, "com", com)

    @property
    def tensor(self) -> tuple[tuple[float, float, float], ...]:
        """The inertia tensor about the COM (3 x 3 nested tuples) [kg m^2]; requires ``inertia``."""
        assert self.inertia is not None
        v = tuple(float(x) for x in self.inertia)
        ixx, iyy, izz = v[:3]
        ixy, ixz, iyz = v[3:] if len(v) == 6 else (0.0, 0.0, 0.0)
        return ((ixx, ixy, ixz), (ixy, iyy, iyz), (ixz, iyz, izz))


def _eigvals_sym3(m: tuple[tuple[float, float, float], ...]) -> list[float]:
    """Eigenvalues of a symmetric 3 x 3 matrix (closed form; no numpy in this module)."""
    a, b, c = m[0][0], m[1][1], m[2][2]
    d, e, f = m[0][1], m[0][2], m[1][2]
    p1 = d * d + e * e + f * f
    if p1 == 0.0:
        return [a, b, c]
    q = (a + b + c) / 3.0
    p2 = (a - q) ** 2 + (b - q) ** 2 + (c - q) ** 2 + 2.0 * p1
    p = math.sqrt(p2 / 6.0)
    B = [[(m[i][j] - (q if i == j else 0.0)) / p for j in range(3)] for i in range(3)]
    det_b = (
        B[0][0] * (B[1][1] * B[2][2] - B[1][2] * B[2][1])
        - B[0][1] * (B[1][0] * B[2][2] - B[1][2] * B[2][0])
        + B[0][2] * (B[1][0] * B[2][1] - B[1][1] * B[2][0])
    )
    r = max(-1.0, min(1.0, det_b / 2.0))
    phi = math.acos(r) / 3.0
    e1 = q + 2.0 * p * math.cos(phi)
    e3 = q + 2.0 * p * math.cos(phi + 2.0 * math.pi / 3.0)
    return [e1, 3.0 * q - e1 - e3, e3]


@dataclass(frozen=True)
class SlidingUnit:
    """Lumped sliding unit (actuator, gearhead, pinion, proximal link) of the derived mass model.

    Attributes:
        mass: [kg] (paper Sec. 5.2: 2.1 kg).
        radius: distance of its COM from O [m]; ``None`` puts it at the intermediate joint point R v_i.
        gyration_radius: radius of gyration [m] of its (isotropic) inertia about its COM; the paper
            gives none, 0.02 m is a motor-gearhead-sized default.
    """

    mass: float = 2.1
    radius: float | None = None
    gyration_radius: float = 0.02

    def __post_init__(self) -> None:
        _check_positive("mass.sliding_unit.mass", self.mass)
        if self.radius is not None:
            _check_positive("mass.sliding_unit.radius", self.radius)
        _check_positive("mass.sliding_unit.gyration_radius", self.gyration_radius)


@dataclass(frozen=True)
class MassModel:
    """How the bodies' mass properties are obtained.

    Without explicit bodies (the optimization's model, paper Sec. 5.2): steel links of square section a
    (the distal links; in the general architecture the proximal links too), a lumped sliding unit (coaxial
    architecture), an equilateral triangular steel platform plate of circumradius R sin(beta) and thickness
    ``platform_thickness``. With explicit bodies (e.g. paper Table 2, or a CAD model), those values are used.

    Attributes:
        platform_thickness: [m], default 0.006 (reproduces the Table 5 masses).
        sliding_unit: the lumped sliding unit of the coaxial architecture's derived model.
        platform, distal, proximal: explicit mass properties (all three or none).
        rotor_inertia: inertia about u_i added to each actuated body [kg m^2], reflected through the gear:
            J_rotor N^2 for a gear ratio N (docs/model.md, 'Rotor inertia'); default 0.
    """

    platform_thickness: float = 0.006
    sliding_unit: SlidingUnit = field(default_factory=SlidingUnit)
    platform: BodyMass | None = None
    distal: BodyMass | None = None
    proximal: BodyMass | None = None
    rotor_inertia: float = 0.0

    def __post_init__(self) -> None:
        _check_positive("mass.platform_thickness", self.platform_thickness)
        if not (math.isfinite(self.rotor_inertia) and self.rotor_inertia >= 0.0):
            raise ConfigError(
                "mass.rotor_inertia", f"must be a finite number >= 0 [kg m^2], got {self.rotor_inertia!r}"
            )
        given = [self.platform is not None, self.distal is not None, self.proximal is not None]
        if any(given) and not all(given):
            missing = [n for n, g in zip(("platform", "distal", "proximal"), given, strict=True) if not g]
            raise ConfigError("mass", f"explicit mass properties need platform, distal and proximal; missing {missing}")

    @property
    def is_explicit(self) -> bool:
        """True when the bodies' masses are given explicitly."""
        return self.platform is not None


@dataclass(frozen=True)
class Design:
    """One SPM design (paper Eq. 19 and Sec. 2).

    Attributes:
        alpha1: proximal link angle [rad], in (0, pi).
        alpha2: distal link angle [rad], in (0, pi).
        beta: platform pyramid half-angle [rad], in (0, pi/2].
        a: side of the links' square cross-section [m].
        R: radius of the links' mid-curve [m].
        working_mode: per leg +1 (b_i > 0) or -1 (b_i < 0).
        material: link material.
        mass: mass model.
        architecture: ``"coaxial"`` (gamma = 0, the actuated axes coaxial, sliding units on a circular
            guide) or ``"general"`` (actuators fixed on the base, axes u_i on a cone of half-angle gamma).
        gamma: base pyramid half-angle [rad] (Eq. 2), 0 for ``"coaxial"``, in (0, pi/2) for ``"general"``.
    """

    alpha1: float
    alpha2: float
    beta: float
    a: float
    R: float
    working_mode: tuple[int, int, int] = (1, 1, 1)
    material: Material = field(default_factory=Material)
    mass: MassModel = field(default_factory=MassModel)
    architecture: str = "coaxial"
    gamma: float = 0.0

    def __post_init__(self) -> None:
        if self.architecture not in ARCHITECTURES:
            raise ConfigError(
                "design.architecture",
                f"must be one of {', '.join(map(repr, ARCHITECTURES))}, got {self.architecture!r}",
            )
        if self.architecture == "coaxial":
            if self.gamma != 0.0:
                raise ConfigError(
                    "design.gamma", 'applies to architecture = "general" only (the coaxial SPM has gamma = 0)'
                )
        else:
            _check_angle("design.gamma", self.gamma, 0.0, 90.0)
        _check_angle("design.alpha1", self.alpha1)
        _check_angle("design.alpha2", self.alpha2)
        _check_angle("design.beta", self.beta, 0.0, 90.0 + 1e-9)
        _check_positive("design.a", self.a)
        _check_positive("design.R", self.R)
        mode = tuple(self.working_mode)
        if len(mode) != 3 or any(m not in (1, -1) for m in mode):
            raise ConfigError("design.working_mode", f"needs three values, each +1 or -1, got {list(mode)}")
        object.__setattr__(self, "working_mode", tuple(int(m) for m in mode))
        if self.a >= self.R:
            raise ConfigError("design.a", f"the section side a = {self.a} m must be smaller than R = {self.R} m")

    @classmethod
    def from_degrees(
        cls,
        alpha1: float,
        alpha2: float,
        beta: float,
        a: float,
        R: float,
        working_mode: Sequence[int] = (1, 1, 1),
        *,
        gamma: float | None = None,
        architecture: str | None = None,
        **kwargs: object,
    ) -> Design:
        """Build a design from angles in degrees and lengths in metres.

        ``gamma`` [deg] makes a ``"general"`` design unless ``architecture`` says otherwise.
        """
        if architecture is None:
            architecture = "coaxial" if gamma is None else "general"
        return cls(
            math.radians(alpha1),
            math.radians(alpha2),
            math.radians(beta),
            float(a),
            float(R),
            tuple(int(m) for m in working_mode),  # type: ignore[arg-type]
            architecture=architecture,
            gamma=0.0 if gamma is None else math.radians(gamma),
            **kwargs,  # type: ignore[arg-type]
        )

    @property
    def is_coaxial(self) -> bool:
        """True for the coaxial architecture (gamma = 0)."""
        return self.architecture == "coaxial"

    @property
    def degrees(self) -> dict[str, float]:
        """The design variables as in files: angles in degrees, lengths in metres (and gamma [deg] for a
        general design)."""
        out = {
            "alpha1": math.degrees(self.alpha1),
            "alpha2": math.degrees(self.alpha2),
            "beta": math.degrees(self.beta),
            "a": self.a,
            "R": self.R,
        }
        if not self.is_coaxial:
            out["gamma"] = math.degrees(self.gamma)
        return out

    def with_variables(
        self, alpha1: float, alpha2: float, beta: float, a: float, R: float, gamma: float | None = None
    ) -> Design:
        """A copy with new design variables (radians, metres), keeping mode, material, mass model and, unless
        ``gamma`` [rad] is given, the architecture's gamma."""
        if gamma is None:
            return replace(self, alpha1=alpha1, alpha2=alpha2, beta=beta, a=a, R=R)
        return replace(self, alpha1=alpha1, alpha2=alpha2, beta=beta, a=a, R=R, gamma=gamma)
