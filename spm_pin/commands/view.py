"""``spm-pin view``: live 3D view of a design in meshcat, playing a trajectory in a loop until Ctrl-C.

    spm-pin view CONFIG.toml                      # Eq. 30 trajectory 1
    spm-pin view CONFIG.toml --trajectory validation
    spm-pin view CONFIG.toml --trajectory motion.csv        # a motion file (t,phi,theta,sigma)

Starts meshcat's server (a subprocess on 127.0.0.1), prints the URL to open, and ends the server when
the command ends (Ctrl-C, SIGTERM, SIGHUP or an error).
"""

from __future__ import annotations

import argparse
import signal
import sys
from types import FrameType

from ._common import add_design_arguments, design_and_config, positive_float, scenario_of

NAME = "view"
HELP = "live 3D view of a design in meshcat (plays a trajectory in a loop; Ctrl-C ends)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``view``."""
    add_design_arguments(parser, config_required=True)
    parser.add_argument(
        "--trajectory",
        default="1",
        metavar="1|2|validation|motion|FILE.csv",
        help="motion to play (default 1): an Eq. 30 trajectory, [simulation] (validation), [simulation.motion] "
        "(motion) or a motion file",
    )
    parser.add_argument("--fps", type=positive_float, default=30.0, help="frames per second (default 30)")
    parser.add_argument("--slowdown", type=positive_float, metavar="X", help="playback time per motion time")
    parser.add_argument("--loops", type=int, metavar="N", help="stop after N loops (default: until Ctrl-C)")
    parser.add_argument("--no-axes", action="store_true", help="do not draw the joint axes u_i, v_i, w_i")


def _raise_interrupt(signum: int, frame: FrameType | None) -> None:
    raise KeyboardInterrupt


def run(args: argparse.Namespace) -> int:
    """Start meshcat, load the scene, play the motion until Ctrl-C; the server is terminated on exit."""
    from ..config import mount_settings
    from ..mount import scene_urdf
    from ..viz import build_scene, load_visual_model, meshcat_server, motion_frames, play_loop

    design, cfg = design_and_config(args)
    mount = mount_settings(cfg)  # [mount]: the SPM on its host robot, the host at its nominal configuration
    trajectory, slowdown = scenario_of(design, cfg, args)
    vm = load_visual_model(design) if mount is None else load_visual_model(design, *scene_urdf(design, mount))
    frames = motion_frames(vm, trajectory.t, trajectory.Q, trajectory.theta_in, fps=args.fps, slowdown=slowdown)
    previous = {sig: signal.signal(sig, _raise_interrupt) for sig in (signal.SIGTERM, signal.SIGHUP)}
    try:
        with meshcat_server() as viewer:
            scene = build_scene(design, viewer, vm=vm, show_axes=not args.no_axes, framing_q=frames.q)
            print(f"meshcat: open {viewer.url()}", flush=True)
            print(
                f"playing trajectory {args.trajectory}: {len(frames.t)} frames at {frames.fps:g} fps "
                f"(slowdown {frames.slowdown:g}); Ctrl-C to stop",
                file=sys.stderr,
                flush=True,
            )
            play_loop(scene, frames, loops=args.loops)
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    return 0
