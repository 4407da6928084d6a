"""``spm-pin stiffness``: Cartesian stiffness at an orientation and worst deflections over the workspace."""

from __future__ import annotations

import argparse
import json
from collections.abc import Mapping
from typing import Any

import numpy as np

from ..config import section, stiffness_settings, workspace_settings
from ..stiffness import cartesian_compliance, cartesian_stiffness, worst_deflections
from ._common import add_design_arguments, add_orientation_argument, design_and_config

NAME = "stiffness"
HELP = "Cartesian stiffness K and compliance K^-1 at O (Appendix B) and worst deflections (Eqs. 27, 28)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """CONFIG, ``--orientation PHI THETA SIGMA`` [deg] (default home 0 0 0), ``--json``."""
    add_design_arguments(parser)
    add_orientation_argument(parser, "at which K is printed")
    parser.add_argument("--json", action="store_true", help="print the results as JSON")


def grid_from_config(cfg: Mapping[str, Any]) -> np.ndarray:
    """The workspace grid (n, 3) [rad] of a config's [workspace] table (default 12 x 10 x 12, tilt <= 45)."""
    return workspace_settings(section(cfg, "workspace")).grid()


def _matrix_text(M: np.ndarray) -> str:
    return "\n".join("  " + " ".join(f"{x: .4e}" for x in row) for row in M)


def run(args: argparse.Namespace) -> int:
    """Compute and print; errors are raised as :class:`spm_pin.errors.SpmError` subclasses."""
    design, cfg = design_and_config(args)
    settings = stiffness_settings(section(cfg, "stiffness"))
    grid = grid_from_config(cfg)
    ori_deg = [float(x) for x in args.orientation]
    ori = np.radians(ori_deg)
    K = cartesian_stiffness(design, settings, ori)[0]
    C = cartesian_compliance(design, settings, ori)[0]
    res = worst_deflections(design, settings, grid)
    at_t = np.degrees(res.at_translation)
    at_r = np.degrees(res.at_rotation)
    if args.json:
        out = {
            "orientation_deg": ori_deg,
            "stiffness": K.tolist(),
            "compliance": C.tolist(),
            "worst_deflection": {
                "translation_m": res.translation_m.tolist(),
                "rotation_rad": res.rotation_rad.tolist(),
                "at_orientation_deg": at_t.tolist(),
            },
            "moment_set": settings.moment_set,
        }
        print(json.dumps(out))
        return 0
    box = ", ".join(f"{m:g}" for m in settings.moment_box)
    print(f"design (deg, m): {design.degrees}")
    print(f"worst deflections over {len(grid)} workspace points, moments +-[{box}] N m ({settings.moment_set}):")
    t, r = res.translation_m, res.rotation_rad
    print(
        f"  translation [mm]: dx {1e3 * t[0]:.4f}  dy {1e3 * t[1]:.4f}  dz {1e3 * t[2]:.4f}"
        f"  (limit {1e3 * settings.max_translation:g}) at (phi, tilt, sigma) = "
        f"({at_t[0]:.1f}, {at_t[1]:.1f}, {at_t[2]:.1f}) deg"
    )
    print(
        f"  rotation [rad]:   rx {r[0]:.5f}  ry {r[1]:.5f}  rz {r[2]:.5f}"
        f"  (limit {settings.max_rotation:g}) at ({at_r[0]:.1f}, {at_r[1]:.1f}, {at_r[2]:.1f}) deg"
    )
    print(
        f"stiffness K at O, base frame, [translation; rotation] at orientation "
        f"({ori_deg[0]:g}, {ori_deg[1]:g}, {ori_deg[2]:g}) deg [N/m, N/rad, N m/rad]:"
    )
    print(_matrix_text(K))
    print("compliance K^-1 [m/N, 1/N, rad/(N m)]:")
    print(_matrix_text(C))
    return 0
