"""``spm-pin simulate CONFIG --out DIR``: the paper's validation motion (Sec. 5.1, Tables 1 and 2, Fig. 7).

Constant input speeds from an initial orientation ([simulation] section, see
:class:`spm_pin.dynamics.SimulationSettings`), forward kinematics along time on one assembly branch,
closed-loop inverse dynamics with the external moment. Writes, each file atomically:

- ``DIR/trajectory.csv``: ``t,theta1,theta2,theta3,phi,theta,sigma,tau1,tau2,tau3`` (s, rad, N m; theta =
  tilt, tau = actuator torques including the external moment, Eq. 18);
- ``DIR/motion.png``: platform angles and actuator torques against time (like Fig. 7);
- ``DIR/summary.json``: serial singularities met (leg changing working mode), a parallel singularity that
  stopped the motion (``on_singularity = "truncate"``), loop-closure residual of the motion, torque peaks.

Errors (unreachable initial orientation, parallel singularity with ``on_singularity = "error"``, bad
config) are raised before anything is written.
"""

from __future__ import annotations

import argparse
import io
import json
from pathlib import Path

import numpy as np

from ..design import Design
from ..dynamics import SimulationSettings, ValidationResult, cached_model, validation_motion
from ._common import add_design_arguments, atomic_write, atomic_write_text, design_and_config

NAME = "simulate"
HELP = "validation motion of paper Sec. 5.1: constant input speeds -> platform motion and actuator torques"

CSV_HEADER = "t,theta1,theta2,theta3,phi,theta,sigma,tau1,tau2,tau3"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """CONFIG (with [simulation]), the design flags and --out DIR."""
    add_design_arguments(parser, config_required=True)
    parser.add_argument("--out", required=True, type=Path, metavar="DIR", help="output directory")


def csv_text(result: ValidationResult) -> str:
    """The trajectory table (header :data:`CSV_HEADER`), one row per sample."""
    tr = result.trajectory
    table = np.column_stack([tr.t, tr.theta_in, tr.orientation, result.torques.tau])
    buf = io.StringIO()
    np.savetxt(buf, table, delimiter=",", fmt="%.10g", header=CSV_HEADER, comments="")
    return buf.getvalue()


def write_plot(result: ValidationResult, path: Path) -> None:
    """Two panels: platform angles (rad) and actuator torques (N m) against time."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    tr = result.trajectory
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(10, 4), constrained_layout=True)
    for k, name in enumerate(("phi", "theta (tilt)", "sigma")):
        ax1.plot(tr.t, tr.orientation[:, k], label=name)
    ax1.set(xlabel="t [s]", ylabel="angle [rad]", title="(a) motion of the mobile platform")
    for k in range(3):
        ax2.plot(tr.t, result.torques.tau[:, k], label=f"tau{k + 1}")
    ax2.set(xlabel="t [s]", ylabel="torque [N m]", title="(b) actuator torques")
    for ev in result.serial_events:
        for ax in (ax1, ax2):
            ax.axvline(ev["time"], color="0.6", lw=0.8, ls="--")
    for ax in (ax1, ax2):
        ax.grid(True, alpha=0.3)
        ax.legend()
    fig.savefig(path, format="png", dpi=120)
    plt.close(fig)


def summary(result: ValidationResult, design: Design) -> dict:
    """Events, closure residual of the tracked motion and torque peaks (JSON-ready)."""
    tr = result.trajectory
    spm = cached_model(design)
    res = spm.closure_residual(spm.configuration(tr.Q, tr.theta_in))
    return {
        "samples": len(tr),
        "t_end": float(tr.t[-1]),
        "serial_singularities": result.serial_events,
        "parallel_singularity": result.parallel_event,
        "min_abs_normalized_det_A": float(np.min(np.abs(result.det_a))),
        "closure_residual": {"position_m": res.max_position, "rotation_rad": res.max_rotation},
        "tau_max_abs": np.max(np.abs(result.torques.tau), axis=0).tolist(),
        "tau_a_max": result.torques.tau_a_max,
    }


def run(args: argparse.Namespace) -> int:
    """Run the validation motion and write the outputs; returns 0."""
    design, cfg = design_and_config(args)
    settings = SimulationSettings.from_table(cfg.get("simulation", {}))
    result = validation_motion(design, settings)  # errors are raised before anything is written
    info = summary(result, design)
    out: Path = args.out
    atomic_write_text(out / "trajectory.csv", csv_text(result))
    atomic_write(out / "motion.png", lambda p: write_plot(result, p))
    atomic_write_text(out / "summary.json", json.dumps(info, indent=2) + "\n")
    for ev in result.serial_events:
        print(
            f"serial singularity: leg {ev['leg']} changes working mode {ev['from_mode']:+d} -> "
            f"{ev['to_mode']:+d} at t = {ev['time']:.4f} s"
        )
    if result.parallel_event is not None:
        print(f"stopped: {result.parallel_event['message']}")
    print(f"wrote {out / 'trajectory.csv'}, {out / 'motion.png'}, {out / 'summary.json'}")
    return 0
