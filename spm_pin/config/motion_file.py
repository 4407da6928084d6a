"""User-defined motions as inputs: motion CSV files and the choice of ``--trajectory``, parsed into the typed
motions of :mod:`spm_pin.dynamics.motion` (arrays in SI units; the physics never sees a row or a table).

A motion file is a CSV with the header ``t,phi,theta,sigma`` (time [s], strictly increasing; the angles of
Eq. 1 [deg], theta = tilt), optionally followed by all six of ``wx,wy,wz,ax,ay,az`` (platform angular
velocity [rad/s] and acceleration [rad/s^2], base frame), in any order. Blank lines and lines starting with
``#`` are skipped. Reference: docs/configuration.md, 'Motion files'.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from ..dynamics import MIN_SPLINE_SAMPLES, PointToPointMotion, SampledMotion
from ..errors import ConfigError
from .settings import motion_settings

__all__ = [
    "ORIENTATION_COLUMNS",
    "RATE_COLUMNS",
    "NAMED_TRAJECTORIES",
    "read_motion_csv",
    "motion_source",
]

#: the required columns of a motion file: t [s], phi, theta (tilt), sigma [deg]
ORIENTATION_COLUMNS = ("t", "phi", "theta", "sigma")
#: the optional rate columns (all six or none): omega [rad/s] and omega_dot [rad/s^2], base frame
RATE_COLUMNS = ("wx", "wy", "wz", "ax", "ay", "az")
#: the values of ``--trajectory`` that are not a motion file
NAMED_TRAJECTORIES = ("validation", "1", "2", "motion")


def read_motion_csv(path: str | Path) -> SampledMotion:
    """Read a motion file (module docstring) into a :class:`~spm_pin.dynamics.SampledMotion` (radians).

    Raises:
        ConfigError: named by the file, with a one-line message naming the column, or the row (1-based data
            row, and its line in the file) and its time: a missing file, an empty file, a missing, unknown or
            repeated column, only some of the rate columns, a row of the wrong length, a value that is not a
            finite number, a time that does not increase, too few rows.
    """
    name = str(path)
    p = Path(path)
    if not p.is_file():
        raise ConfigError(name, "no such motion file")
    try:
        text = p.read_text(encoding="utf-8-sig")
    except UnicodeDecodeError:
        raise ConfigError(name, "not a text (UTF-8) CSV file") from None
    lines = [(k + 1, ln.strip()) for k, ln in enumerate(text.splitlines())]
    lines = [(k, ln) for k, ln in lines if ln and not ln.startswith("#")]
    expected = f"expected the header {','.join(ORIENTATION_COLUMNS)}[,{','.join(RATE_COLUMNS)}]"
    if not lines:
        raise ConfigError(name, f"the motion file is empty; {expected} and one row per sample")
    header_line, header = lines[0]
    columns = [c.strip() for c in header.split(",")]
    valid = ORIENTATION_COLUMNS + RATE_COLUMNS
    for col in columns:
        if col not in valid:
            raise ConfigError(name, f"unknown column {col!r} in the header (line {header_line}); {expected}")
        if columns.count(col) > 1:
            raise ConfigError(name, f"column {col!r} appears twice in the header (line {header_line})")
    for col in ORIENTATION_COLUMNS:
        if col not in columns:
            raise ConfigError(name, f"missing column {col!r} in the header (line {header_line}); {expected}")
    rates = [c for c in RATE_COLUMNS if c in columns]
    if rates and len(rates) < len(RATE_COLUMNS):
        missing = [c for c in RATE_COLUMNS if c not in columns]
        raise ConfigError(
            name,
            f"has rate columns {','.join(rates)} but not {','.join(missing)}: give all six of "
            f"{','.join(RATE_COLUMNS)} or none (then the rates are interpolated)",
        )
    rows = lines[1:]
    if not rows:
        raise ConfigError(name, "has a header but no data rows")
    table = np.empty((len(rows), len(columns)))
    for r, (line_no, line) in enumerate(rows):
        where = f"row {r + 1} (line {line_no})"
        fields = line.split(",")
        if len(fields) != len(columns):
            raise ConfigError(name, f"{where}: {len(fields)} values, the header has {len(columns)} columns")
        for c, field in enumerate(fields):
            try:
                val = float(field)
            except ValueError:
                raise ConfigError(name, f"{where}, column {columns[c]}: not a number: {field.strip()!r}") from None
            if not math.isfinite(val):
                raise ConfigError(name, f"{where}, column {columns[c]}: must be finite, got {field.strip()!r}")
            table[r, c] = val
        if r > 0 and not table[r, columns.index("t")] > table[r - 1, columns.index("t")]:
            raise ConfigError(
                name,
                f"{where}: t = {table[r, columns.index('t')]:.9g} s does not increase (previous row: t = "
                f"{table[r - 1, columns.index('t')]:.9g} s); t must increase strictly",
            )
    need = 2 if rates else MIN_SPLINE_SAMPLES
    if len(rows) < need:
        why = "" if rates else f" to interpolate the rates (or give the columns {','.join(RATE_COLUMNS)})"
        raise ConfigError(name, f"has {len(rows)} data rows; at least {need} are needed{why}")

    def column(key: str) -> np.ndarray:
        return table[:, columns.index(key)]

    t = column("t").copy()
    orientation = np.radians(np.stack([column("phi"), column("theta"), column("sigma")], axis=-1))
    omega = np.stack([column(k) for k in RATE_COLUMNS[:3]], axis=-1) if rates else None
    omega_dot = np.stack([column(k) for k in RATE_COLUMNS[3:]], axis=-1) if rates else None
    return SampledMotion(t, orientation, omega, omega_dot, source=name)


def motion_source(cfg: Mapping[str, Any], which: str) -> SampledMotion | PointToPointMotion | None:
    """The user-defined motion named by ``--trajectory``: ``"motion"`` -> the config's [simulation.motion]
    (:func:`~spm_pin.config.motion_settings`); a file name -> :func:`read_motion_csv`; ``"validation"``,
    ``"1"``, ``"2"`` -> None (the built-in motions).

    Raises:
        ConfigError: no [simulation.motion] for ``"motion"``, a bad table, a missing or bad motion file.
    """
    if which in ("validation", "1", "2"):
        return None
    if which == "motion":
        sim = cfg.get("simulation")
        if not isinstance(sim, Mapping) or "motion" not in sim:
            raise ConfigError(
                "simulation.motion", "--trajectory motion needs a [simulation.motion] table (from, to, duration)"
            )
        return motion_settings(sim["motion"])
    if not Path(which).is_file():
        raise ConfigError(
            "--trajectory", f"{which!r} is none of {', '.join(NAMED_TRAJECTORIES)} and no such motion file exists"
        )
    return read_motion_csv(which)
