"""``spm-pin record``: a self-contained HTML animation of a design along a trajectory (no browser needed).

    spm-pin record CONFIG.toml --trajectory 1 --out anim.html
    spm-pin record CONFIG.toml --trajectory validation --out val.html --png poster.png --frames frames/
    spm-pin record CONFIG.toml --trajectory motion.csv --out mine.html     # a motion file (t,phi,theta,sigma)

The HTML inlines meshcat's JavaScript and needs no network. ``--png`` and ``--frames`` render pictures with
headless Chromium (Debian package ``chromium``).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ._common import add_design_arguments, design_and_config, finite_float, positive_float, scenario_of

NAME = "record"
HELP = "record a self-contained HTML animation of a design along a trajectory (optionally PNGs)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``record``."""
    add_design_arguments(parser, config_required=True)
    parser.add_argument(
        "--trajectory",
        required=True,
        metavar="1|2|validation|motion|FILE.csv",
        help="Eq. 30 trajectory 1 or 2 (one period, 2 pi s), the config's [simulation] motion (validation) or "
        "[simulation.motion] (motion), or a motion file (t,phi,theta,sigma [s, deg])",
    )
    parser.add_argument("--out", required=True, metavar="HTML", help="the HTML animation to write")
    parser.add_argument("--png", metavar="PNG", help="also render a poster picture (headless Chromium)")
    parser.add_argument(
        "--poster-time",
        type=finite_float,
        metavar="S",
        help="animation time of the poster [s] (default: a quarter of the animation)",
    )
    parser.add_argument("--frames", metavar="DIR", help="also render every frame as DIR/frame_NNNNN.png")
    parser.add_argument("--fps", type=positive_float, default=30.0, help="frames per second of playback (default 30)")
    parser.add_argument(
        "--duration", type=positive_float, metavar="S", help="motion time to record [s] (default: the whole trajectory)"
    )
    parser.add_argument(
        "--slowdown",
        type=positive_float,
        metavar="X",
        help="playback time per motion time (default 1; validation: >= 4 s of playback)",
    )
    parser.add_argument("--no-axes", action="store_true", help="do not draw the joint axes u_i, v_i, w_i")
    parser.add_argument(
        "--size", type=int, nargs=2, default=(960, 720), metavar=("W", "H"), help="picture size [px] (default 960 720)"
    )


def run(args: argparse.Namespace) -> int:
    """Record; print what was written (sizes, frame rates, render time)."""
    from ..config import mount_settings
    from ..errors import ConfigError
    from ..mount import scene_urdf
    from ..viz import load_visual_model, record_design

    w, h = args.size
    if not (16 <= w <= 8192 and 16 <= h <= 8192):
        raise ConfigError("--size", f"W and H must lie in [16, 8192] px, got {w} {h}")
    design, cfg = design_and_config(args)
    mount = mount_settings(cfg)  # [mount]: the SPM on its host robot, the host at its nominal configuration
    trajectory, slowdown = scenario_of(design, cfg, args)
    span = float(trajectory.t[-1] - trajectory.t[0])
    if args.duration is not None and args.duration > span + 1e-9:
        raise ConfigError(
            "--duration", f"must lie in (0, {span:.4g}] s (the length of the motion), got {args.duration:g}"
        )

    def log(msg: str) -> None:
        print(f"spm-pin record: {msg}", file=sys.stderr)

    res = record_design(
        design,
        trajectory,
        args.out,
        png=args.png,
        frames_dir=args.frames,
        fps=args.fps,
        duration=args.duration,
        slowdown=slowdown,
        poster_time=args.poster_time,
        show_axes=not args.no_axes,
        title=f"spm_pin: trajectory {Path(args.trajectory).name}",
        window_size=tuple(args.size),
        log=log,
        vm=None if mount is None else load_visual_model(design, *scene_urdf(design, mount)),
    )
    print(
        f"wrote {res.html} ({res.size_bytes / 1e6:.2f} MB, {res.n_frames} frames at {res.fps:g} fps, "
        f"{res.duration:.2f} s of playback, {res.motion_fps:g} frames per second of motion, "
        f"closure residual {max(res.closure_error):.1e})"
    )
    if res.png is not None:
        print(f"wrote {res.png}")
    if res.frames_dir is not None:
        print(f"wrote {len(res.frame_files)} frames to {res.frames_dir}")
    if res.png is not None or res.frames_dir is not None:
        print(f"rendering took {res.render_seconds:.1f} s")
    return 0
