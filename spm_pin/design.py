"""Design of a coaxial (unlimited-roll) SPM: geometry, working mode, material and mass model.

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

__all__ = ["Material", "BodyMass", "SlidingUnit", "MassModel", "Design"]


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
    """Explicit mass properties of one body.

    Attributes:
        mass: [kg], > 0.
        inertia: principal moments [kg m^2] about the COM in the body frame (docs/conventions.md,
            'Body frames'), or ``None`` to derive them from the body's geometry (a thin arc for a link).
    """

    mass: float
    inertia: tuple[float, float, float] | None = None

    def __post_init__(self) -> None:
        _check_positive("mass", self.mass)
        if self.inertia is not None:
            if len(self.inertia) != 3:
                raise ConfigError("mass.inertia", f"needs 3 values [Ixx, Iyy, Izz], got {len(self.inertia)}")
            for k, val in zip("xyz", self.inertia, strict=True):
                _check_positive(f"mass.inertia.I{k}{k}", val)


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

    With ``explicit = None`` (the optimization's model, paper Sec. 5.2): steel distal links of square
    section a, a lumped sliding unit, an equilateral triangular steel platform plate of circumradius
    R sin(beta) and thickness ``platform_thickness``. With ``explicit`` given (e.g. paper Table 2),
    those values are used as they are.

    Attributes:
        platform_thickness: [m], default 0.006 (reproduces the Table 5 masses).
        sliding_unit: the lumped sliding unit of the derived model.
        platform, distal, proximal: explicit mass properties (all three or none).
    """

    platform_thickness: float = 0.006
    sliding_unit: SlidingUnit = field(default_factory=SlidingUnit)
    platform: BodyMass | None = None
    distal: BodyMass | None = None
    proximal: BodyMass | None = None

    def __post_init__(self) -> None:
        _check_positive("mass.platform_thickness", self.platform_thickness)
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
    """One coaxial SPM design (paper Eq. 19, gamma = 0).

    Attributes:
        alpha1: proximal link angle [rad], in (0, pi).
        alpha2: distal link angle [rad], in (0, pi).
        beta: platform pyramid half-angle [rad], in (0, pi/2].
        a: side of the links' square cross-section [m].
        R: radius of the links' mid-curve [m].
        working_mode: per leg +1 (b_i > 0) or -1 (b_i < 0).
        material: link material.
        mass: mass model.
    """

    alpha1: float
    alpha2: float
    beta: float
    a: float
    R: float
    working_mode: tuple[int, int, int] = (1, 1, 1)
    material: Material = field(default_factory=Material)
    mass: MassModel = field(default_factory=MassModel)

    def __post_init__(self) -> None:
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
        **kwargs: object,
    ) -> Design:
        """Build a design from angles in degrees and lengths in metres."""
        return cls(
            math.radians(alpha1),
            math.radians(alpha2),
            math.radians(beta),
            float(a),
            float(R),
            tuple(int(m) for m in working_mode),  # type: ignore[arg-type]
            **kwargs,  # type: ignore[arg-type]
        )

    @property
    def degrees(self) -> dict[str, float]:
        """The design variables as in files: angles in degrees, lengths in metres."""
        return {
            "alpha1": math.degrees(self.alpha1),
            "alpha2": math.degrees(self.alpha2),
            "beta": math.degrees(self.beta),
            "a": self.a,
            "R": self.R,
        }

    def with_variables(self, alpha1: float, alpha2: float, beta: float, a: float, R: float) -> Design:
        """A copy with new design variables (radians, metres), keeping mode, material and mass model."""
        return replace(self, alpha1=alpha1, alpha2=alpha2, beta=beta, a=a, R=R)
