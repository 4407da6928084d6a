"""A recording played in a real browser (headless Chromium): the mechanism is drawn and it moves.

Skipped when Chromium is missing, unless CI is set (then a missing Chromium fails the test).
"""

from __future__ import annotations

import os

import numpy as np
import psutil
import pytest
from PIL import Image

from spm_pin import render, viz
from spm_pin.design import Design
from spm_pin.dynamics import eq30_trajectory

try:
    BROWSER: str | None = render.find_browser()
except render.BrowserMissing:
    BROWSER = None
    if not os.environ.get("CI"):
        pytest.skip("headless Chromium not installed (apt-get install chromium)", allow_module_level=True)


def _chromium_processes(marker: str = "spm-pin-chromium-") -> list[psutil.Process]:
    found = []
    for p in psutil.process_iter(["cmdline"]):
        try:
            if any(marker in part for part in (p.info["cmdline"] or [])):
                found.append(p)
        except (psutil.NoSuchProcess, psutil.AccessDenied):
            pass
    return found


def _chromaticity(rgb: np.ndarray) -> np.ndarray:
    return rgb / np.maximum(rgb.sum(axis=-1, keepdims=True), 1e-9)


def _check_picture(path, leg_colors) -> np.ndarray:
    img = np.asarray(Image.open(path).convert("RGB"), dtype=float)
    h, w, _ = img.shape
    assert (w, h) == (640, 480)
    flat = img.reshape(-1, 3)
    # not blank: many colours and real contrast
    assert len(np.unique(flat.astype(np.uint8), axis=0)) > 300
    lum = flat @ np.array([0.299, 0.587, 0.114])
    assert lum.std() > 20.0 and lum.max() - lum.min() > 120.0
    # every leg's colour (from the URDF materials) covers a visible area: same chromaticity, not grey
    chroma = _chromaticity(flat)
    saturated = (flat.max(axis=1) - flat.min(axis=1)) > 40
    assert len(leg_colors) == 3
    for col in leg_colors:
        target = _chromaticity(np.asarray(col[:3], dtype=float)[None])[0]
        close = saturated & (np.abs(chroma - target).max(axis=1) < 0.06)
        assert close.mean() > 0.001, f"leg colour {col} covers only {close.mean():.4%} of the picture"
    return img


@pytest.mark.slow
@pytest.mark.browser
def test_recording_plays_in_chromium(tmp_path):
    if BROWSER is None:
        pytest.fail("CI is set but Chromium is missing: install the Debian package `chromium`")
    design = Design.from_degrees(47.2, 91.7, 88.4, 0.0120, 0.1659)
    fps = 30.0
    traj = eq30_trajectory(design, 1, t=np.arange(int(3.0 * fps) + 1) / fps)
    out = tmp_path / "anim.html"
    res = viz.record_design(design, traj, out, fps=fps)
    assert res.n_frames == 91  # 3 s at 30 fps, both ends
    vm = viz.load_visual_model(design)
    _, scene = viz.recording_html(design, None, vm=vm)
    pictures = []
    for budget in (800, 2300):
        png = tmp_path / f"at_{budget}.png"
        render.screenshot(out, png, budget_ms=budget, window_size=(640, 480))
        pictures.append(_check_picture(png, scene.leg_colors))
    diff = np.abs(pictures[0] - pictures[1]).max(axis=-1)
    assert (diff > 30).mean() > 0.01, "the two moments look the same: the mechanism does not move"
    # the exact-time renderer gives the same kind of picture
    png = tmp_path / "seek.png"
    render.render_at(out, png, 1.0, window_size=(640, 480))
    _check_picture(png, scene.leg_colors)
    frames = render.render_frames(out, tmp_path / "frames", [0.0, 1.5], window_size=(640, 480))
    assert [f.name for f in frames] == ["frame_00000.png", "frame_00001.png"]
    assert np.abs(_check_picture(frames[0], scene.leg_colors) - _check_picture(frames[1], scene.leg_colors)).max() > 30
    assert not _chromium_processes(), "a chromium process was left running"


def test_missing_browser_message(monkeypatch):
    monkeypatch.setenv("PATH", "/nonexistent")
    monkeypatch.delenv(render.BROWSER_ENV, raising=False)
    with pytest.raises(render.BrowserMissing, match="apt-get install chromium"):
        render.find_browser()
