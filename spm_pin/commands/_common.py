"""Helpers shared by the command modules: design from a config file or from flags, atomic writes."""

from __future__ import annotations

import argparse
import sys
from typing import Any

from ..atomic import atomic_write, atomic_write_text
from ..config import design_from_table, load_toml, simulation_settings
from ..design import Design
from ..dynamics import SimulationSettings
from ..errors import ConfigError

__all__ = [
    "add_orientation_argument",
    "positive_float",
    "add_design_arguments",
    "design_and_config",
    "atomic_write_text",
    "atomic_write",
    "finite_float",
    "simulation_of",
    "scenario_of",
    "write_output",
]


def finite_float(text: str) -> float:
    """argparse type: a finite float."""
    try:
        val = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if val != val or val in (float("inf"), float("-inf")):
        raise argparse.ArgumentTypeError(f"must be finite: {text!r}")
    return val


def positive_float(text: str) -> float:
    """argparse type: a finite float > 0."""
    val = finite_float(text)
    if val <= 0:
        raise argparse.ArgumentTypeError(f"must be > 0: {text!r}")
    return val


def add_design_arguments(parser: argparse.ArgumentParser, config_required: bool = False) -> None:
    """CONFIG positional (optional unless ``config_required``) and the design flags (degrees, metres)."""
    parser.add_argument("config", nargs=None if config_required else "?", help="TOML config file")
    g = parser.add_argument_group("design flags (instead of, or overriding, the config's [design])")
    for name, unit in (("alpha1", "deg"), ("alpha2", "deg"), ("beta", "deg"), ("a", "m"), ("R", "m")):
        g.add_argument(f"--{name}", type=finite_float, metavar=unit.upper(), help=f"{name} [{unit}]")
    g.add_argument("--working-mode", type=int, nargs=3, metavar=("M1", "M2", "M3"), help="+1 or -1 per leg")
    g.add_argument("--architecture", choices=("coaxial", "general"), help="coaxial (gamma = 0) or general")
    g.add_argument("--gamma", type=finite_float, metavar="DEG", help="base pyramid half-angle [deg] (general)")


def add_orientation_argument(parser: argparse.ArgumentParser, what: str) -> None:
    """``--orientation PHI THETA SIGMA`` [deg], default home (0, 0, 0); ``what`` completes the help text."""
    parser.add_argument(
        "--orientation",
        type=finite_float,
        nargs=3,
        metavar=("PHI", "THETA", "SIGMA"),
        default=[0.0, 0.0, 0.0],
        help=f"platform orientation (azimuth, tilt, torsion) [deg] {what} (default home: 0 0 0)",
    )


def design_and_config(args: argparse.Namespace) -> tuple[Design, dict[str, Any]]:
    """The design given by a config file and/or flags, and the config (empty without a file)."""
    cfg: dict[str, Any] = load_toml(args.config) if getattr(args, "config", None) else {}
    table = dict(cfg.get("design", {}))
    for name in ("alpha1", "alpha2", "beta", "a", "R"):
        val = getattr(args, name, None)
        if val is not None:
            table[name] = val
    if getattr(args, "working_mode", None) is not None:
        table["working_mode"] = list(args.working_mode)
    if getattr(args, "architecture", None) is not None:
        table["architecture"] = args.architecture
        if args.architecture == "coaxial":
            table.pop("gamma", None)
    if getattr(args, "gamma", None) is not None:
        table["gamma"] = args.gamma
        table.setdefault("architecture", "general")
    missing = [n for n in ("alpha1", "alpha2", "beta", "a", "R") if n not in table]
    if missing:
        raise ConfigError(
            f"design.{missing[0]}", "is required: give a CONFIG with [design] or the flag --" + missing[0]
        )
    cfg = dict(cfg)
    cfg["design"] = table
    return design_from_table(table, cfg.get("mass"), cfg.get("stiffness")), cfg


def simulation_of(cfg: dict[str, Any], trajectory: str) -> SimulationSettings | None:
    """The config's [simulation] settings when ``trajectory`` is ``"validation"`` and the section exists, else
    None (the section is read only by the motion that uses it)."""
    if trajectory != "validation" or "simulation" not in cfg:
        return None
    return simulation_settings(cfg["simulation"])


def scenario_of(design: Design, cfg: dict[str, Any], args: argparse.Namespace) -> tuple[Any, float]:
    """The motion ``--trajectory`` names (Eq. 30, the validation motion, [simulation.motion] or a CSV file) at
    ``--fps``, with its slowdown (``--slowdown`` or the motion's default); for ``record`` and ``view``."""
    from ..config import motion_source
    from ..viz import scenario_motion  # deferred: meshcat is slow to import

    return scenario_motion(
        design,
        simulation_of(cfg, args.trajectory),
        args.trajectory,
        fps=args.fps,
        slowdown=args.slowdown,
        motion=motion_source(cfg, args.trajectory),
    )


def write_output(output: str | None, text: str) -> None:
    """``text`` to standard output (``output`` None or ``-``) or atomically to the file ``output``."""
    if output in (None, "-"):
        sys.stdout.write(text)
        sys.stdout.flush()
    else:
        atomic_write_text(output, text)
