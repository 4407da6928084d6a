"""TOML configuration: loading, key checking and the [design], [mass] and [stiffness] material sections.

Every section of a config file is parsed by the module that owns it (``from_table`` class methods);
this module gives them :func:`check_keys` and the typed getters, so all errors read alike:
``design.alpha1: must lie in (0, 180) deg, got 190 deg``.
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

from .design import BodyMass, Design, MassModel, Material, SlidingUnit
from .errors import ConfigError

__all__ = [
    "load_toml",
    "check_keys",
    "get_float",
    "get_vector",
    "get_int",
    "get_str",
    "get_bool",
    "design_from_table",
    "design_from_config",
    "design_to_table",
    "TOP_LEVEL_SECTIONS",
]

#: the sections a config file may have; each is validated by its owner
TOP_LEVEL_SECTIONS = (
    "design",
    "mass",
    "simulation",
    "stiffness",
    "workspace",
    "trajectories",
    "constraints",
    "algorithm",
    "study",
    "parallel",
    "outputs",
    "visualization",
    "paper",
)


def load_toml(path: str | Path) -> dict[str, Any]:
    """Read a TOML file; a missing file, a syntax error or an unknown section raise :class:`ConfigError`."""
    p = Path(path)
    if not p.is_file():
        raise ConfigError(str(path), "no such config file")
    try:
        with p.open("rb") as fh:
            data = tomllib.load(fh)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(str(path), f"invalid TOML: {exc}") from None
    check_keys(data, TOP_LEVEL_SECTIONS, "")
    return data


def check_keys(table: Mapping[str, Any], allowed: Iterable[str], where: str) -> None:
    """Reject keys of ``table`` not in ``allowed``; ``where`` is the dotted section name."""
    allowed = tuple(allowed)
    for key in table:
        if key not in allowed:
            name = f"{where}.{key}" if where else key
            raise ConfigError(name, f"unknown key; valid keys are {', '.join(allowed)}")


def _name(where: str, key: str) -> str:
    return f"{where}.{key}" if where else key


def get_float(
    table: Mapping[str, Any],
    key: str,
    where: str,
    default: float | None = None,
    *,
    lo: float | None = None,
    hi: float | None = None,
    lo_open: bool = False,
    hi_open: bool = False,
    allow_inf: bool = False,
) -> float:
    """A number from ``table[key]`` (or ``default``), checked against [lo, hi] (``lo_open``/``hi_open``:
    that bound excluded)."""
    name = _name(where, key)
    if key not in table:
        if default is None:
            raise ConfigError(name, "is required")
        return float(default)
    raw = table[key]
    if isinstance(raw, str) and raw.strip().lower() in ("inf", "infinity") and allow_inf:
        raw = math.inf
    if isinstance(raw, bool) or not isinstance(raw, (int, float)):
        raise ConfigError(name, f"must be a number, got {raw!r}")
    val = float(raw)
    if math.isnan(val) or (math.isinf(val) and not allow_inf):
        raise ConfigError(name, f"must be finite, got {raw!r}")
    lo_txt = "(" if lo_open else "["
    hi_txt = ")" if hi_open else "]"
    if hi is None:
        hi_txt = "]" if allow_inf else ")"
    rng = f"{lo_txt}{'-inf' if lo is None else f'{lo:g}'}, {'inf' if hi is None else f'{hi:g}'}{hi_txt}"
    if lo is not None and (val < lo or (lo_open and val == lo)):
        raise ConfigError(name, f"must lie in {rng}, got {val:g}")
    if hi is not None and (val > hi or (hi_open and val == hi)):
        raise ConfigError(name, f"must lie in {rng}, got {val:g}")
    return val


def get_int(
    table: Mapping[str, Any],
    key: str,
    where: str,
    default: int | None = None,
    *,
    lo: int | None = None,
    hi: int | None = None,
) -> int:
    """An integer from ``table[key]`` (or ``default``), checked against [lo, hi]."""
    name = _name(where, key)
    if key not in table:
        if default is None:
            raise ConfigError(name, "is required")
        return int(default)
    raw = table[key]
    if isinstance(raw, bool) or not isinstance(raw, int):
        raise ConfigError(name, f"must be an integer, got {raw!r}")
    if (lo is not None and raw < lo) or (hi is not None and raw > hi):
        raise ConfigError(
            name, f"must lie in [{lo if lo is not None else '-inf'}, {hi if hi is not None else 'inf'}], got {raw}"
        )
    return int(raw)


def get_str(
    table: Mapping[str, Any], key: str, where: str, default: str | None = None, choices: Iterable[str] | None = None
) -> str:
    """A string from ``table[key]`` (or ``default``), optionally one of ``choices``."""
    name = _name(where, key)
    if key not in table:
        if default is None:
            raise ConfigError(name, "is required")
        return default
    raw = table[key]
    if not isinstance(raw, str):
        raise ConfigError(name, f"must be a string, got {raw!r}")
    if choices is not None:
        choices = tuple(choices)
        if raw not in choices:
            raise ConfigError(name, f"must be one of {', '.join(repr(c) for c in choices)}, got {raw!r}")
    return raw


def get_bool(table: Mapping[str, Any], key: str, where: str, default: bool) -> bool:
    """A boolean from ``table[key]`` (or ``default``)."""
    if key not in table:
        return default
    raw = table[key]
    if not isinstance(raw, bool):
        raise ConfigError(_name(where, key), f"must be true or false, got {raw!r}")
    return raw


def get_vector(
    table: Mapping[str, Any],
    key: str,
    where: str,
    length: int,
    default: Iterable[float] | None = None,
    *,
    lo: float | None = None,
    hi: float | None = None,
    lo_open: bool = False,
    allow_inf: bool = False,
) -> tuple[float, ...]:
    """A list of ``length`` numbers, each checked like :func:`get_float`."""
    name = _name(where, key)
    if key not in table:
        if default is None:
            raise ConfigError(name, "is required")
        return tuple(float(x) for x in default)
    raw = table[key]
    if not isinstance(raw, list):
        raise ConfigError(name, f"must be a list of {length} numbers, got {raw!r}")
    if len(raw) != length:
        raise ConfigError(name, f"must have {length} values, got {len(raw)}")
    return tuple(
        get_float({f"{key}[{i}]": x}, f"{key}[{i}]", where, lo=lo, hi=hi, lo_open=lo_open, allow_inf=allow_inf)
        for i, x in enumerate(raw)
    )


def _body_mass(table: Any, where: str, need_inertia: bool) -> BodyMass:
    if not isinstance(table, Mapping):
        raise ConfigError(where, "must be a table such as { mass = 0.1, inertia = [Ixx, Iyy, Izz] }")
    check_keys(table, ("mass", "inertia"), where)
    mass = get_float(table, "mass", where, lo=0.0, lo_open=True)
    if "inertia" in table:
        inertia = get_vector(table, "inertia", where, 3, lo=0.0, lo_open=True)
    elif need_inertia:
        raise ConfigError(f"{where}.inertia", "is required (three principal moments [kg m^2] about the COM)")
    else:
        inertia = None
    return BodyMass(mass, inertia)  # type: ignore[arg-type]


def _mass_model(table: Mapping[str, Any]) -> MassModel:
    where = "mass"
    check_keys(table, ("platform", "distal", "proximal", "platform_thickness", "sliding_unit"), where)
    thickness = get_float(table, "platform_thickness", where, 0.006, lo=0.0, lo_open=True)
    su_tab = table.get("sliding_unit", {})
    if not isinstance(su_tab, Mapping):
        raise ConfigError("mass.sliding_unit", "must be a table { mass, radius, gyration_radius }")
    check_keys(su_tab, ("mass", "radius", "gyration_radius"), "mass.sliding_unit")
    su = SlidingUnit(
        mass=get_float(su_tab, "mass", "mass.sliding_unit", 2.1, lo=0.0, lo_open=True),
        radius=(get_float(su_tab, "radius", "mass.sliding_unit", lo=0.0, lo_open=True) if "radius" in su_tab else None),
        gyration_radius=get_float(su_tab, "gyration_radius", "mass.sliding_unit", 0.02, lo=0.0, lo_open=True),
    )
    bodies = {}
    for name, need in (("platform", True), ("distal", False), ("proximal", False)):
        if name in table:
            bodies[name] = _body_mass(table[name], f"mass.{name}", need)
    if bodies and len(bodies) != 3:
        missing = sorted({"platform", "distal", "proximal"} - set(bodies))
        raise ConfigError("mass", f"explicit mass properties need platform, distal and proximal; missing {missing}")
    return MassModel(platform_thickness=thickness, sliding_unit=su, **bodies)


def design_from_table(
    design: Mapping[str, Any],
    mass: Mapping[str, Any] | None = None,
    stiffness: Mapping[str, Any] | None = None,
    where: str = "design",
) -> Design:
    """Build a :class:`Design` from a [design] table (degrees, metres), an optional [mass] table and the
    material keys ``E``, ``G`` of an optional [stiffness] table."""
    check_keys(design, ("alpha1", "alpha2", "beta", "R", "a", "working_mode", "density", "name"), where)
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
    mass_model = _mass_model(mass or {})
    return Design.from_degrees(alpha1, alpha2, beta, a, R, mode_raw, material=Material(density, E, G), mass=mass_model)


def design_from_config(cfg: Mapping[str, Any]) -> Design:
    """The design of a whole config (its [design], [mass] and [stiffness] sections)."""
    if "design" not in cfg:
        raise ConfigError("design", "section [design] is required")
    return design_from_table(cfg["design"], cfg.get("mass"), cfg.get("stiffness"))


def design_to_table(design: Design) -> dict[str, Any]:
    """The [design] table of a design (degrees, metres), for writing configs and results."""
    tab: dict[str, Any] = {k: round(v, 12) for k, v in design.degrees.items()}
    tab["working_mode"] = list(design.working_mode)
    return tab
