"""Recording a design's motion: a self-contained HTML animation and pictures by headless Chromium."""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import meshcat
import numpy as np
import pinocchio as pin

from .. import render
from ..atomic import atomic_write_text
from ..design import Design
from .motion import MotionFrames, make_animation, motion_frames
from .recorder import SceneRecorder
from .scene import SpmScene, VisualModel, build_scene, load_visual_model

__all__ = ["RecordResult", "recording_html", "record_design"]

#: from this many frames on, rendering them shows its progress (when a ``log`` is given)
PROGRESS_FRAMES = 10


@dataclass
class RecordResult:
    """What :func:`record_design` wrote.

    Attributes:
        html: path of the HTML animation.
        size_bytes: its size.
        n_frames: number of animation frames.
        fps: frames per second.
        duration: animation length [s of playback] ((n_frames - 1) / fps).
        motion_fps: frames per second of motion time (fps * slowdown).
        closure_error: largest closure residual over the frames ([m], [rad]).
        png: poster path, if rendered.
        frames_dir: folder of the frame PNGs, if rendered.
        frame_files: the frame PNGs.
        render_seconds: wall time of the browser rendering [s].
    """

    html: Path
    size_bytes: int
    n_frames: int
    fps: float
    duration: float
    closure_error: tuple[float, float]
    motion_fps: float = 0.0
    png: Path | None = None
    frames_dir: Path | None = None
    frame_files: list[Path] = field(default_factory=list)
    render_seconds: float = 0.0


def recording_html(
    design: Design,
    frames: MotionFrames | None = None,
    vm: VisualModel | None = None,
    show_axes: bool = True,
    title: str = "spm_pin",
    play: bool = True,
) -> tuple[str, SpmScene]:
    """The self-contained HTML of a design's scene, animated along ``frames`` (static without).

    The animation loops forever when ``play`` (meshcat ``repetitions`` = infinity; meshcat's own
    ``repetitions=0`` would stop after the first pass).
    """
    window = SceneRecorder()
    viewer = meshcat.Visualizer(window=window)
    scene = build_scene(design, viewer, vm=vm, show_axes=show_axes, framing_q=None if frames is None else frames.q)
    if frames is not None:
        scene.display(frames.q[0])
        anim = make_animation(scene, frames)
        viewer.set_animation(anim, play=play, repetitions=math.inf)
    else:
        scene.display(pin.neutral(scene.vm.model))
    return window.get_scene(title=title), scene


def record_design(
    design: Design,
    trajectory: Any,
    out_html: str | Path,
    png: str | Path | None = None,
    frames_dir: str | Path | None = None,
    fps: float = 30.0,
    duration: float | None = None,
    slowdown: float = 1.0,
    poster_time: float | None = None,
    show_axes: bool = True,
    title: str | None = None,
    window_size: tuple[int, int] = (960, 720),
    log: Callable[[str], None] | None = None,
    vm: VisualModel | None = None,
) -> RecordResult:
    """Record a design moving along a trajectory to a self-contained HTML animation (atomic write).

    Args:
        design: the design.
        trajectory: any object with ``t`` (m,) [s] and ``Q`` (m, 3, 3), and optionally ``theta_in``
            (m, 3) [rad] (e.g. ``spm_pin.dynamics.Trajectory``); or a tuple (t, Q[, theta_in]).
        out_html: the HTML file to write.
        png: a poster PNG to render with headless Chromium (optional).
        frames_dir: a folder to render every frame into as ``frame_00000.png`` ... (optional).
        fps: animation frames per second (of playback).
        duration: length of the motion to record [s] (default: the trajectory's span).
        slowdown: playback time per motion time (1 = real time).
        poster_time: moment of the poster [s of playback] (default: a quarter of the animation).
        show_axes: draw the joint axes.
        title: the HTML page title.
        window_size: browser window (width, height) [px] for the pictures.
        log: called with progress messages. With a log, rendering ``frames_dir`` (one browser run per
            frame, about 1 s each) of at least :data:`PROGRESS_FRAMES` frames shows a bar updated in place
            when standard error is a terminal, else logs a line every ~10 % of the frames.
        vm: the loaded model (default :func:`load_visual_model` of the design; e.g. the SPM on a host).

    Raises:
        SpmError: unreachable motion, open loop, or a missing/failed browser when pictures are asked for.
    """

    if isinstance(trajectory, tuple):
        t, Q, *rest = trajectory
        th = rest[0] if rest else None
    else:
        t, Q, th = trajectory.t, trajectory.Q, getattr(trajectory, "theta_in", None)
    vm = load_visual_model(design) if vm is None else vm
    frames = motion_frames(vm, t, Q, th, fps=fps, duration=duration, slowdown=slowdown)
    page, _scene = recording_html(design, frames, vm=vm, show_axes=show_axes, title=title or "spm_pin recording")
    out_html = Path(out_html)
    atomic_write_text(out_html, page)
    span = (len(frames.t) - 1) / frames.fps
    result = RecordResult(
        out_html, out_html.stat().st_size, len(frames.t), frames.fps, span, frames.closure_error, frames.motion_fps
    )
    start = time.perf_counter()
    try:
        if png is not None:
            when = 0.25 * span if poster_time is None else float(poster_time)
            result.png = render.render_at(out_html, png, when, window_size=window_size)
            if log:
                log(f"poster at t = {when:.2f} s: {result.png}")
        if frames_dir is not None:
            result.frames_dir = Path(frames_dir)
            result.frame_files = _render_frames(out_html, Path(frames_dir), frames.playback_times, window_size, log)
    except BaseException:
        out_html.unlink(missing_ok=True)  # no half-done recording: the pictures asked for failed
        raise
    result.render_seconds = time.perf_counter() - start
    return result


def _render_frames(
    page: Path,
    folder: Path,
    times: Sequence[float] | np.ndarray,
    window_size: tuple[int, int],
    log: Callable[[str], None] | None,
) -> list[Path]:
    """:func:`spm_pin.render.render_frames`, one frame after the other with its progress shown (a bar on a
    terminal, else a log line every ~10 %) when there are many frames and a ``log``."""
    n = len(times)
    if log is None or n < PROGRESS_FRAMES:
        return render.render_frames(page, folder, times, window_size=window_size, log=log)
    render.find_browser()
    folder.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()
    every = max(1, math.ceil(n / 10))
    bar: Any = None
    if sys.stderr.isatty():
        from tqdm import tqdm

        bar = tqdm(total=n, unit="frame", desc="rendering", file=sys.stderr, dynamic_ncols=True, mininterval=0.0)
    files: list[Path] = []
    try:
        for k, t in enumerate(times):
            files.append(render.render_at(page, folder / f"frame_{k:05d}.png", float(t), window_size))
            if bar is not None:
                bar.update(1)
            elif (k + 1) % every == 0 or k + 1 == n:
                log(f"rendered {k + 1}/{n} frames ({time.perf_counter() - start:.1f} s)")
    finally:
        if bar is not None:
            bar.close()
    return files
