"""The evaluation's sections ([workspace], [constraints], [stiffness]), [simulation] and [simulation.motion]:
TOML tables -> typed settings."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import replace
from typing import Any

from ..dynamics import PROFILES, PointToPointMotion, SimulationSettings
from ..errors import ConfigError
from ..evaluate import (
    CONSTRAINT_NAMES,
    DEFAULT_ACTIVE,
    GCI_MEASURES,
    PAIR_CLASSES,
    ConstraintSettings,
    EvaluationSettings,
    WorkspaceSettings,
)
from ..stiffness import MOMENT_SETS, StiffnessSettings
from .toml import check_keys, get_float, get_int, get_str, get_vector

__all__ = [
    "WORKSPACE_KEYS",
    "CONSTRAINT_KEYS",
    "STIFFNESS_KEYS",
    "SIMULATION_KEYS",
    "workspace_settings",
    "constraint_settings",
    "stiffness_settings",
    "evaluation_settings",
    "simulation_settings",
    "MOTION_KEYS",
    "motion_settings",
    "section",
]

WORKSPACE_KEYS = ("n_phi", "n_tilt", "n_sigma", "tilt_max_deg", "gci_measure", "torsion_max_deg")
CONSTRAINT_KEYS = (
    "R0",
    "gap_min_deg",
    "min_inverse_condition",
    "T_max",
    "external_moment",
    "trajectory_samples",
    "trajectories",
    "min_clearance",
    "clearance_pairs",
    "active",
)
STIFFNESS_KEYS = ("E", "G", "actuator_stiffness", "moment_box", "moment_set", "max_translation", "max_rotation")
SIMULATION_KEYS = ("orientation0", "input_speed", "external_moment", "duration", "dt", "on_singularity")
#: keys of [simulation.motion], the point-to-point motion of ``--trajectory motion``
MOTION_KEYS = ("from", "to", "duration", "profile", "samples", "external_moment")


def section(cfg: Mapping[str, Any], name: str) -> Mapping[str, Any]:
    """The table ``cfg[name]`` ({} when absent); a value that is not a table raises :class:`ConfigError`."""
    tab = cfg.get(name, {})
    if not isinstance(tab, Mapping):
        raise ConfigError(name, "must be a table")
    return tab


def workspace_settings(table: Mapping[str, Any], where: str = "workspace") -> WorkspaceSettings:
    """Parse [workspace]: n_phi, n_tilt, n_sigma (1..360), tilt_max_deg (0, 90], gci_measure, torsion_max_deg
    (0, 180] (180: the full circle)."""
    check_keys(table, WORKSPACE_KEYS, where)
    return WorkspaceSettings(
        n_phi=get_int(table, "n_phi", where, 12, lo=1, hi=360),
        n_tilt=get_int(table, "n_tilt", where, 10, lo=1, hi=360),
        n_sigma=get_int(table, "n_sigma", where, 12, lo=1, hi=360),
        tilt_max=math.radians(get_float(table, "tilt_max_deg", where, 45.0, lo=0.0, hi=90.0, lo_open=True)),
        gci_measure=get_str(table, "gci_measure", where, "mean", choices=GCI_MEASURES),
        torsion_max=math.radians(get_float(table, "torsion_max_deg", where, 180.0, lo=0.0, hi=180.0, lo_open=True)),
    )


def constraint_settings(table: Mapping[str, Any], where: str = "constraints") -> ConstraintSettings:
    """Parse [constraints]; unknown keys and out-of-range values raise :class:`ConfigError`. ``active``
    defaults to g1-g7 (g8, the clearance, is active only when listed)."""
    check_keys(table, CONSTRAINT_KEYS, where)
    active_raw = table.get("active", list(DEFAULT_ACTIVE))
    if not isinstance(active_raw, list) or not all(isinstance(x, str) for x in active_raw):
        raise ConfigError(f"{where}.active", f"must be a list of constraint names, got {active_raw!r}")
    for name in active_raw:
        if name not in CONSTRAINT_NAMES:
            raise ConfigError(f"{where}.active", f"unknown constraint {name!r}; valid: {', '.join(CONSTRAINT_NAMES)}")
    if len(set(active_raw)) != len(active_raw):
        raise ConfigError(f"{where}.active", "lists a constraint twice")
    return ConstraintSettings(
        R0=get_float(table, "R0", where, 0.120, lo=0.0, lo_open=True),
        gap_min=math.radians(get_float(table, "gap_min_deg", where, 10.0, lo=0.0, hi=120.0, lo_open=True)),
        min_inverse_condition=get_float(table, "min_inverse_condition", where, 0.1, lo=0.0, hi=1.0, lo_open=True),
        T_max=get_float(table, "T_max", where, 15.0, lo=0.0, lo_open=True),
        external_moment=get_vector(table, "external_moment", where, 3, (5.0, 5.0, 5.0)),  # type: ignore[arg-type]
        trajectory_samples=get_int(table, "trajectory_samples", where, 200, lo=2, hi=100_000),
        trajectories=_trajectories(table, where),
        min_clearance=get_float(table, "min_clearance", where, 0.002, lo=0.0, lo_open=True),
        clearance_pairs=_clearance_pairs(table, where),
        active=tuple(n for n in CONSTRAINT_NAMES if n in active_raw),
    )


def _clearance_pairs(table: Mapping[str, Any], where: str) -> tuple[str, ...]:
    """``clearance_pairs``: a non-empty list of the pair classes of g8 (default all of PAIR_CLASSES)."""
    raw = table.get("clearance_pairs", list(PAIR_CLASSES))
    if (
        not isinstance(raw, list)
        or not raw
        or any(not isinstance(x, str) or x not in PAIR_CLASSES for x in raw)
        or len(set(raw)) != len(raw)
    ):
        raise ConfigError(
            f"{where}.clearance_pairs", f"must list some of {', '.join(map(repr, PAIR_CLASSES))} once each, got {raw!r}"
        )
    return tuple(c for c in PAIR_CLASSES if c in raw)


def _trajectories(table: Mapping[str, Any], where: str) -> tuple[int, ...]:
    """``trajectories``: a non-empty list of the Eq. 30 trajectories 1 and/or 2 for g7 (default both)."""
    raw = table.get("trajectories", [1, 2])
    if (
        not isinstance(raw, list)
        or not raw
        or any(isinstance(x, bool) or x not in (1, 2) for x in raw)
        or len(set(raw)) != len(raw)
    ):
        raise ConfigError(
            f"{where}.trajectories", f"must list the Eq. 30 trajectories 1 and/or 2 once each, got {raw!r}"
        )
    return tuple(sorted(int(x) for x in raw))


def stiffness_settings(table: Mapping[str, Any], where: str = "stiffness") -> StiffnessSettings:
    """Parse [stiffness]: ``actuator_stiffness`` [N m/rad] (a number or ``"inf"``), ``moment_box`` [N m]
    (3 values > 0), ``moment_set`` (``"box"`` | ``"axes"``), ``max_translation`` [m], ``max_rotation`` [rad].

    ``E`` and ``G`` [Pa] belong to the design's material (:func:`spm_pin.config.design_from_table`); they are
    only range-checked here.
    """
    d = StiffnessSettings()
    check_keys(table, STIFFNESS_KEYS, where)
    for key in ("E", "G"):
        if key in table:
            get_float(table, key, where, lo=0.0, lo_open=True)
    return StiffnessSettings(
        actuator_stiffness=get_float(
            table, "actuator_stiffness", where, d.actuator_stiffness, lo=0.0, lo_open=True, allow_inf=True
        ),
        moment_box=get_vector(table, "moment_box", where, 3, d.moment_box, lo=0.0, lo_open=True),  # type: ignore[arg-type]
        moment_set=get_str(table, "moment_set", where, d.moment_set, choices=MOMENT_SETS),
        max_translation=get_float(table, "max_translation", where, d.max_translation, lo=0.0, lo_open=True),
        max_rotation=get_float(table, "max_rotation", where, d.max_rotation, lo=0.0, lo_open=True),
    )


def evaluation_settings(cfg: Mapping[str, Any], coaxial: bool = True) -> EvaluationSettings:
    """The evaluation's sections of a whole config; missing sections take the defaults.

    For a general SPM (``coaxial = False``) g2, the gap between sliding units, does not apply: it is left out
    of the default active constraints, and listing it in ``[constraints] active`` is an error.
    """
    constraints = constraint_settings(section(cfg, "constraints"))
    if not coaxial:
        if "g2" in section(cfg, "constraints").get("active", ()):
            raise ConfigError("constraints.active", "g2 (gap between sliding units) does not apply to a general SPM")
        constraints = replace(constraints, active=tuple(n for n in constraints.active if n != "g2"))
    return EvaluationSettings(
        workspace_settings(section(cfg, "workspace")),
        constraints,
        stiffness_settings(section(cfg, "stiffness")),
    )


def simulation_settings(table: Any) -> SimulationSettings:
    """Parse [simulation]: ``orientation0`` (phi, theta, sigma) [deg], ``input_speed`` [rad/s],
    ``external_moment`` [N m], ``duration`` [s] > 0, ``dt`` [s] in (0, duration], ``on_singularity``
    (``"error"`` | ``"truncate"``)."""
    where = "simulation"
    if not isinstance(table, Mapping):
        raise ConfigError(where, "must be a table")
    check_keys(table, (*SIMULATION_KEYS, "motion"), where)
    if "motion" in table and "orientation0" not in table:
        raise ConfigError(
            f"{where}.orientation0", "is required by the validation motion ([simulation.motion] is --trajectory motion)"
        )
    ori = get_vector(table, "orientation0", where, 3)
    speed = get_vector(table, "input_speed", where, 3)
    moment = get_vector(table, "external_moment", where, 3, (0.0, 0.0, 0.0))
    duration = get_float(table, "duration", where, 0.17, lo=0.0, lo_open=True)
    dt = get_float(table, "dt", where, 0.0005, lo=0.0, lo_open=True)
    if dt > duration:
        raise ConfigError(f"{where}.dt", f"must not exceed the duration {duration:g} s, got {dt:g}")
    mode = get_str(table, "on_singularity", where, "error", choices=("error", "truncate"))
    return SimulationSettings(
        tuple(math.radians(x) for x in ori),  # type: ignore[arg-type]
        speed,  # type: ignore[arg-type]
        moment,  # type: ignore[arg-type]
        duration,
        dt,
        mode,
    )


def motion_settings(table: Any, where: str = "simulation.motion") -> PointToPointMotion:
    """Parse [simulation.motion], the rest-to-rest motion along the geodesic between two orientations:
    ``from``, ``to`` (phi, theta, sigma) [deg], ``duration`` [s] > 0, ``profile`` (``"cubic"`` |
    ``"quintic"``, default quintic), ``samples`` (integer in [2, 1000000], default 200), ``external_moment``
    [N m] (default 0), base frame."""
    if not isinstance(table, Mapping):
        raise ConfigError(where, "must be a table")
    check_keys(table, MOTION_KEYS, where)
    start = get_vector(table, "from", where, 3)
    end = get_vector(table, "to", where, 3)
    duration = get_float(table, "duration", where, lo=0.0, lo_open=True)
    profile = get_str(table, "profile", where, "quintic", choices=PROFILES)
    samples = get_int(table, "samples", where, 200, lo=2, hi=1_000_000)
    moment = get_vector(table, "external_moment", where, 3, (0.0, 0.0, 0.0))
    return PointToPointMotion(
        tuple(math.radians(x) for x in start),  # type: ignore[arg-type]
        tuple(math.radians(x) for x in end),  # type: ignore[arg-type]
        duration,
        profile,
        samples,
        moment,  # type: ignore[arg-type]
    )
