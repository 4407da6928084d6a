"""``spm-pin kinematics``: inverse and forward kinematics, Jacobians and dexterity of a design.

``--orientation PHI THETA SIGMA`` (degrees): input angles for the design's working mode, the axes, A, B, J and
1/kappa(J) there. ``--inputs T1 T2 T3`` (degrees): every assembly (forward kinematics) with its working modes.
Always: the dexterity over the workspace grid (min and mean of 1/kappa, MGCI, reachability).
"""

from __future__ import annotations

import argparse
import json
from typing import Any

import numpy as np

from .. import kinematics as kin
from ..errors import ConfigError
from ._common import add_design_arguments, add_orientation_argument, design_and_config, finite_float

NAME = "kinematics"
HELP = "inverse/forward kinematics, Jacobians and dexterity (1/kappa, MGCI) of a design"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """CONFIG or design flags; --orientation, --inputs, --grid, --json."""
    add_design_arguments(parser)
    add_orientation_argument(parser, "for the pose")
    parser.add_argument("--inputs", type=finite_float, nargs=3, metavar=("T1", "T2", "T3"), help="input angles [deg]")
    parser.add_argument(
        "--grid",
        type=int,
        nargs=3,
        metavar=("N_PHI", "N_TILT", "N_SIGMA"),
        default=(12, 10, 12),
        help="workspace grid (tilt 0..--tilt-max inclusive)",
    )
    parser.add_argument("--tilt-max", type=finite_float, default=45.0, metavar="DEG", help="workspace tilt [deg]")
    parser.add_argument(
        "--torsion-max",
        type=finite_float,
        default=180.0,
        metavar="DEG",
        help="workspace torsion range +-DEG (default 180: the full circle)",
    )
    parser.add_argument("--json", action="store_true", help="print JSON")


def _pose(design: Any, ori_deg: np.ndarray) -> dict[str, Any]:
    ori = np.radians(ori_deg)
    theta = kin.solve_ik(design, ori)  # raises UnreachableError naming the orientation
    Q = kin.orientation_matrix(*ori)
    v, w, u = kin.v_axes(design, theta[None]), kin.w_axes(design, Q), kin.u_axes(design)
    A, b = kin.jacobians(v, w, u)
    J = kin.kinematic_jacobian(v, w, u)
    return {
        "orientation_deg": ori_deg.tolist(),
        "working_mode": list(design.working_mode),
        "theta_in_deg": np.degrees(theta).tolist(),
        "Q": Q[0].tolist(),
        "u": u.tolist(),
        "v": v[0].tolist(),
        "w": w[0].tolist(),
        "A": A[0].tolist(),
        "b": b[0].tolist(),
        "J": J[0].tolist(),
        "inverse_condition": float(kin.inverse_condition(J)[0]),
        "unit_gap_deg": float(np.degrees(kin.min_unit_gap(theta[None])[0])) if design.is_coaxial else None,
    }


def _assemblies(design: Any, inputs_deg: np.ndarray) -> list[dict[str, Any]]:
    theta = np.radians(inputs_deg)
    sols = kin.forward_kinematics(design, theta)
    out = []
    for Q in sols:
        v, w, u = kin.v_axes(design, theta[None]), kin.w_axes(design, Q[None]), kin.u_axes(design)
        _, b = kin.jacobians(v, w, u)
        out.append(
            {
                "orientation_deg": np.degrees(kin.orientation_angles(Q[None])[0]).tolist(),
                "working_mode": [int(x) for x in np.sign(b[0])],
                "inverse_condition": float(kin.inverse_condition(kin.kinematic_jacobian(v, w, u))[0]),
            }
        )
    return out


def _workspace(
    design: Any, grid: tuple[int, int, int], tilt_max_deg: float, torsion_max_deg: float = 180.0
) -> dict[str, Any]:
    if min(grid) < 1:
        raise ConfigError("--grid", f"needs three counts >= 1, got {list(grid)}")
    if not 0.0 <= tilt_max_deg < 180.0:
        raise ConfigError("--tilt-max", f"must lie in [0, 180) deg, got {tilt_max_deg:g}")
    if not 0.0 < torsion_max_deg <= 180.0:
        raise ConfigError("--torsion-max", f"must lie in (0, 180] deg, got {torsion_max_deg:g}")
    g = kin.workspace_grid(*grid, tilt_max=np.radians(tilt_max_deg), torsion_max=np.radians(torsion_max_deg))
    ik = kin.inverse_kinematics(design, kin.orientation_matrix(*g.T))
    ic = kin.inverse_condition(kin.kinematic_jacobian(ik.v, ik.w, kin.u_axes(design)))
    ic = np.where(ik.reachable, ic, 0.0)
    k = int(np.argmin(ic))
    return {
        "grid": list(grid),
        "tilt_max_deg": tilt_max_deg,
        "torsion_max_deg": torsion_max_deg,
        "reachable_fraction": float(np.mean(ik.reachable)),
        "min_inverse_condition": float(ic[k]),
        "at_orientation_deg": np.degrees(g[k]).tolist(),
        "gci": float(np.mean(ic)),
        "mgci": float(1.0 - np.mean(ic)),
        "min_unit_gap_deg": float(np.degrees(kin.min_unit_gap(ik.theta_in).min())) if design.is_coaxial else None,
    }


def run(args: argparse.Namespace) -> int:
    """Print the kinematics report; returns 0."""
    design, _ = design_and_config(args)
    report: dict[str, Any] = {"design": design.degrees | {"working_mode": list(design.working_mode)}}
    report["pose"] = _pose(design, np.asarray(args.orientation, dtype=float))
    if args.inputs is not None:
        report["assemblies"] = _assemblies(design, np.asarray(args.inputs, dtype=float))
    report["workspace"] = _workspace(design, tuple(args.grid), float(args.tilt_max), float(args.torsion_max))
    if args.json:
        print(json.dumps(report, indent=2))
        return 0
    p = report["pose"]
    print(f"orientation (phi, tilt, sigma) = {fmt(p['orientation_deg'])} deg, working mode {p['working_mode']}")
    print(f"  input angles theta_in = {fmt(p['theta_in_deg'])} deg")
    gap = "" if p["unit_gap_deg"] is None else f", unit gap {p['unit_gap_deg']:.2f} deg"
    print(f"  b = {fmt(p['b'], '.4f')}, 1/kappa(J) = {p['inverse_condition']:.4f}{gap}")
    print("  J = B^-1 A =")
    for row in p["J"]:
        print(f"    [{fmt(row, '10.4f')}]")
    if "assemblies" in report:
        print(f"assemblies of theta_in = {fmt(args.inputs)} deg: {len(report['assemblies'])}")
        for s in report["assemblies"]:
            print(
                f"  (phi, tilt, sigma) = {fmt(s['orientation_deg'], '8.3f')} deg, modes {s['working_mode']}, "
                f"1/kappa = {s['inverse_condition']:.4f}"
            )
    ws = report["workspace"]
    gap = "" if ws["min_unit_gap_deg"] is None else f", min unit gap {ws['min_unit_gap_deg']:.2f} deg"
    print(
        f"workspace {ws['grid'][0]} x {ws['grid'][1]} x {ws['grid'][2]} (tilt <= {ws['tilt_max_deg']:g} deg): "
        f"reachable {100 * ws['reachable_fraction']:.1f} %, min 1/kappa {ws['min_inverse_condition']:.4f} at "
        f"{fmt(ws['at_orientation_deg'], '.1f')} deg, MGCI {ws['mgci']:.4f}{gap}"
    )
    return 0


def fmt(values: Any, spec: str = ".3f") -> str:
    """Numbers joined by ', ' with a format spec."""
    return ", ".join(format(float(x), spec) for x in values)
