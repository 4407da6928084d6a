"""The [design] and [mass] sections, and the material keys of [stiffness]: TOML tables <-> :class:`Design`."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from ..design import ARCHITECTURES, BodyMass, Design, MassModel, Material, SlidingUnit
from ..errors import ConfigError
from .toml import check_keys, get_float, get_str, get_vector

__all__ = ["design_from_table", "design_from_config", "design_to_table"]


def _body_mass(table: Any, where: str, need_inertia: bool) -> BodyMass:
    """One body's explicit mass properties: ``mass`` [kg], optional ``com`` [m] (3 values, body frame) and
    ``inertia`` [kg m^2] about the COM (3 principal values, or Ixx, Iyy, Izz, Ixy, Ixz, Iyz)."""
    if not isinstance(table, Mapping):
        raise ConfigError(where, "must be a table such as { mass = 0.1, com = [x, y, z], inertia = [Ixx, Iyy, Izz] }")
    check_keys(table, ("mass", "com", "inertia"), where)
    mass = get_float(table, "mass", where, lo=0.0, lo_open=True)
    inertia: tuple[float, ...] | None = None
    if "inertia" in table:
        raw = table["inertia"]
        n = len(raw) if isinstance(raw, list) else 0
        if n not in (3, 6):
            raise ConfigError(
                f"{where}.inertia", f"must be 3 values [Ixx, Iyy, Izz] or 6 [Ixx, Iyy, Izz, Ixy, Ixz, Iyz], got {raw!r}"
            )
        diag = get_vector({"inertia": raw[:3]}, "inertia", where, 3, lo=0.0, lo_open=True)
        products = get_vector({"inertia": raw[3:]}, "inertia", where, 3) if n == 6 else ()
        inertia = (*diag, *products)
    elif need_inertia:
        raise ConfigError(f"{where}.inertia", "is required (three principal moments [kg m^2] about the COM)")
    com = get_vector(table, "com", where, 3) if "com" in table else None
    try:
        return BodyMass(mass, inertia, com)  # type: ignore[arg-type]
    except ConfigError as err:  # name the body
        raise ConfigError(f"{where}.{err.field.split('.', 1)[-1]}", str(err).split(": ", 1)[-1]) from None


def _mass_model(table: Mapping[str, Any], coaxial: bool = True) -> MassModel:
    where = "mass"
    check_keys(table, ("platform", "distal", "proximal", "platform_thickness", "sliding_unit", "rotor_inertia"), where)
    thickness = get_float(table, "platform_thickness", where, 0.006, lo=0.0, lo_open=True)
    rotor = get_float(table, "rotor_inertia", where, 0.0, lo=0.0)
    su_tab = table.get("sliding_unit", {})
    if not isinstance(su_tab, Mapping):
        raise ConfigError("mass.sliding_unit", "must be a table { mass, radius, gyration_radius }")
    check_keys(su_tab, ("mass", "radius", "gyration_radius"), "mass.sliding_unit")
    su = SlidingUnit(
        mass=get_float(su_tab, "mass", "mass.sliding_unit", 2.1, lo=0.0, lo_open=True),
        radius=(get_float(su_tab, "radius", "mass.sliding_unit", lo=0.0, lo_open=True) if "radius" in su_tab else None),
        gyration_radius=get_float(su_tab, "gyration_radius", "mass.sliding_unit", 0.02, lo=0.0, lo_open=True),
    )
    bodies: dict[str, BodyMass] = {}
    if not coaxial and "sliding_unit" in table:
        raise ConfigError("mass.sliding_unit", "applies to a coaxial SPM only (a general SPM has no sliding units)")
    for name, need in (("platform", True), ("distal", False), ("proximal", False)):
        if name in table:
            bodies[name] = _body_mass(table[name], f"mass.{name}", need)
    if bodies and len(bodies) != 3:
        missing = sorted({"platform", "distal", "proximal"} - set(bodies))
        raise ConfigError("mass", f"explicit mass properties need platform, distal and proximal; missing {missing}")
    return MassModel(
        platform_thickness=thickness,
        sliding_unit=su,
        platform=bodies.get("platform"),
        distal=bodies.get("distal"),
        proximal=bodies.get("proximal"),
        rotor_inertia=rotor,
    )


def design_from_table(
    design: Mapping[str, Any],
    mass: Mapping[str, Any] | None = None,
    stiffness: Mapping[str, Any] | None = None,
    where: str = "design",
) -> Design:
    """Build a :class:`Design` from a [design] table (degrees, metres), an optional [mass] table and the
    material keys ``E``, ``G`` of an optional [stiffness] table."""
    check_keys(
        design,
        ("alpha1", "alpha2", "beta", "R", "a", "working_mode", "density", "name", "architecture", "gamma"),
        where,
    )
    architecture = get_str(design, "architecture", where, "coaxial", choices=ARCHITECTURES)
    if architecture == "coaxial" and "gamma" in design:
        raise ConfigError(f"{where}.gamma", 'applies to architecture = "general" only (the coaxial SPM has gamma = 0)')
    gamma = (
        get_float(design, "gamma", where, lo=0.0, hi=90.0, lo_open=True, hi_open=True)
        if architecture == "general"
        else None
    )
    alpha1 = get_float(design, "alpha1", where, lo=0.0, hi=180.0, lo_open=True, hi_open=True)
    alpha2 = get_float(design, "alpha2", where, lo=0.0, hi=180.0, lo_open=True, hi_open=True)
    beta = get_float(design, "beta", where, lo=0.0, hi=90.0, lo_open=True)
    R = get_float(design, "R", where, lo=0.0, lo_open=True)
    a = get_float(design, "a", where, lo=0.0, lo_open=True)
    density = get_float(design, "density", where, 7850.0, lo=0.0, lo_open=True)
    mode_raw = design.get("working_mode", [1, 1, 1])
    if (
        not isinstance(mode_raw, list)
        or len(mode_raw) != 3
        or any(m not in (1, -1) or isinstance(m, bool) for m in mode_raw)
    ):
        raise ConfigError(f"{where}.working_mode", f"must be three values, each 1 or -1, got {mode_raw!r}")
    stiff = stiffness or {}
    E = get_float(stiff, "E", "stiffness", 210e9, lo=0.0, lo_open=True)
    G = get_float(stiff, "G", "stiffness", 81e9, lo=0.0, lo_open=True)
    mass_model = _mass_model(mass or {}, coaxial=architecture == "coaxial")
    return Design.from_degrees(
        alpha1,
        alpha2,
        beta,
        a,
        R,
        mode_raw,
        gamma=gamma,
        architecture=architecture,
        material=Material(density, E, G),
        mass=mass_model,
    )


def design_from_config(cfg: Mapping[str, Any]) -> Design:
    """The design of a whole config (its [design], [mass] and [stiffness] sections)."""
    if "design" not in cfg:
        raise ConfigError("design", "section [design] is required")
    return design_from_table(cfg["design"], cfg.get("mass"), cfg.get("stiffness"))


def design_to_table(design: Design) -> dict[str, Any]:
    """The [design] table of a design (degrees, metres), for writing configs and results."""
    tab: dict[str, Any] = {k: round(v, 12) for k, v in design.degrees.items()}
    tab["working_mode"] = list(design.working_mode)
    if not design.is_coaxial:
        tab["architecture"] = design.architecture
    return tab
