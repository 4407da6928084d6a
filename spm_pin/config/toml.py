"""TOML configuration files: loading, key checking and typed getters whose errors name the key and range.

Every error reads alike: ``design.alpha1: must lie in (0, 180), got 190``.
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

from ..errors import ConfigError

__all__ = ["TOP_LEVEL_SECTIONS", "load_toml", "check_keys", "get_float", "get_int", "get_str", "get_bool", "get_vector"]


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
    "mount",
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
    hi_open: bool = False,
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
        get_float(
            {f"{key}[{i}]": x},
            f"{key}[{i}]",
            where,
            lo=lo,
            hi=hi,
            lo_open=lo_open,
            hi_open=hi_open,
            allow_inf=allow_inf,
        )
        for i, x in enumerate(raw)
    )
