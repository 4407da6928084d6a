"""Progress of long runs (spm_pin.study.progress): a bar redrawn in place on a terminal, a line every ~10 %
otherwise, nothing with --quiet; for `spm-pin study`, the convergence benchmarks and frame rendering."""

from __future__ import annotations

import fcntl
import io
import json
import os
import pty
import re
import struct
import subprocess
import sys
import termios
import time
from pathlib import Path

import pytest
from test_study import NO_PICTURES, TINY, TINY_FEASIBLE

from spm_pin import cli
from spm_pin.study import Progress, format_duration, progress_mode

ROOT = Path(__file__).resolve().parent.parent


class _Terminal(io.StringIO):
    """A text stream that says it is a terminal."""

    def isatty(self) -> bool:
        return True


def _generations_of(lines: list[str]) -> list[int]:
    return [int(re.match(r"gen +(\d+)/", line).group(1)) for line in lines]  # type: ignore[union-attr]


def test_without_a_terminal_a_study_prints_a_line_every_tenth_of_its_generations(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """20 generations: the first, every second one and the last (11 lines, not 20), each with the counters,
    the best objectives, the hypervolume, the time spent and left; no carriage return."""
    cfg = tmp_path / "s.toml"
    cfg.write_text(TINY_FEASIBLE.replace("generations = 3", "generations = 20") + NO_PICTURES)
    assert cli.main(["study", "run", str(cfg), "--out", str(tmp_path / "out")]) == 0
    captured = capsys.readouterr()
    lines = [line for line in captured.out.splitlines() if line.startswith("gen ")]
    assert _generations_of(lines) == [1, *range(2, 21, 2)]
    for line in lines:
        assert re.search(r"evals +\d+ +feasible +[\d.]+% ", line), line
        assert " HV " in line and " elapsed, " in line and " left)" in line, line
    assert re.search(r"lightest [\d.]+ kg +best MGCI [\d.]+", lines[-1]), lines[-1]  # a feasible front
    assert "\r" not in captured.out + captured.err
    assert captured.out.splitlines()[0].startswith("study tiny:") and captured.out.splitlines()[-1].startswith("done:")


def test_a_resumed_study_counts_its_lines_from_where_it_resumes(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    cfg = tmp_path / "s.toml"
    cfg.write_text(TINY.replace("generations = 3", "generations = 20") + NO_PICTURES)
    out = tmp_path / "out"
    assert cli.main(["study", "run", str(cfg), "--out", str(out), "--stop-after", "9"]) == 130
    assert _generations_of([x for x in capsys.readouterr().out.splitlines() if x.startswith("gen ")]) == [1, 2, 4, 6, 8]
    assert cli.main(["study", "resume", str(out)]) == 0
    lines = [x for x in capsys.readouterr().out.splitlines() if x.startswith("gen ")]
    assert _generations_of(lines) == [10, 12, 14, 16, 18, 20]


def test_quiet_prints_no_progress(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    cfg = tmp_path / "s.toml"
    cfg.write_text(TINY + NO_PICTURES)
    assert cli.main(["study", "run", str(cfg), "--out", str(tmp_path / "out"), "--quiet"]) == 0
    captured = capsys.readouterr()
    assert captured.err == "" and [x.split(":")[0] for x in captured.out.splitlines()] == ["done"]


def _run_in_a_terminal(argv: list[str], columns: int = 160, timeout: float = 120.0) -> tuple[int, str]:
    """Run ``argv`` with stdin, stdout and stderr on a pseudo-terminal of ``columns`` columns; (exit code,
    everything it wrote)."""
    master, slave = pty.openpty()
    fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", 40, columns, 0, 0))
    env = {k: v for k, v in os.environ.items() if k != "TERM"} | {"TERM": "xterm"}
    proc = subprocess.Popen(argv, stdin=slave, stdout=slave, stderr=slave, close_fds=True, env=env)
    os.close(slave)
    chunks: list[bytes] = []
    deadline = time.monotonic() + timeout
    try:
        while time.monotonic() < deadline:
            try:
                data = os.read(master, 65536)
            except OSError:  # EIO: the child has closed the terminal
                break
            if not data:
                break
            chunks.append(data)
        code = proc.wait(timeout=max(1.0, deadline - time.monotonic()))
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        os.close(master)
    return code, b"".join(chunks).decode("utf-8", errors="replace")


@pytest.mark.slow
def test_on_a_terminal_a_study_shows_a_bar_redrawn_in_place(tmp_path: Path) -> None:
    """Under a pseudo-terminal: one bar line redrawn with a carriage return after every generation (the
    generation, the counters, the best objectives, the hypervolume, the times), no line per generation."""
    cfg = tmp_path / "s.toml"
    cfg.write_text(TINY_FEASIBLE.replace("generations = 3", "generations = 12") + NO_PICTURES)
    argv = [sys.executable, "-m", "spm_pin.cli", "study", "run", str(cfg), "--out", str(tmp_path / "out")]
    code, text = _run_in_a_terminal(argv)
    assert code == 0, text
    frames = text.split("\r")
    drawn = [f for f in frames if re.search(r"\| gen +\d+/12 ", f)]
    assert _generations_of([re.search(r"gen +\d+/", f).group(0) for f in drawn])[-1] == 12  # type: ignore[union-attr]
    assert len({f.strip() for f in drawn}) >= 12  # redrawn once per generation at least
    last = drawn[-1]
    assert "100%|" in last and re.search(r"lightest [\d.]+ kg +best MGCI [\d.]+ +HV [\d.]+", last), last
    assert " elapsed, " in last and " left]" in last
    lines = text.replace("\r\n", "\n").split("\n")
    assert not [x for x in lines if x.startswith("gen ")]  # no plain progress lines
    assert len([x for x in lines if x.strip()]) <= 4, lines  # header, the bar, done
    assert max(len(f) for f in drawn) <= 160  # fits the terminal: redrawn in place, not wrapped


@pytest.mark.slow
def test_on_a_terminal_quiet_shows_no_bar(tmp_path: Path) -> None:
    cfg = tmp_path / "s.toml"
    cfg.write_text(TINY + NO_PICTURES)
    argv = [sys.executable, "-m", "spm_pin.cli", "study", "run", str(cfg), "--out", str(tmp_path / "o"), "--quiet"]
    code, text = _run_in_a_terminal(argv)
    assert code == 0 and "\r" not in text.replace("\r\n", "\n") and "|" not in text, text


def test_progress_modes() -> None:
    terminal, plain = _Terminal(), io.StringIO()
    assert progress_mode(streams=(terminal, terminal)) == "bar"
    assert progress_mode(streams=(terminal, plain)) == "lines"  # one of them redirected
    assert progress_mode(quiet=True, streams=(terminal, terminal)) == "off"
    closed = io.StringIO()
    closed.close()
    assert progress_mode(streams=(closed,)) == "lines"


def test_progress_mode_on_a_dumb_terminal_is_lines(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("TERM", "dumb")
    assert progress_mode(streams=(_Terminal(),)) == "lines"


def test_the_bar_is_redrawn_in_place_and_messages_go_above_it() -> None:
    terminal = _Terminal()
    with Progress(5, mode="bar", bar_file=terminal) as bar:
        for n in range(1, 6):
            bar.update(n, f"step {n} done")
            if n == 3:
                bar.write("a message")
    text = terminal.getvalue()
    assert text.count("\r") >= 5 and text.count("\n") == 2  # the message's line, and the bar's when it ends
    assert "a message\n" in text
    final = text.rstrip("\n").split("\r")[-1]
    assert "100%|" in final and "gen 5/5" in final and "step 5 done" in final and " left]" in final


def test_lines_mode_and_off_mode() -> None:
    out = io.StringIO()
    progress = Progress(25, mode="lines", line_file=out)
    for n in range(1, 26):
        progress.update(n, "x", elapsed=float(n))
    assert _generations_of(out.getvalue().splitlines()) == [1, 3, 6, 9, 12, 15, 18, 21, 24, 25]
    assert progress.lines_written == 10
    assert "(25 s elapsed, 0.0 s left)" in out.getvalue().splitlines()[-1]
    early = io.StringIO()
    progress = Progress(100, mode="lines", line_file=early)
    progress.update(1, "a")
    progress.update(7, "ended", final=True)  # a search that ended early: its last line is shown
    assert _generations_of(early.getvalue().splitlines()) == [1, 7]
    silent = io.StringIO()
    progress = Progress(10, mode="off", line_file=silent, bar_file=silent)
    for n in range(1, 11):
        progress.update(n, "x")
    progress.write("nothing")
    assert silent.getvalue() == ""
    with pytest.raises(ValueError, match="mode"):
        Progress(3, mode="loud")


def test_format_duration() -> None:
    assert [format_duration(s) for s in (None, float("nan"), -1.0, 0.04, 9.9, 12.4, 185.0, 7620.0)] == [
        "?",
        "?",
        "?",
        "0.0 s",
        "9.9 s",
        "12 s",
        "3 min 05 s",
        "2 h 07 min",
    ]


# ------------------------------------------------------------------------------------------------ benchmarks
@pytest.mark.slow
def test_convergence_benchmark_reports_its_progress(tmp_path: Path) -> None:
    """benchmarks/convergence.py on a tiny study (1 seed, 3 + 6 generations): progress lines on stderr,
    its table on stdout and its JSON."""
    cfg = tmp_path / "s.toml"
    cfg.write_text(TINY_FEASIBLE + NO_PICTURES)
    out = tmp_path / "c.json"
    argv = [sys.executable, str(ROOT / "benchmarks" / "convergence.py"), "--config", str(cfg), "--seeds", "1"]
    argv += ["--factor", "2", "--workers", "1", "--out", str(out), "--check"]
    proc = subprocess.run(argv, capture_output=True, text=True, timeout=300, cwd=ROOT)
    assert proc.returncode == 0, proc.stderr
    lines = [x for x in proc.stderr.splitlines() if x.startswith("generations ")]
    assert 1 <= len(lines) <= 11 and re.match(r"generations +9/9 ", lines[-1]), proc.stderr
    assert "seed 1: HV" in proc.stderr and "| seed |" in proc.stdout
    assert json.loads(out.read_text())["runs"][0]["seed"] == 1


@pytest.mark.slow
def test_quick_convergence_benchmark_reports_its_progress(tmp_path: Path) -> None:
    cfg = tmp_path / "s.toml"
    cfg.write_text(TINY_FEASIBLE + NO_PICTURES)
    out = tmp_path / "q.json"
    argv = [sys.executable, str(ROOT / "benchmarks" / "convergence_quick.py"), "--config", str(cfg)]
    argv += ["--seeds", "2", "--jobs", "2", "--reference", "1.0", "--out", str(out)]
    proc = subprocess.run(argv, capture_output=True, text=True, timeout=300, cwd=ROOT)
    assert proc.returncode == 0, proc.stderr
    lines = [x for x in proc.stderr.splitlines() if x.startswith("generations ")]
    assert 1 <= len(lines) <= 11 and re.match(r"generations +6/6 ", lines[-1]), proc.stderr
    assert [r["seed"] for r in json.loads(out.read_text())["runs"]] == [1, 2]


# ------------------------------------------------------------------------------------------- frame rendering
def _fake_browser(monkeypatch: pytest.MonkeyPatch) -> list[float]:
    """render.render_at writes a small file instead of running Chromium; returns the times it was asked."""
    from spm_pin import render

    asked: list[float] = []

    def render_at(page: Path, png: Path, t: float, window_size: tuple[int, int] = (960, 720), **_: object) -> Path:
        asked.append(t)
        Path(png).write_bytes(b"\x89PNG fake")
        return Path(png)

    monkeypatch.setattr(render, "find_browser", lambda: "chromium")
    monkeypatch.setattr(render, "render_at", render_at)
    return asked


@pytest.mark.parametrize("terminal", [True, False])
def test_rendering_many_frames_shows_its_progress(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, terminal: bool
) -> None:
    """30 frames rendered (by a fake browser): a bar on a terminal, else a log line every 3 frames."""
    from spm_pin import viz
    from spm_pin.design import Design
    from spm_pin.dynamics import eq30_trajectory

    design = Design.from_degrees(47.2, 91.7, 88.4, 0.0120, 0.1659)  # ID-I

    asked = _fake_browser(monkeypatch)
    stderr = _Terminal() if terminal else io.StringIO()
    monkeypatch.setattr(sys, "stderr", stderr)
    logged: list[str] = []
    traj = eq30_trajectory(design, 1)
    res = viz.record_design(
        design, traj, tmp_path / "a.html", frames_dir=tmp_path / "f", fps=5.0, duration=5.8, log=logged.append
    )
    n = res.n_frames
    assert n >= 20 and len(res.frame_files) == len(asked) == n
    assert [p.name for p in res.frame_files] == [f"frame_{k:05d}.png" for k in range(n)]
    if terminal:
        text = stderr.getvalue()
        assert text.count("\r") >= n and f"{n}/{n}" in text and "rendering" in text and not logged
    else:
        assert stderr.getvalue() == "" and 9 <= len(logged) <= 11 and logged[-1].startswith(f"rendered {n}/{n}")
