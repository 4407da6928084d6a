"""Pictures of HTML pages (meshcat recordings) by headless Chromium, the Debian package ``chromium``.

Chromium runs with a fresh profile in a temporary folder, software WebGL (SwiftShader) and no network
services: ``--headless --no-sandbox --enable-unsafe-swiftshader --disable-gpu --no-first-run
--disable-background-networking --disable-component-update --disable-sync --disable-quic``, and takes one
screenshot (``--screenshot=FILE --window-size=W,H``) after ``--virtual-time-budget=MS`` of virtual time.
(``--use-gl=swiftshader`` gives a blank page: not used.) Each browser runs in its own process group, which
is killed on a timeout or on any error, so no Chromium process outlives a call.

Two ways to pick the moment of an animation:

- :func:`screenshot`: the page as it is, after ``budget_ms`` of virtual time (the animation starts
  playing when the page has loaded, so the moment is the budget less the load time);
- :func:`render_at`: an exact animation time, via a temporary copy of the page with a small script that
  pauses meshcat's animator and seeks it to that time (``viewer.animator.seek``).

Times in seconds unless named ``_ms``; window sizes in pixels.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import signal
import subprocess
import tempfile
import time
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np

from .errors import SpmError

__all__ = [
    "BROWSER_NAMES",
    "BrowserMissing",
    "RenderError",
    "find_browser",
    "chromium_command",
    "screenshot",
    "seek_script",
    "render_at",
    "render_frames",
]

#: executables tried in order
BROWSER_NAMES = ("chromium", "chromium-browser", "google-chrome")
#: environment variable that names a browser executable explicitly
BROWSER_ENV = "SPM_PIN_CHROMIUM"

_FLAGS = (
    "--headless",
    "--no-sandbox",
    "--enable-unsafe-swiftshader",
    "--disable-gpu",
    "--no-first-run",
    "--no-default-browser-check",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--disable-quic",
    "--disable-extensions",
    "--disable-dev-shm-usage",
    "--hide-scrollbars",
    "--mute-audio",
    "--disable-breakpad",
    "--disable-crash-reporter",
)


class BrowserMissing(SpmError):
    """No Chromium executable on PATH."""

    def __init__(self) -> None:
        super().__init__(
            "headless Chromium is needed for pictures but none was found "
            f"(tried {', '.join(BROWSER_NAMES)}): install the Debian package with `apt-get install chromium`"
        )


class RenderError(SpmError):
    """Chromium failed or timed out."""


def find_browser() -> str:
    """Path of the Chromium executable ($SPM_PIN_CHROMIUM, then chromium, chromium-browser, google-chrome).

    Raises:
        BrowserMissing: none found.
    """
    explicit = os.environ.get(BROWSER_ENV)
    if explicit:
        found = shutil.which(explicit)
        if found:
            return found
    for name in BROWSER_NAMES:
        found = shutil.which(name)
        if found:
            return found
    raise BrowserMissing()


def chromium_command(
    browser: str, url: str, png: Path, profile: Path, window_size: tuple[int, int], budget_ms: int
) -> list[str]:
    """The command line of one screenshot."""
    w, h = (int(x) for x in window_size)
    return [
        browser,
        *_FLAGS,
        f"--user-data-dir={profile}",
        f"--window-size={w},{h}",
        f"--virtual-time-budget={int(budget_ms)}",
        f"--screenshot={png}",
        url,
    ]


def _kill_group(proc: subprocess.Popen[bytes]) -> None:
    with contextlib.suppress(ProcessLookupError, PermissionError):
        os.killpg(proc.pid, signal.SIGKILL)
    with contextlib.suppress(Exception):
        proc.wait(timeout=10)


def screenshot(
    page: str | Path,
    png: str | Path,
    budget_ms: int = 2000,
    window_size: tuple[int, int] = (960, 720),
    timeout: float = 120.0,
    browser: str | None = None,
) -> Path:
    """Screenshot of an HTML file after ``budget_ms`` of virtual time, written atomically to ``png``.

    Args:
        page: the HTML file.
        png: the PNG to write.
        budget_ms: virtual time to run the page before the screenshot [ms].
        window_size: (width, height) [px].
        timeout: wall-time limit [s]; the browser's process group is killed past it.
        browser: Chromium executable (default :func:`find_browser`).

    Raises:
        BrowserMissing, RenderError.
    """
    exe = browser or find_browser()
    page = Path(page).resolve()
    if not page.is_file():
        raise RenderError(f"no such page: {page}")
    png = Path(png)
    png.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="spm-pin-chromium-") as tmp:
        shot = Path(tmp) / "shot.png"
        profile = Path(tmp) / "profile"
        cmd = chromium_command(exe, page.as_uri(), shot, profile, window_size, budget_ms)
        proc = subprocess.Popen(
            cmd,
            stdin=subprocess.DEVNULL,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            start_new_session=True,
            env={**os.environ, "HOME": tmp},
        )
        try:
            out, _ = proc.communicate(timeout=timeout)
        except subprocess.TimeoutExpired:
            _kill_group(proc)
            raise RenderError(f"chromium did not finish within {timeout:g} s rendering {page.name}") from None
        except BaseException:
            _kill_group(proc)
            raise
        finally:
            # Chromium's helper processes share its process group: end any that are left
            _kill_group(proc)
        if not shot.is_file() or shot.stat().st_size == 0:
            tail = out.decode("utf-8", "replace").strip().splitlines()[-3:]
            raise RenderError(f"chromium wrote no screenshot (exit {proc.returncode}): {' | '.join(tail)}")
        tmp_png = png.with_name(f".{png.name}.{os.getpid()}.tmp")
        shutil.copyfile(shot, tmp_png)
        os.replace(tmp_png, png)
    return png


def seek_script(t: float) -> str:
    """JavaScript that pauses meshcat's animator at animation time ``t`` [s] once the animation is loaded."""
    head = "<script>(function(){var t=" + repr(float(t)) + ";"
    return head + (
        "var n=0;function go(){"
        "if(typeof viewer!=='undefined'&&viewer.animator&&viewer.animator.actions.length>0){"
        "viewer.animator.pause();viewer.animator.seek(t);viewer.set_dirty();"
        "if(++n<5){setTimeout(go,50);}}else{setTimeout(go,20);}}go();})();</script>"
    )


def _seek_copy(page: Path, t: float, folder: Path) -> Path:
    text = page.read_text(encoding="utf-8")
    marker = "</body>"
    i = text.rfind(marker)
    if i < 0:
        raise RenderError(f"{page.name} is not a meshcat page (no </body>)")
    copy = folder / f"seek_{t:.6f}.html"
    hide_gui = "<style>.dg { display: none !important; }</style>"  # meshcat's control panel
    copy.write_text(text[:i] + hide_gui + seek_script(t) + text[i:], encoding="utf-8")
    return copy


def render_at(
    page: str | Path,
    png: str | Path,
    t: float,
    window_size: tuple[int, int] = (960, 720),
    budget_ms: int = 1500,
    timeout: float = 60.0,
) -> Path:
    """Picture of a meshcat animation page at animation time ``t`` [s] (deterministic), to ``png``.

    A browser that hangs past ``timeout`` [s] is killed and the picture tried once more.
    """
    page = Path(page).resolve()
    with tempfile.TemporaryDirectory(prefix="spm-pin-seek-") as tmp:
        copy = _seek_copy(page, t, Path(tmp))
        try:
            return screenshot(copy, png, budget_ms=budget_ms, window_size=window_size, timeout=timeout)
        except RenderError as err:
            if "did not finish" not in str(err):
                raise
            # a rare headless hang: the browser was killed; one more try
            return screenshot(copy, png, budget_ms=budget_ms + 500, window_size=window_size, timeout=timeout)


def render_frames(
    page: str | Path,
    frames_dir: str | Path,
    times: Sequence[float] | np.ndarray,
    window_size: tuple[int, int] = (960, 720),
    budget_ms: int = 1500,
    timeout: float = 60.0,
    log: Callable[[str], None] | None = None,
    workers: int | None = None,
) -> list[Path]:
    """Pictures ``frame_00000.png``, ... of a meshcat animation page at the given animation times [s].

    One browser run per frame (about 1 s each with software WebGL), ``workers`` at a time (default 1:
    two concurrent headless Chromiums were seen to hang on a 2-core machine until the timeout). The seek
    makes each picture independent of the load time. (Budgets of 400 ms were seen to hang Chromium now
    and then; 1500 ms has not, and a timed-out picture is tried once more.)
    """
    from concurrent.futures import ThreadPoolExecutor

    find_browser()
    out = Path(frames_dir)
    out.mkdir(parents=True, exist_ok=True)
    n_workers = max(1, int(workers or 1))
    start = time.perf_counter()
    done = 0

    def one(k: int) -> Path:
        return render_at(page, out / f"frame_{k:05d}.png", float(times[k]), window_size, budget_ms, timeout)

    files: list[Path] = []
    with ThreadPoolExecutor(max_workers=n_workers) as pool:
        for path in pool.map(one, range(len(times))):
            files.append(path)
            done += 1
            if log and (done % 20 == 0 or done == len(times)):
                log(f"rendered {done}/{len(times)} frames ({time.perf_counter() - start:.1f} s)")
    return files
