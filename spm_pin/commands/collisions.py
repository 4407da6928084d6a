"""``spm-pin collisions``: the clearance between the links of a design over the workspace and the Eq. 30
trajectories (coal's distances between the collision shapes of its URDF; docs/model.md, 'The clearance
model')."""

from __future__ import annotations

import argparse
import json
from typing import Any

from ..config import evaluation_settings
from ..evaluate import ClearanceReport, ClearanceSite, Evaluator
from ._common import add_design_arguments, design_and_config

NAME = "collisions"
HELP = "clearance between the links over the workspace and the Eq. 30 trajectories (coal), and g8"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """CONFIG and/or the design flags, ``--json``."""
    add_design_arguments(parser)
    parser.add_argument("--json", action="store_true", help="print the clearances as JSON")


def _where(s: ClearanceSite) -> str:
    if s.trajectory is not None:
        return f"trajectory {s.trajectory}, t = {s.time_s:.3f} s"
    return "(" + ", ".join(f"{v:.1f}" for v in s.orientation_deg) + ") deg"


def report_dict(rep: ClearanceReport, min_clearance: float, classes: tuple[str, ...], variables: Any) -> dict:
    """The JSON of a report: the minimum over ``classes``, g8, and every body pair's minimum."""
    m = rep.minimum
    return {
        "variables": variables,
        "min_clearance_m": min_clearance,
        "clearance_pairs": list(classes),
        "clearance_m": None if m is None else m.clearance_m,
        "g8": None if m is None else 1.0 - m.clearance_m / min_clearance,
        "minimum": None if m is None else m.to_dict(),
        "pairs": [s.to_dict() for s in rep.per_pair],
        "grid_points": rep.n_grid,
        "trajectory_samples": rep.n_trajectory,
        "configurations": rep.n_configurations,
        "distances": rep.n_distances,
    }


def render_text(rep: ClearanceReport, min_clearance: float, classes: tuple[str, ...]) -> str:
    """A readable table of a report."""
    m = rep.minimum
    lines = [
        f"clearance over {rep.n_grid} grid points and {rep.n_trajectory} Eq. 30 samples "
        f"(g8's pairs: {', '.join(classes)}; min_clearance {min_clearance * 1e3:.3f} mm)",
        "",
    ]
    if m is None:
        lines.append("minimum clearance: no pair of g8's classes is measured")
    else:
        state = (
            "PENETRATION" if m.clearance_m < 0.0 else ("below min_clearance" if m.clearance_m < min_clearance else "ok")
        )
        lines += [
            f"minimum clearance {m.clearance_m * 1e3:+.3f} mm ({state}), g8 = {1.0 - m.clearance_m / min_clearance:+.4f}",
            f"  between {m.bodies[0]} and {m.bodies[1]} (shapes {m.shapes[0]}, {m.shapes[1]}; {m.pair_class})",
            f"  at {_where(m)}" + ("" if m.trajectory is None else f", orientation {_where_grid(m)}"),
        ]
    lines += ["", f"{'bodies':<30}{'class':<10}{'clearance [mm]':>15}  where", "-" * 86]
    for s in rep.per_pair:
        mark = "" if s.pair_class in classes else "  (not in g8)"
        pair = f"{s.bodies[0]} - {s.bodies[1]}"
        lines.append(f"{pair:<30}{s.pair_class:<10}{s.clearance_m * 1e3:>15.3f}  {_where(s)}{mark}")
    return "\n".join(lines)


def _where_grid(s: ClearanceSite) -> str:
    return "(" + ", ".join(f"{v:.1f}" for v in s.orientation_deg) + ") deg"


def run(args: argparse.Namespace) -> int:
    """Compute the clearances (exact, every body pair) and print them."""
    design, cfg = design_and_config(args)
    settings = evaluation_settings(cfg, coaxial=design.is_coaxial)
    cs = settings.constraints
    rep = Evaluator(settings, design).clearance(design, per_pair=True)
    if args.json:
        variables = dict(design.degrees)
        print(json.dumps(report_dict(rep, cs.min_clearance, cs.clearance_pairs, variables), indent=2, allow_nan=False))
    else:
        print(render_text(rep, cs.min_clearance, cs.clearance_pairs))
    return 0
