"""The live meshcat view: a meshcat server subprocess and real-time playback."""

from __future__ import annotations

import contextlib
import os
import time
from collections.abc import Callable, Iterator
from typing import Any

import meshcat

from .motion import MotionFrames
from .scene import SpmScene

__all__ = ["stop_server", "meshcat_server", "play_loop"]


def stop_server(viewer: Any, timeout: float = 5.0) -> None:
    """Terminate the meshcat server subprocess of a ``meshcat.Visualizer`` (kill it after ``timeout`` s)."""
    proc = getattr(getattr(viewer, "window", None), "server_proc", None)
    if proc is None:
        return
    with contextlib.suppress(Exception):
        viewer.window.zmq_socket.close(linger=0)
    if proc.poll() is None:
        proc.terminate()
        try:
            proc.wait(timeout=timeout)
        except Exception:
            proc.kill()
            proc.wait(timeout=timeout)
    for stream in (proc.stdout, proc.stderr):
        with contextlib.suppress(Exception):
            if stream is not None:
                stream.close()


@contextlib.contextmanager
def meshcat_server() -> Iterator[Any]:
    """A ``meshcat.Visualizer`` on a new meshcat server subprocess, terminated on leaving the block."""
    with contextlib.redirect_stdout(open(os.devnull, "w")):  # noqa: SIM115  (meshcat prints its URL)
        viewer = meshcat.Visualizer()
    try:
        yield viewer
    finally:
        stop_server(viewer)


def play_loop(
    scene: SpmScene, frames: MotionFrames, loops: int | None = None, sleep: Callable[[float], None] = time.sleep
) -> int:
    """Play ``frames`` in real time, ``loops`` times (forever with None); returns the frames shown."""
    shown = 0
    loop = 0
    period = 1.0 / frames.fps
    while loops is None or loop < loops:
        start = time.perf_counter()
        for k, qk in enumerate(frames.q):
            scene.display(qk)
            shown += 1
            lag = start + (k + 1) * period - time.perf_counter()
            if lag > 0:
                sleep(lag)
        loop += 1
    return shown
