"""Atomic file output (spm_pin.atomic) and writers that use it: a failure in the middle of a write leaves the
target as it was (its old content, or no file) and no temporary file beside it.

The failures are injected inside the write itself, after part of the new data has reached the disk.
"""

from __future__ import annotations

import errno
import os
import stat
from pathlib import Path

import pytest

from spm_pin import cli
from spm_pin.atomic import atomic_write, atomic_write_bytes, atomic_write_text
from spm_pin.design import Design

OLD = b"old content, complete\n"
NEW = bytes(range(256)) * 64  # 16 KiB, so that half of it is a real partial write


def _listing(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir())


def _disk_full() -> OSError:
    return OSError(errno.ENOSPC, "No space left on device")


@pytest.mark.parametrize("failure", [_disk_full, lambda: RuntimeError("boom"), KeyboardInterrupt])
def test_failure_half_way_through_the_write_keeps_the_old_file(tmp_path: Path, failure) -> None:  # noqa: ANN001
    target = tmp_path / "out" / "results.bin"
    atomic_write_bytes(target, OLD)
    seen: dict[str, object] = {}

    def write_half_then_fail(tmp: Path) -> None:
        with tmp.open("wb") as fh:
            fh.write(NEW[: len(NEW) // 2])
            fh.flush()
            os.fsync(fh.fileno())
        # mid-write: the partial data is in a temporary file beside the target, the target is untouched
        seen.update(tmp=tmp, tmp_size=tmp.stat().st_size, target=target.read_bytes(), listing=_listing(tmp.parent))
        raise failure()

    exc = type(failure())
    with pytest.raises(exc):
        atomic_write(target, write_half_then_fail)
    tmp = seen["tmp"]
    assert isinstance(tmp, Path) and tmp.parent == target.parent and tmp.name != target.name
    assert seen["tmp_size"] == len(NEW) // 2
    assert seen["target"] == OLD
    assert seen["listing"] == sorted([target.name, tmp.name])
    # after the failure: the old content, and the temporary file is gone
    assert target.read_bytes() == OLD
    assert _listing(target.parent) == [target.name]


def test_failure_half_way_through_a_first_write_leaves_no_file(tmp_path: Path) -> None:
    target = tmp_path / "new.txt"

    def write_half_then_fail(tmp: Path) -> None:
        tmp.write_bytes(NEW[: len(NEW) // 2])
        assert tmp.stat().st_size == len(NEW) // 2 and not target.exists()
        raise _disk_full()

    with pytest.raises(OSError, match="No space left"):
        atomic_write(target, write_half_then_fail)
    assert not target.exists()
    assert _listing(tmp_path) == []


def test_successful_write_replaces_the_file_with_the_usual_mode(tmp_path: Path) -> None:
    target = tmp_path / "out" / "a.txt"
    atomic_write_text(target, "hello")
    atomic_write_text(target, "hello again")
    assert target.read_text() == "hello again"
    mask = os.umask(0)
    os.umask(mask)
    assert stat.S_IMODE(os.stat(target).st_mode) == 0o666 & ~mask  # not mkstemp's 0600
    assert _listing(target.parent) == ["a.txt"]


# ----------------------------------------------------------------------------------------------- real writers
def _fail_half_way_in_write_text(monkeypatch: pytest.MonkeyPatch, target: Path, sizes: list[int]) -> None:
    """Path.write_text of the temporary file of ``target`` writes half of the text, then the disk is full."""
    real = Path.write_text

    def write_text(self: Path, data: str, encoding: str | None = None, errors=None, newline=None) -> int:  # noqa: ANN001
        if self.parent == target.parent and self.name.startswith(f".{target.name}."):
            with self.open("w", encoding=encoding, errors=errors, newline=newline) as fh:
                fh.write(data[: len(data) // 2])
            sizes.append(self.stat().st_size)
            raise _disk_full()
        return real(self, data, encoding=encoding, errors=errors, newline=newline)

    monkeypatch.setattr(Path, "write_text", write_text)


def test_urdf_export_failing_mid_write_keeps_the_previous_urdf(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    from spm_pin.urdf import export_urdf

    target = tmp_path / "spm.urdf"
    export_urdf(Design.from_degrees(47.2, 91.7, 88.4, 0.012, 0.1659), target)
    previous = target.read_bytes()
    sizes: list[int] = []
    _fail_half_way_in_write_text(monkeypatch, target, sizes)
    with pytest.raises(OSError, match="No space left"):
        export_urdf(Design.from_degrees(60.0, 75.0, 75.0, 0.01, 0.2), target)
    flags = ["--alpha1", "60", "--alpha2", "75", "--beta", "75", "--a", "0.01", "--R", "0.2"]
    assert cli.main(["urdf", "export", *flags, "-o", str(target)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "No space left" in err
    assert len(sizes) == 2 and all(s > 1000 for s in sizes)  # the failures came after a real partial write
    assert target.read_bytes() == previous
    assert _listing(tmp_path) == ["spm.urdf"]


@pytest.mark.parametrize("failing", ["arrays", "json"])
def test_study_checkpoint_failing_mid_write_keeps_the_previous_checkpoint(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str], failing: str
) -> None:
    """The checkpoint write of generation 2 fails half-way through its arrays file, or half-way through its
    JSON (after the new arrays file is in place): the study stops with a one-line error, generation 1's
    checkpoint is intact and consistent (its JSON with its own arrays), and resuming from it ends as an
    uninterrupted run does."""
    from test_study import NO_PICTURES, TINY

    from spm_pin.study import checkpoint, load_checkpoint

    cfg = tmp_path / "study.toml"
    cfg.write_text(TINY + NO_PICTURES)
    out = tmp_path / "run"
    written: list[str] = []
    real = checkpoint._save_bytes

    def save_bytes(tmp: Path, data: bytes) -> None:
        kind = "arrays" if tmp.name.startswith(".checkpoint-") else "json"
        if kind == failing and written.count(kind) == 2:  # generation 2's: half of it, then the disk is full
            with tmp.open("wb") as fh:
                fh.write(data[: len(data) // 2])
                fh.flush()
            assert tmp.stat().st_size == len(data) // 2 > 100
            raise _disk_full()
        real(tmp, data)
        written.append(kind)

    monkeypatch.setattr(checkpoint, "_save_bytes", save_bytes)
    from spm_pin.study import loop

    monkeypatch.setattr(loop, "CHECKPOINT_INTERVAL_S", 0.0)  # a checkpoint after every generation
    assert cli.main(["study", "run", str(cfg), "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "No space left" in err
    monkeypatch.undo()
    # the checkpoints before generation 1 and after it, and for a failing JSON generation 2's arrays
    assert written == ["arrays", "json"] * 2 + (["arrays"] if failing == "json" else [])
    assert len(list(out.glob("checkpoint-*.npz"))) == (2 if failing == "json" else 1)
    assert load_checkpoint(out).generation == 1
    assert not [name for name in _listing(out) if name.endswith(".tmp")]
    assert cli.main(["study", "resume", str(out), "--quiet"]) == 0
    assert len(list(out.glob("checkpoint-*.npz"))) == 1  # the stray arrays file is gone
    fresh = tmp_path / "fresh"
    assert cli.main(["study", "run", str(cfg), "--out", str(fresh), "--quiet"]) == 0
    assert (out / "pareto.csv").read_bytes() == (fresh / "pareto.csv").read_bytes()
