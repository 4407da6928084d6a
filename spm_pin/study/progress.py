"""Progress of a long run: a tqdm bar updated in place on a terminal, a plain line every ~10 % otherwise.

Used by ``spm-pin study`` and the convergence benchmarks. The mode is chosen once: ``"bar"`` when both
standard output and standard error are terminals (and ``TERM`` is not ``dumb``), else ``"lines"``; ``"off"``
shows nothing.
"""

from __future__ import annotations

import math
import os
import sys
import time
from typing import IO, Any

__all__ = ["progress_mode", "format_duration", "Progress"]


def progress_mode(quiet: bool = False, streams: tuple[Any, ...] | None = None) -> str:
    """``"off"`` if ``quiet``; ``"bar"`` if each of ``streams`` (default: stdout, stderr) is a terminal;
    else ``"lines"``."""
    if quiet:
        return "off"
    streams = (sys.stdout, sys.stderr) if streams is None else streams
    if os.environ.get("TERM") == "dumb":
        return "lines"
    try:
        tty = all(s is not None and s.isatty() for s in streams)
    except (AttributeError, ValueError):  # a closed or a fake stream
        tty = False
    return "bar" if tty else "lines"


def format_duration(seconds: float | None) -> str:
    """``0.4 s``, ``12 s``, ``3 min 05 s``, ``2 h 07 min``; ``?`` when unknown."""
    if seconds is None or not math.isfinite(seconds) or seconds < 0:
        return "?"
    if seconds < 9.95:
        return f"{seconds:.1f} s"
    s = int(round(seconds))
    if s < 60:
        return f"{s} s"
    if s < 3600:
        return f"{s // 60} min {s % 60:02d} s"
    return f"{s // 3600} h {(s % 3600) // 60:02d} min"


class Progress:
    """Progress over ``total`` steps (generations), from ``initial`` (a resumed run).

    ``update(n, status)`` reports step ``n`` done, with a one-line ``status`` (objectives, counters). In
    ``"bar"`` mode a tqdm bar on ``bar_file`` (default stderr) is redrawn in place (carriage returns) after
    every step; in ``"lines"`` mode a line ``<label> n/total  status  (elapsed, time left)`` goes to
    ``line_file`` (default stdout) after the first step, every ``ceil(total / 10)`` steps and the last one;
    ``"off"`` prints nothing. ``write`` prints a message above the bar. Use as a context manager, or call
    :meth:`close`.

    Times: ``elapsed`` may be given by the caller (a resumed study counts its earlier time); the time left
    is this run's mean time per step times the steps left.
    """

    def __init__(
        self,
        total: int,
        *,
        initial: int = 0,
        label: str = "gen",
        mode: str = "lines",
        bar_file: IO[str] | None = None,
        line_file: IO[str] | None = None,
        lines: int = 10,
    ) -> None:
        if mode not in ("bar", "lines", "off"):
            raise ValueError(f"progress mode must be bar, lines or off, got {mode!r}")
        self.total, self.initial, self.label, self.mode = int(total), int(initial), label, mode
        self.n = self.initial
        self.step = max(1, math.ceil(self.total / max(1, lines)))
        self.lines_written = 0
        self._line_file = line_file
        self._bar_file = bar_file
        self._t0 = time.perf_counter()
        self._bar: Any = None
        if mode == "bar":
            from tqdm import tqdm

            self._bar = tqdm(
                total=self.total,
                initial=self.initial,
                file=bar_file if bar_file is not None else sys.stderr,
                bar_format="{percentage:3.0f}%|{bar}| " + label + " {n_fmt}/{total_fmt}  {desc}",
                dynamic_ncols=True,
                mininterval=0.0,
                leave=True,
            )

    def time_left(self, n: int) -> float | None:
        """Seconds to the last step at this run's pace (None before its first step)."""
        done = n - self.initial
        if done <= 0:
            return None
        return (time.perf_counter() - self._t0) / done * max(0, self.total - n)

    def update(self, n: int, status: str = "", elapsed: float | None = None, final: bool = False) -> None:
        """Step ``n`` is done (``final``: nothing follows, e.g. a search that ended early)."""
        first = self.n == self.initial
        self.n = n
        spent = time.perf_counter() - self._t0 if elapsed is None else elapsed
        times = f"{format_duration(spent)} elapsed, {format_duration(self.time_left(n))} left"
        if self._bar is not None:
            self._bar.set_description_str(f"{status}  [{times}]", refresh=False)
            if n != self._bar.n:
                self._bar.update(n - self._bar.n)  # redraws (mininterval 0)
            else:
                self._bar.refresh()
        elif self.mode == "lines" and (first or n % self.step == 0 or n >= self.total or final):
            width = len(str(self.total))
            line = f"{self.label} {n:{max(4, width)}d}/{self.total}  {status}  ({times})"
            print(line, file=self._line_file if self._line_file is not None else sys.stdout, flush=True)
            self.lines_written += 1

    def write(self, message: str) -> None:
        """Print ``message`` on a line of its own (above the bar), unless off."""
        if self._bar is not None:
            self._bar.write(message, file=self._bar.fp)
        elif self.mode == "lines":
            print(message, file=self._line_file if self._line_file is not None else sys.stdout, flush=True)

    def close(self) -> None:
        """End the bar (it stays on screen, the cursor goes to the next line)."""
        if self._bar is not None:
            self._bar.close()
            self._bar = None

    def __enter__(self) -> Progress:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
