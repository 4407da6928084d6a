"""``spm-pin evaluate``: objectives, constraints g1-g8 and diagnostics of one design (Eq. 31)."""

from __future__ import annotations

import argparse
import json
import math
from collections.abc import Mapping
from typing import Any

from ..config import check_keys, evaluation_settings, get_float, get_str
from ..errors import ConfigError
from ..evaluate import Evaluation, Evaluator, paper_reference
from ._common import add_design_arguments, design_and_config

NAME = "evaluate"
HELP = "objectives (mass, MGCI), constraints g1-g8 and diagnostics of one design (paper Eq. 31)"

_PAPER_KEYS = ("name", "mass", "mgci", "min_inverse_condition")
_MEANING = {
    "g1": "R sin(alpha1) >= R0 (general: R sin(gamma))",
    "g2": "sliding-unit gap >= gap_min",
    "g3": "whole workspace reachable",
    "g4": "min 1/kappa >= limit",
    "g5": "translation <= max_translation",
    "g6": "rotation <= max_rotation",
    "g7": "actuator torque <= T_max",
    "g8": "clearance between links >= min_clearance",
}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """CONFIG and/or the design flags, ``--json``, ``--paper``, ``--moment-set``."""
    add_design_arguments(parser)
    parser.add_argument("--json", action="store_true", help="print the evaluation as JSON")
    parser.add_argument(
        "--paper",
        action="store_true",
        help="show the paper's Table 5 values side by side (from [paper] or matched by the variables)",
    )
    parser.add_argument("--moment-set", choices=("box", "axes"), help="override [stiffness] moment_set")


def _paper_values(
    cfg: Mapping[str, Any], design: Any, wanted: bool, overridden: bool = False
) -> tuple[str, dict[str, float]] | None:
    """The paper's values to print beside the evaluation: the config's [paper] table (unless design flags
    changed the design away from it), else the Table 5 entry the design matches (with ``--paper``)."""
    tab = cfg.get("paper")
    if tab is not None:
        if not isinstance(tab, Mapping):
            raise ConfigError("paper", "must be a table")
        check_keys(tab, _PAPER_KEYS, "paper")
        vals = {k: get_float(tab, k, "paper", lo=0.0) for k in _PAPER_KEYS[1:] if k in tab}
        name = get_str(tab, "name", "paper", "paper")
        ref = paper_reference(design)
        if ref is not None or not overridden:
            return name, vals
        # the design flags changed the config's design: its [paper] row no longer describes it
    if not wanted:
        return None
    ref = paper_reference(design)
    if ref is None:
        raise ConfigError("--paper", "the design is none of the paper's Table 5 designs; give a [paper] table")
    return ref


def _num(v: Any, fmt: str = ".4f") -> str:
    if v is None:
        return "-"
    if isinstance(v, float) and not math.isfinite(v):
        return str(v)
    return format(v, fmt)


def render_text(ev: Evaluation, paper: tuple[str, dict[str, float]] | None = None) -> str:
    """A readable table of an evaluation (and the paper's values)."""
    d = ev.diagnostics
    x = ev.variables
    lines = [
        f"design: alpha1 {x[0]:.4f} deg, alpha2 {x[1]:.4f} deg, beta {x[2]:.4f} deg, a {x[3]:.5f} m, R {x[4]:.5f} m"
        + (f", gamma {x[5]:.4f} deg (general)" if len(x) > 5 else "")
    ]
    pv = paper[1] if paper else {}
    head = f"{'quantity':<28}{'spm_pin':>12}" + (f"{'paper ' + paper[0]:>16}" if paper else "")
    lines += ["", head, "-" * len(head)]

    def row(label: str, val: Any, ref: Any = None, fmt: str = ".4f") -> None:
        lines.append(f"{label:<28}{_num(val, fmt):>12}" + (f"{_num(ref, fmt):>16}" if paper else ""))

    row("mass m_spm [kg]", ev.mass, pv.get("mass"), ".3f")
    row("MGCI", ev.mgci, pv.get("mgci"), ".3f")
    row("min 1/kappa", d.min_inverse_condition, pv.get("min_inverse_condition"), ".3f")
    lines += ["", f"{'constraint':<10}{'value':>12}  {'status':<10}meaning", "-" * 60]
    for name, val in ev.constraint_values.items():
        if val is None and name == "g2" and len(x) > 5:
            status = "n/a"
        elif name not in ev.active:
            status = "inactive"
        else:
            status = "VIOLATED" if (val or 0.0) > 0.0 else "ok"
        lines.append(f"{name:<10}{_num(val, '+.4f'):>12}  {status:<10}{_MEANING[name]}")
    lines += [
        "",
        f"feasible: {'yes' if ev.feasible else 'no'}"
        + (f" (violated: {', '.join(ev.violated)})" if ev.violated else ""),
        "",
        "diagnostics:",
    ]
    lines.append(
        f"  GCI ({d.gci_measure}) {d.gci:.4f}; min 1/kappa {d.min_inverse_condition:.4f} at (phi, tilt, sigma) "
        f"= {_deg(d.at_min_inverse_condition_deg)} deg"
    )
    if d.min_gap_deg is not None:
        lines.append(f"  min sliding-unit gap {d.min_gap_deg:.3f} deg at {_deg(d.at_min_gap_deg)} deg")
    base = (
        f"R sin(alpha1) {d.R_sin_alpha1_m:.5f} m"
        if d.R_sin_gamma_m is None
        else f"R sin(gamma) {d.R_sin_gamma_m:.5f} m"
    )
    lines.append(
        f"  {base}; unreachable grid points {d.unreachable_points}, max closure miss {d.max_closure_miss_rad:.4g} rad"
    )
    if d.max_translation_m is not None:
        lines.append(
            f"  worst deflections ({d.moment_set}): translation {d.max_translation_m * 1e3:.4f} mm at "
            f"{_deg(d.at_max_translation_deg)} deg, rotation {d.max_rotation_rad:.5f} rad at "
            f"{_deg(d.at_max_rotation_deg)} deg"
        )
    if d.max_torque_Nm is not None:
        per = [math.nan if p is None else p for p in (d.max_torque_per_trajectory_Nm or (None, None))]
        lines.append(
            f"  max actuator torque {d.max_torque_Nm:.3f} N m on trajectory {d.max_torque_trajectory}, "
            f"leg {d.max_torque_leg}, t = {d.max_torque_time_s:.3f} s "
            f"(per trajectory {per[0]:.3f}, {per[1]:.3f} N m)"
        )
    if d.clearance_m is not None:
        if d.clearance_clipped == "above":
            lines.append(f"  clearance above {d.clearance_m * 1e3:.3f} mm (the window of g8)")
        else:
            where = (
                f"trajectory {d.clearance_trajectory}, t = {d.clearance_time_s:.3f} s"
                if d.clearance_trajectory is not None
                else f"{_deg(d.at_clearance_deg)} deg"
            )
            deeper = " or less (a deeper penetration)" if d.clearance_clipped == "below" else ""
            bodies = " - ".join(d.clearance_bodies or ())
            lines.append(f"  clearance {d.clearance_m * 1e3:.3f} mm{deeper} between {bodies} at {where}")
    if d.note:
        lines.append(f"  note: {d.note}")
    return "\n".join(lines)


def _deg(v: Any) -> str:
    return "(" + ", ".join(f"{x:.1f}" for x in v) + ")" if v is not None else "-"


def run(args: argparse.Namespace) -> int:
    """Evaluate and print."""
    design, cfg = design_and_config(args)
    overridden = bool(args.config) and any(
        getattr(args, n, None) is not None
        for n in ("alpha1", "alpha2", "beta", "a", "R", "working_mode", "architecture", "gamma")
    )
    if args.moment_set:
        cfg = dict(cfg)
        cfg["stiffness"] = {**cfg.get("stiffness", {}), "moment_set": args.moment_set}
    settings = evaluation_settings(cfg, coaxial=design.is_coaxial)
    paper = _paper_values(cfg, design, args.paper, overridden)
    ev = Evaluator(settings, design).evaluate(design)
    if args.json:
        out = ev.to_dict()
        if paper is not None:
            out["paper"] = {"name": paper[0], **paper[1]}
        print(json.dumps(out, indent=2, allow_nan=False))
    else:
        print(render_text(ev, paper))
    return 0
