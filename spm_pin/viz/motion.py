"""Motions to show: the scenarios (Eq. 30 trajectories, the validation motion, user-defined motions) as frames
and animations."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin
from meshcat.animation import Animation
from numpy.typing import ArrayLike, NDArray

from ..design import Design
from ..dynamics import (
    PointToPointMotion,
    SampledMotion,
    SimulationSettings,
    eq30_trajectory,
    user_trajectory,
    validation_motion,
)
from ..errors import SpmError
from ..kinematics import inverse_kinematics
from .scene import AXES, SpmScene, VisualModel

__all__ = ["MotionFrames", "motion_frames", "SCENARIOS", "scenario_motion", "joint_node_transforms", "make_animation"]

Array = NDArray[np.float64]


@dataclass
class MotionFrames:
    """Closed-loop configurations of a motion sampled at a constant frame rate.

    Attributes:
        t: (n,) motion time of each frame [s], t[k] = t0 + k / (fps * slowdown).
        Q: (n, 3, 3) platform orientations.
        theta_in: (n, 3) input angles [rad].
        q: (n, nq) Pinocchio configurations (closed loop).
        fps: frames per second of playback.
        closure_error: largest closure residual over the frames (position [m] and rotation [rad]).
        slowdown: playback time / motion time (1 = real time; > 1 slow motion).
    """

    t: Array
    Q: Array
    theta_in: Array
    q: Array
    fps: float
    closure_error: tuple[float, float]
    slowdown: float = 1.0

    @property
    def playback_times(self) -> Array:
        """(n,) animation time of each frame [s], k / fps."""
        return np.arange(len(self.t)) / self.fps

    @property
    def motion_fps(self) -> float:
        """Frames per second of motion time (fps * slowdown)."""
        return self.fps * self.slowdown


def _interp_rotations(t_src: Array, Q_src: Array, t: Array) -> Array:
    """Rotations at times t by geodesic interpolation between the neighbouring samples."""
    idx = np.clip(np.searchsorted(t_src, t, side="right") - 1, 0, len(t_src) - 2)
    span = t_src[idx + 1] - t_src[idx]
    s = np.clip((t - t_src[idx]) / np.where(span > 0, span, 1.0), 0.0, 1.0)
    out = np.empty((len(t), 3, 3))
    for k, (i, sk) in enumerate(zip(idx, s, strict=True)):
        d = pin.log3(Q_src[i].T @ Q_src[i + 1])
        out[k] = Q_src[i] @ pin.exp3(sk * d)
    return out


def motion_frames(
    vm: VisualModel,
    t: ArrayLike,
    Q: ArrayLike,
    theta_in: ArrayLike | None = None,
    fps: float = 30.0,
    duration: float | None = None,
    closure_tol: float = 1e-6,
    slowdown: float = 1.0,
) -> MotionFrames:
    """Resample a motion (t, Q[, theta_in]) at ``fps`` and close the loop at every frame.

    Q is interpolated geodesically between samples. theta_in at each frame comes from the inverse
    kinematics of Q, on the branch nearest to the given ``theta_in`` (interpolated) when given, so that a
    motion through a serial singularity (the validation motion) keeps the inputs it was made with.
    Every frame's Pinocchio configuration is checked to close both loops.

    Args:
        vm: the loaded model.
        t: (m,) sample times [s], increasing.
        Q: (m, 3, 3) orientations.
        theta_in: (m, 3) input angles [rad] of the samples, optional.
        fps: frames per second of playback (>= 1).
        duration: length of the motion to show [s] (default: t[-1] - t[0]).
        closure_tol: largest accepted closure residual [m] / [rad].
        slowdown: playback time per motion time (> 0; e.g. 20 shows a 0.17 s motion in 3.4 s).

    Raises:
        SpmError: unreachable orientation or a loop that does not close.
    """
    t_src = np.asarray(t, dtype=float).ravel()
    Q_src = np.asarray(Q, dtype=float).reshape(-1, 3, 3)
    if len(t_src) != len(Q_src) or len(t_src) < 2:
        raise SpmError(f"a motion needs >= 2 samples of t and Q of equal length, got {len(t_src)}, {len(Q_src)}")
    if not fps >= 1.0:
        raise SpmError(f"fps must be >= 1, got {fps}")
    span = float(t_src[-1] - t_src[0]) if duration is None else float(duration)
    if not span > 0:
        raise SpmError(f"the duration must be > 0 s, got {span}")
    if not slowdown > 0:
        raise SpmError(f"the slowdown must be > 0, got {slowdown}")
    rate = fps * slowdown  # frames per second of motion
    n = int(math.floor(span * rate + 1e-9)) + 1
    tf = t_src[0] + np.arange(n) / rate
    t_query = np.minimum(tf, t_src[-1])
    Qf = _interp_rotations(t_src, Q_src, t_query)
    design = vm.design
    modes = [np.asarray(design.working_mode, dtype=float), -np.asarray(design.working_mode, dtype=float)]
    iks = [inverse_kinematics(design, Qf, m) for m in modes]
    if theta_in is None:
        th = iks[0].theta_in
        bad = ~iks[0].reachable
    else:
        th_src = np.asarray(theta_in, dtype=float).reshape(-1, 3)
        ref = np.stack([np.interp(t_query, t_src, np.unwrap(th_src[:, i])) for i in range(3)], axis=-1)
        cand = np.stack([ik.theta_in for ik in iks])  # (2, n, 3)
        dist = np.abs(np.angle(np.exp(1j * (cand - ref[None]))))
        choice = np.argmin(dist, axis=0)  # per frame and leg
        th = np.take_along_axis(cand, choice[None], axis=0)[0]
        exc = np.stack([ik.excess for ik in iks])
        bad = np.any(np.take_along_axis(exc, choice[None], axis=0)[0] > 0, axis=-1)
    if np.any(bad):
        k = int(np.argmax(bad))
        raise SpmError(f"the motion is unreachable at t = {tf[k]:.4f} s (no real inverse kinematics)")
    th = np.unwrap(th, axis=0)
    q = vm.spm.configuration(Qf, th)
    res = vm.spm.closure_residual(q)
    err = (float(res.max_position), float(res.max_rotation))
    if err[0] > closure_tol or err[1] > closure_tol:
        raise SpmError(f"the loops do not close along the motion (residual {err[0]:.2e} m, {err[1]:.2e} rad)")
    return MotionFrames(tf, Qf, th, q, float(fps), err, float(slowdown))


#: names of the motions of ``--trajectory``
SCENARIOS = ("1", "2", "validation")


def scenario_motion(
    design: Design,
    simulation: SimulationSettings | None,
    which: str,
    fps: float = 30.0,
    slowdown: float | None = None,
    motion: SampledMotion | PointToPointMotion | None = None,
) -> tuple[Any, float]:
    """The trajectory of a named motion and its default slowdown.

    ``motion`` given (a user-defined motion: a motion file's samples or the config's [simulation.motion]): its
    trajectory (``user_trajectory``), in real time by default, whatever ``which`` (its label);
    ``"1"``, ``"2"``: Eq. 30 over one period (2 pi s), sampled at the frame times (real time by default);
    ``"validation"``: the motion of ``simulation`` (the config's [simulation] section: paper Sec. 5.1,
    constant input speeds), shown in slow motion lasting at least 4 s by default.

    Returns:
        (trajectory with t, Q, theta_in; slowdown).
    """
    if motion is not None:
        return user_trajectory(design, motion), 1.0 if slowdown is None else float(slowdown)
    if which in ("1", "2"):
        s = 1.0 if slowdown is None else float(slowdown)
        rate = fps * s
        n = int(math.floor(2.0 * math.pi * rate + 1e-9)) + 1
        return eq30_trajectory(design, int(which), t=np.arange(n) / rate), s
    if which == "validation":
        if simulation is None:
            raise SpmError("--trajectory validation needs a [simulation] table in the config")
        settings = simulation
        s = max(1.0, math.ceil(4.0 / settings.duration)) if slowdown is None else float(slowdown)
        return validation_motion(design, settings).trajectory, s
    raise SpmError(f"unknown trajectory {which!r}: choose one of {', '.join(SCENARIOS)}, or give a motion")


def joint_node_transforms(scene: SpmScene, q: ArrayLike) -> dict[str, Array]:
    """World placements (n, 4, 4) of every moving joint node, keyed by its visual-group path."""
    qs = np.atleast_2d(np.asarray(q, dtype=float))
    model, data = scene.vm.model, scene.vm.model.createData()
    nodes = scene.viz.moving_nodes()
    out = {p: np.empty((len(qs), 4, 4)) for p in nodes if p is not None}
    for k, qk in enumerate(qs):
        pin.forwardKinematics(model, data, qk)
        for jid, p in enumerate(nodes):
            if p is not None:
                out[p][k] = data.oMi[jid].homogeneous
    return out


def make_animation(scene: SpmScene, frames: MotionFrames) -> Animation:
    """A meshcat ``Animation`` of the joint nodes (visuals and axes) along ``frames``."""
    anim = Animation(default_framerate=int(round(frames.fps)))
    T = joint_node_transforms(scene, frames.q)
    model = scene.vm.model
    names = {scene.viz.joint_node(j): model.names[j] for j in range(1, model.njoints)}
    for k in range(len(frames.t)):
        with anim.at_frame(scene.viewer, k) as frame:
            for path, Ts in T.items():
                frame[path].set_transform(Ts[k])
                frame[f"{AXES}/{names[path]}"].set_transform(Ts[k])
    return anim
