"""``spm-pin simulate CONFIG --out DIR [--trajectory validation|1|2|motion|FILE.csv] [--forward]``: simulate a
design.

``validation`` (default): the paper's validation motion (Sec. 5.1, Tables 1 and 2, Fig. 7): constant input
speeds from an initial orientation ([simulation] section, see :class:`spm_pin.dynamics.SimulationSettings`),
forward kinematics along time on one assembly branch, closed-loop inverse dynamics with the external moment.
``1`` / ``2``: the Eq. 30 trajectories over t in [0, 2 pi] s (``--samples``), external moment ``--moment``
(default the paper's [5, 5, 5] N m). ``motion``: the point-to-point motion of [simulation.motion] (the
geodesic between two orientations, cubic or quintic rest-to-rest profile). ``FILE.csv``: the orientations of
a motion file (``t,phi,theta,sigma`` [s, deg], optionally the rates ``wx,wy,wz,ax,ay,az``; see
:mod:`spm_pin.config.motion_file`); both with their inputs by inverse kinematics in the design's working
modes and the external moment ``--moment`` (default [simulation.motion] external_moment, resp. zero).
``--forward`` also integrates the torque-driven closed-loop dynamics (``pin.constraintDynamics``) from the
first state with the inverse-dynamics torques (optionally with a PD
on the inputs, ``--pd KP KD``) and writes ``forward.csv`` and its tracking error and closure drift in
``summary.json``. Writes, each file atomically:

- ``DIR/trajectory.csv``: ``t,theta1,theta2,theta3,phi,theta,sigma,tau1,tau2,tau3`` (s, rad, N m; theta =
  tilt, tau = actuator torques including the external moment, Eq. 18);
- ``DIR/motion.png``: platform angles and actuator torques against time (like Fig. 7);
- ``DIR/summary.json``: serial singularities met (leg changing working mode), a parallel singularity that
  stopped the motion (``on_singularity = "truncate"``), loop-closure residual of the motion, torque peaks, the
  peaks of the SPM's reaction wrench on its base (``base_wrench``; with a [mount] section, under the gravity
  of the host's nominal configuration: :func:`spm_pin.mount.simulation_base_wrench`).

Errors (unreachable orientation, parallel singularity with ``on_singularity = "error"``, bad config or motion
file) are raised before anything is written.
"""

from __future__ import annotations

import argparse
import io
import json
import sys
from pathlib import Path

import numpy as np

from ..config import motion_source, mount_settings, simulation_settings
from ..design import Design
from ..dynamics import (
    PointToPointMotion,
    ReplayResult,
    SampledMotion,
    TorqueResult,
    Trajectory,
    ValidationResult,
    cached_model,
    eq30_trajectory,
    inverse_dynamics,
    replay_forward,
    user_trajectory,
    validation_motion,
)
from ..errors import ConfigError
from ..kinematics import jacobians, normalized_det_a, u_axes, v_axes, w_axes
from ..mount import simulation_base_wrench
from ._common import add_design_arguments, design_and_config, finite_float

NAME = "simulate"
HELP = (
    "simulate a design: the validation motion (Sec. 5.1), an Eq. 30 trajectory or a user-defined motion, torques "
    "and forward dynamics"
)

CSV_HEADER = "t,theta1,theta2,theta3,phi,theta,sigma,tau1,tau2,tau3"
#: largest integration step of ``--forward`` [s]; the output samples are split into substeps
MAX_FORWARD_STEP = 1e-3
#: exit status when the forward replay diverged (outputs are written up to the divergence)
EXIT_DIVERGED = 3


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """CONFIG (with [simulation]), the design flags and --out DIR."""
    add_design_arguments(parser, config_required=False)
    parser.add_argument("--out", required=True, type=Path, metavar="DIR", help="output directory")
    parser.add_argument(
        "--trajectory",
        default="validation",
        metavar="validation|1|2|motion|FILE.csv",
        help="validation: constant input speeds of [simulation] (default); 1, 2: the Eq. 30 trajectories; "
        "motion: the point-to-point motion of [simulation.motion]; FILE.csv: a motion file (t,phi,theta,sigma "
        "[s, deg], optionally wx,wy,wz,ax,ay,az [rad/s, rad/s^2])",
    )
    parser.add_argument("--samples", type=int, default=629, help="samples over [0, 2 pi] s for --trajectory 1|2")
    parser.add_argument(
        "--moment", type=finite_float, nargs=3, metavar=("MX", "MY", "MZ"), help="external moment [N m], base frame"
    )
    parser.add_argument("--forward", action="store_true", help="also integrate the torque-driven forward dynamics")
    parser.add_argument(
        "--pd",
        type=finite_float,
        nargs=2,
        metavar=("KP", "KD"),
        default=(0.0, 0.0),
        help="PD on the inputs for --forward [N m/rad, N m s/rad]",
    )


def csv_text(result: ValidationResult) -> str:
    """The trajectory table (header :data:`CSV_HEADER`), one row per sample."""
    tr = result.trajectory
    return _table(tr.t, tr.theta_in, tr.orientation, result.torques.tau)


def _table(t: np.ndarray, theta_in: np.ndarray, orientation: np.ndarray, tau: np.ndarray) -> str:
    table = np.column_stack([t, theta_in, orientation, tau])
    buf = io.StringIO()
    np.savetxt(buf, table, delimiter=",", fmt="%.10g", header=CSV_HEADER, comments="")
    return buf.getvalue()


def write_plot(result: ValidationResult, path: Path | io.BytesIO) -> None:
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


def _motion_result(design: Design, traj: Trajectory, moment: tuple[float, ...]) -> ValidationResult:
    """A motion with its inverse dynamics, in the shape of a validation result (no singularity events)."""
    torques: TorqueResult = inverse_dynamics(cached_model(design), traj, moment)
    v, w = v_axes(design, traj.theta_in), w_axes(design, traj.Q)
    _, b = jacobians(v, w, u_axes(design))
    return ValidationResult(traj, torques, [], None, b, normalized_det_a(v, w))


def _eq30_result(design: Design, which: int, samples: int, moment: tuple[float, ...]) -> ValidationResult:
    """An Eq. 30 trajectory with its inverse dynamics."""
    if samples < 2:
        raise ConfigError("--samples", f"must be >= 2, got {samples}")
    return _motion_result(design, eq30_trajectory(design, which, samples), moment)


def _user_result(
    design: Design, motion: SampledMotion | PointToPointMotion, moment: tuple[float, ...]
) -> ValidationResult:
    """A user-defined motion with its inverse dynamics."""
    return _motion_result(design, user_trajectory(design, motion), moment)


def _rates_of(motion: SampledMotion | PointToPointMotion) -> str:
    if isinstance(motion, PointToPointMotion):
        return "closed form"
    return "given" if motion.has_rates else "interpolated"


def run(args: argparse.Namespace) -> int:
    """Simulate and write the outputs; returns 0. Everything is computed before anything is written."""
    design, cfg = design_and_config(args)
    mount = mount_settings(cfg)
    user = motion_source(cfg, args.trajectory)
    if user is not None:
        if args.moment is not None:
            moment: tuple[float, ...] = tuple(args.moment)
        else:
            moment = user.external_moment if isinstance(user, PointToPointMotion) else (0.0, 0.0, 0.0)
        if args.forward and isinstance(user, SampledMotion):
            steps = np.diff(user.t)
            if np.ptp(steps) > 1e-6 * float(np.mean(steps)):
                raise ConfigError(
                    "--forward",
                    f"needs uniformly spaced times; the steps of {user.source} vary from {steps.min():.6g} to "
                    f"{steps.max():.6g} s",
                )
        result = _user_result(design, user, moment)
    elif args.trajectory == "validation":
        if "simulation" not in cfg:
            raise ConfigError(
                "simulation", "the validation motion needs a [simulation] section (or --trajectory 1|2|motion|FILE.csv)"
            )
        settings = simulation_settings(cfg["simulation"])
        if args.moment is not None:
            from dataclasses import replace

            settings = replace(settings, external_moment=tuple(args.moment))
        result = validation_motion(design, settings)
        moment = settings.external_moment
    else:
        moment = tuple(args.moment) if args.moment is not None else (5.0, 5.0, 5.0)
        result = _eq30_result(design, int(args.trajectory), args.samples, moment)
    info = summary(result, design)
    info["trajectory"] = args.trajectory
    info["external_moment_Nm"] = list(moment)
    info["base_wrench"] = simulation_base_wrench(cached_model(design), result.trajectory, moment, mount)
    if user is not None:
        info["rates"] = _rates_of(user)
    replay: ReplayResult | None = None
    if args.forward:
        dt_out = float(result.trajectory.t[1] - result.trajectory.t[0])
        substeps = max(1, int(np.ceil(dt_out / MAX_FORWARD_STEP - 1e-9)))  # integrate at <= 1 ms
        replay = replay_forward(design, result.trajectory, result.torques, moment, tuple(args.pd), substeps)
        info["forward"] = replay.summary()
    # everything is computed (the plot rendered in memory) before the first file is written
    files: dict[str, bytes] = {"trajectory.csv": csv_text(result).encode()}
    if replay is not None:
        f = replay.forward
        from ..kinematics import orientation_angles

        files["forward.csv"] = _table(
            f.t[::substeps], f.theta_in[::substeps], orientation_angles(f.Q[::substeps]), f.tau[::substeps]
        ).encode()
    png = io.BytesIO()
    write_plot(result, png)
    files["motion.png"] = png.getvalue()
    files["summary.json"] = (json.dumps(info, indent=2, allow_nan=False) + "\n").encode()
    out: Path = args.out
    from ..atomic import atomic_write_bytes

    for name, data in files.items():
        atomic_write_bytes(out / name, data)
    if replay is not None:
        fs = info["forward"]
        print(
            f"forward dynamics: max input error {fs['max_input_error_rad']:.2e} rad, platform error "
            f"{fs['max_orientation_error_rad']:.2e} rad, closure drift {fs['max_closure_drift_m']:.1e} m / "
            f"{fs['max_closure_drift_rad']:.1e} rad, PD share {fs['pd_share']:.1e}"
        )
        lost = fs["diverged_at_s"] if fs["diverged_at_s"] is not None else fs["tracking_lost_at_s"]
        if lost is not None:
            print(
                f"spm-pin simulate: forward dynamics lost the prescribed motion at t = {lost:.4f} s (inputs off by "
                "more than 0.01 rad; an open-loop replay is unstable: the external moment acts as a negative "
                "stiffness); try --pd 50 2",
                file=sys.stderr,
            )
            print(f"wrote {', '.join(str(out / n) for n in files)}")
            return EXIT_DIVERGED
    for ev in result.serial_events:
        print(
            f"serial singularity: leg {ev['leg']} changes working mode {ev['from_mode']:+d} -> "
            f"{ev['to_mode']:+d} at t = {ev['time']:.4f} s"
        )
    if result.parallel_event is not None:
        print(f"stopped: {result.parallel_event['message']}")
    print(f"wrote {', '.join(str(out / n) for n in files)}")
    return 0
