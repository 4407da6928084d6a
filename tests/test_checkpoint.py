"""The study's checkpoint is data, not code: checkpoint.json + checkpoint-<hash>.npz, read without unpickling.

A round trip restores every attribute of the search (compared recursively with the original, so that state
a later pymoo adds is noticed) and the continued runs agree bit for bit; a damaged, truncated or edited
checkpoint is a one-line error (exit 2); 0.1.0's pickle is read only with --trust-pickle.
"""

from __future__ import annotations

import hashlib
import io
import json
import math
import pickle
import tomllib
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from test_study import NO_PICTURES, TINY

from spm_pin import cli
from spm_pin.config import ParallelSettings, StudyConfig
from spm_pin.errors import SpmError
from spm_pin.study import (
    StudyInterrupted,
    load_checkpoint,
    make_backend,
    new_state,
    run_generations,
    write_checkpoint,
)


def _same(a: Any, b: Any, path: str, seen: set[tuple[int, int]]) -> None:
    """Assert that ``a`` and ``b`` hold the same state, recursively (objects by their attributes)."""
    if (id(a), id(b)) in seen:
        return
    seen.add((id(a), id(b)))
    assert type(a) is type(b), f"{path}: {type(a).__name__} != {type(b).__name__}"
    if isinstance(a, np.random.Generator):
        assert a.bit_generator.state == b.bit_generator.state, path
    elif isinstance(a, np.ndarray) and a.dtype != object:
        assert a.dtype == b.dtype and a.shape == b.shape, path
        np.testing.assert_array_equal(a, b, err_msg=path)
    elif isinstance(a, np.ndarray | list | tuple):
        assert len(a) == len(b), f"{path}: {len(a)} != {len(b)} items"
        for k, (x, y) in enumerate(zip(a, b, strict=True)):
            _same(x, y, f"{path}[{k}]", seen)
    elif isinstance(a, dict):
        assert a.keys() == b.keys(), f"{path}: keys {sorted(map(str, a))} != {sorted(map(str, b))}"
        for k in a:
            _same(a[k], b[k], f"{path}[{k!r}]", seen)
    elif isinstance(a, set | frozenset | str | bytes | int | bool | type(None)):
        assert a == b, f"{path}: {a!r} != {b!r}"
    elif isinstance(a, float):
        assert a == b or (math.isnan(a) and math.isnan(b)), f"{path}: {a!r} != {b!r}"
    elif callable(a) and not hasattr(a, "__dict__"):  # functions of numpy, builtins
        assert a is b, path
    elif hasattr(a, "__dict__"):
        _same(vars(a), vars(b), f"{path}.", seen)
    else:
        assert a == b, f"{path}: {a!r} != {b!r}"


def _config(text: str) -> StudyConfig:
    return StudyConfig.from_config(tomllib.loads(text), default_name="tiny")


ONE_POPULATION = TINY.replace(
    "population = 8\n", "population = 6\nsplit_families = false\nmirror_prob = 0.1\ndifference_prob = 0.3\n"
)


@pytest.mark.parametrize("text", [TINY, ONE_POPULATION], ids=["two-families", "one-population"])
@pytest.mark.parametrize("stop", [0, 2])
def test_round_trip_restores_the_whole_search_and_continues_bit_for_bit(tmp_path: Path, text: str, stop: int) -> None:
    config = _config(text.replace("generations = 3", "generations = 5"))
    backend = make_backend(config.evaluation, config.template, ParallelSettings(workers=1))
    state = new_state(config)
    (tmp_path / "a").mkdir()
    write_checkpoint(tmp_path / "a", state)  # as `study run` does before the first generation
    with pytest.raises(StudyInterrupted):
        run_generations(state, config, backend, tmp_path / "a", stop_after=stop)
    loaded = load_checkpoint(tmp_path / "a")
    assert loaded.generation == state.generation == stop
    _same(state.algorithm, loaded.algorithm, "algorithm", set())  # pymoo's state, attribute for attribute
    for name in ("config_raw", "generation", "hv", "feasible_fraction", "wall_time", "complete", "history"):
        _same(getattr(state, name), getattr(loaded, name), name, set())
    # the checkpoint holds data only: JSON and an npz without objects
    doc = json.loads((tmp_path / "a" / "checkpoint.json").read_text())
    assert doc["format"] == "spm_pin study checkpoint" and doc["version"] == 2
    with np.load(tmp_path / "a" / doc["arrays"], allow_pickle=False) as npz:
        assert all(npz[k].dtype != object for k in npz.files)
    run_generations(state, config, backend, tmp_path / "a")
    run_generations(loaded, config, backend, tmp_path / "b")
    assert state.complete and loaded.complete and loaded.generation == 5
    np.testing.assert_array_equal(state.history, loaded.history)
    assert state.hv == loaded.hv and state.feasible_fraction == loaded.feasible_fraction
    _same(state.algorithm.pop, loaded.algorithm.pop, "final population", set())


def _interrupted(tmp_path: Path) -> Path:
    cfg = tmp_path / "s.toml"
    cfg.write_text(TINY + NO_PICTURES)
    out = tmp_path / "out"
    assert cli.main(["study", "run", str(cfg), "--out", str(out), "--quiet", "--stop-after", "2"]) == 130
    return out


def _rewrite(out: Path, doc: dict[str, Any], arrays: dict[str, np.ndarray] | None = None) -> None:
    """Write ``doc`` (and ``arrays``) as a checkpoint whose hashes are right: damage that the hashes do not
    catch."""
    if arrays is not None:
        buffer = io.BytesIO()
        np.savez(buffer, **arrays)
        blob = buffer.getvalue()
        (out / doc["arrays"]).unlink()
        doc["arrays_sha256"] = hashlib.sha256(blob).hexdigest()
        doc["arrays"] = f"checkpoint-{doc['arrays_sha256'][:16]}.npz"
        (out / doc["arrays"]).write_bytes(blob)
    doc.pop("sha256", None)
    canonical = json.dumps(doc, sort_keys=True, separators=(",", ":")).encode()
    doc["sha256"] = hashlib.sha256(canonical).hexdigest()
    (out / "checkpoint.json").write_text(json.dumps(doc))


def _arrays(out: Path, doc: dict[str, Any]) -> dict[str, np.ndarray]:
    with np.load(out / doc["arrays"], allow_pickle=False) as npz:
        return {k: npz[k] for k in npz.files}


def _truncate(path: Path) -> None:
    path.write_bytes(path.read_bytes()[: path.stat().st_size // 2])


def _edit_generation(out: Path, doc: dict[str, Any]) -> None:
    text = (out / "checkpoint.json").read_text()
    (out / "checkpoint.json").write_text(text.replace('"generation": 2', '"generation": 1'))


def _other_arrays(out: Path, doc: dict[str, Any]) -> None:
    arrays = _arrays(out, doc)
    arrays["history"][0, 2] += 1e-9
    buffer = io.BytesIO()
    np.savez(buffer, **arrays)
    (out / doc["arrays"]).write_bytes(buffer.getvalue())


def _history_of_the_wrong_width(out: Path, doc: dict[str, Any]) -> None:
    arrays = _arrays(out, doc)
    arrays["history"] = arrays["history"][:, :-1]
    _rewrite(out, doc, arrays)


def _population_of_the_wrong_size(out: Path, doc: dict[str, Any]) -> None:
    doc["state"]["search"]["islands"][0]["pop"]["size"] += 1
    _rewrite(out, doc)


def _arrays_elsewhere(out: Path, doc: dict[str, Any]) -> None:
    doc["arrays"] = "../elsewhere.npz"
    _rewrite(out, doc)


def _hv_of_text(out: Path, doc: dict[str, Any]) -> None:
    doc["state"]["hv"][0] = "1.0"
    _rewrite(out, doc)


def _random_state_of_another_kind(out: Path, doc: dict[str, Any]) -> None:
    doc["state"]["search"]["islands"][1]["random_state"]["bit_generator"] = "os.system"
    _rewrite(out, doc)


def _another_seed(out: Path, doc: dict[str, Any]) -> None:
    doc["state"]["config"]["study"]["seed"] = 8  # the islands' seeds no longer match the config's search
    _rewrite(out, doc)


DAMAGE = {
    "json truncated": (lambda out, doc: _truncate(out / "checkpoint.json"), "not JSON"),
    "json not text": (lambda out, doc: (out / "checkpoint.json").write_bytes(b"\x80\x81\xfe" * 30), "UTF-8"),
    "json edited": (_edit_generation, "SHA-256"),
    "arrays truncated": (lambda out, doc: _truncate(out / doc["arrays"]), "truncated or changed"),
    "arrays missing": (lambda out, doc: (out / doc["arrays"]).unlink(), "missing"),
    "arrays of another checkpoint": (_other_arrays, "truncated or changed"),
    "history of the wrong width": (_history_of_the_wrong_width, "history"),
    "population of the wrong size": (_population_of_the_wrong_size, "damaged"),
    "arrays elsewhere": (_arrays_elsewhere, "checkpoint-<hash>.npz"),
    "hypervolume not a number": (_hv_of_text, "not a number"),
    "unknown bit generator": (_random_state_of_another_kind, "bit generator"),
    "config of another search": (_another_seed, "does not match"),
    "another version": (lambda out, doc: _rewrite(out, {**doc, "version": 3}), "format version 3"),
    "not a checkpoint": (lambda out, doc: (out / "checkpoint.json").write_text("[1, 2]"), "not a spm_pin"),
}


@pytest.mark.parametrize("damage", list(DAMAGE))
def test_a_damaged_checkpoint_is_a_one_line_error(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], damage: str
) -> None:
    out = _interrupted(tmp_path)
    doc = json.loads((out / "checkpoint.json").read_text())
    spoil, expected = DAMAGE[damage]
    spoil(out, doc)
    capsys.readouterr()
    assert cli.main(["study", "resume", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    assert expected in err and "checkpoint.json" in err, err
    with pytest.raises(SpmError):
        load_checkpoint(out)


class _Trap:
    """Unpickled, it leaves a file behind: what a crafted pickle could do (any code)."""

    def __init__(self, path: Path) -> None:
        self.path = path

    def __reduce__(self) -> tuple[Any, ...]:
        return (Path.touch, (self.path,))


def test_loading_a_checkpoint_runs_no_code(tmp_path: Path) -> None:
    """An arrays file holding a pickled object (with the right hashes) is refused, not unpickled."""
    out = _interrupted(tmp_path)
    doc = json.loads((out / "checkpoint.json").read_text())
    arrays = _arrays(out, doc)
    trap = tmp_path / "code-ran"
    arrays["history"] = np.array([_Trap(trap)], dtype=object)
    _rewrite(out, doc, arrays)
    with pytest.raises(SpmError, match="damaged checkpoint"):
        load_checkpoint(out)
    assert not trap.exists()


def test_a_pickle_of_0_1_0_is_read_only_when_trusted(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """checkpoint.pkl without --trust-pickle: the one-line error that says how to go on, and nothing of it
    is unpickled; with the flag it is unpickled (here: the trap runs, and it is no study state)."""
    out = tmp_path / "old"
    out.mkdir()
    trap = tmp_path / "code-ran"
    (out / "checkpoint.pkl").write_bytes(pickle.dumps({"version": 1, "state": _Trap(trap)}))
    assert cli.main(["study", "resume", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    assert "checkpoint.pkl is a pickle from spm_pin 0.1.0: loading it could run code; rerun the study" in err
    assert "--trust-pickle" in err and not trap.exists()
    assert cli.main(["study", "resume", str(out), "--trust-pickle"]) == 2
    assert "not a study checkpoint" in capsys.readouterr().err and trap.exists()


def test_a_checkpoint_the_format_cannot_hold_fails_at_set_up(tmp_path: Path) -> None:
    """State that the format does not know (here: an archive) is an error when written, not a resume that
    silently differs."""
    from pymoo.util.archive import Archive

    config = _config(TINY)
    state = new_state(config)
    state.algorithm.islands[0].archive = Archive()
    with pytest.raises(SpmError, match="archive"):
        write_checkpoint(tmp_path, state)
    assert not (tmp_path / "checkpoint.json").exists()


def test_checkpoints_are_throttled_but_the_last_generation_is_always_written(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """With the interval not yet passed, no generation is written as it completes; when the backend fails in
    generation 4 the checkpoint on disk is generation 3's, and resuming it ends as an uninterrupted run."""
    from spm_pin import study
    from spm_pin.study.backends import BackendError

    config = StudyConfig.from_config(tomllib.loads(TINY.replace("generations = 3", "generations = 6")), "tiny")
    inner = study.make_backend(config.evaluation, config.template, ParallelSettings(workers=1))
    calls = []

    class Failing:
        description = "fails in generation 4"

        def map(self, xs: np.ndarray) -> list:
            calls.append(len(xs))
            if len(calls) == 4:
                raise BackendError("the cluster is gone")
            return inner.map(xs)

        def close(self) -> None:
            pass

    writes: list[int] = []
    real = study.loop.write_snapshot

    def counting(out: Path, snap: study.Snapshot) -> None:
        writes.append(snap.body["generation"])
        real(out, snap)

    state = study.new_state(config)
    out = tmp_path / "run"
    monkeypatch.setattr(study.loop, "write_snapshot", counting)
    monkeypatch.setattr(study.loop, "CHECKPOINT_INTERVAL_S", 3600.0)
    with pytest.raises(SpmError, match="resume"):
        study.run_generations(state, config, Failing(), out)
    monkeypatch.undo()
    assert writes == [3]  # nothing while the interval runs, generation 3's when the run stops
    saved = study.load_checkpoint(out)
    assert saved.generation == 3 and saved.n_evaluations == 24
    full = study.new_state(config)
    study.run_generations(full, config, inner, tmp_path / "full")
    study.run_generations(saved, config, inner, out)
    np.testing.assert_array_equal(saved.history, full.history)
    np.testing.assert_array_equal(saved.archive, full.archive)
    assert saved.hv == full.hv
