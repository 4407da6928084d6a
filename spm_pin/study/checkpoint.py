"""The study's checkpoint: data, not code (written atomically, at most every few seconds and whenever the
study stops: :data:`spm_pin.study.loop.CHECKPOINT_INTERVAL_S`).

A checkpoint is two files in the results folder: ``checkpoint.json`` (the config as run, the counters, the
hypervolume history, the random generators' states and the search's structure, with a format version and a
SHA-256 of its own content) and the arrays it names, ``checkpoint-<hash>.npz`` (the history and every
individual of the search's populations; numpy arrays only, read with ``allow_pickle=False``), whose SHA-256
the JSON holds. Loading either cannot run code: the search is rebuilt from the config and its state set
from the data (:mod:`spm_pin.study.search_state`). The arrays file is written first, under a name of its
own, then the JSON is renamed into place; so a reader sees either the old pair or the new one, and an
interrupted write leaves the previous checkpoint whole. Files of spm_pin 0.1.0 (``checkpoint.pkl``, a
pickle) are read only when trusted (:mod:`spm_pin.study.legacy`).
"""

from __future__ import annotations

import hashlib
import io
import json
import re
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..atomic import atomic_write
from ..config.study import StudyConfig
from ..errors import SpmError
from .archive import rebuild_archive
from .legacy import LEGACY_CHECKPOINT_NAME, load_legacy_checkpoint
from .search_state import (
    CheckpointDamaged,
    CheckpointUnsupported,
    capture_search,
    checked_array,
    checked_field,
    restore_search,
)

# keep StudyState a name of this module: 0.1.0's pickles name it spm_pin.study.checkpoint.StudyState
from .state import StudyState, new_state

__all__ = [
    "CHECKPOINT_NAME",
    "CHECKPOINT_VERSION",
    "write_checkpoint",
    "Snapshot",
    "snapshot",
    "write_snapshot",
    "load_checkpoint",
    "has_checkpoint",
]


#: the checkpoint's JSON file; it names its arrays file, ``checkpoint-<16 hex digits>.npz``
CHECKPOINT_NAME = "checkpoint.json"

#: version of the checkpoint format (1 was 0.1.0's pickle)
CHECKPOINT_VERSION = 2

_FORMAT = "spm_pin study checkpoint"
_ARRAYS_NAME = re.compile(r"checkpoint-[0-9a-f]{16}\.npz")


# ------------------------------------------------------------------------------------------------ writing
def _canonical(doc: dict[str, Any]) -> bytes:
    return json.dumps(doc, sort_keys=True, separators=(",", ":")).encode("utf-8")


def _npz_bytes(arrays: dict[str, np.ndarray]) -> bytes:
    buffer = io.BytesIO()
    np.savez(buffer, **arrays)  # type: ignore[arg-type]
    return buffer.getvalue()


def _save_bytes(tmp: Path, data: bytes) -> None:
    """Write ``data`` to the temporary file ``tmp`` (a function of its own: the tests fail it half-way)."""
    with tmp.open("wb") as fh:
        fh.write(data)


def _save_text(tmp: Path, text: str) -> None:
    """Write ``text`` (UTF-8) to the temporary file ``tmp``."""
    _save_bytes(tmp, text.encode("utf-8"))


def write_checkpoint(out: Path, state: StudyState) -> None:
    """Write ``state`` to ``out/checkpoint.json`` and its arrays file, atomically and consistently.

    The arrays file (a new name: its hash) is written first, then the JSON that names it replaces the old
    one; the arrays files that no JSON names any more are removed last. Raises :class:`SpmError` if the
    search holds state that the format cannot represent.
    """
    write_snapshot(out, snapshot(state))


@dataclass(frozen=True)
class Snapshot:
    """A study's state captured as data (the checkpoint's JSON body and its arrays), ready to be written.

    Capturing copies everything it takes from the search: the search may go on and a snapshot taken after
    generation k still writes the state after generation k.
    """

    body: dict[str, Any]
    arrays: dict[str, np.ndarray]


def snapshot(state: StudyState) -> Snapshot:
    """Capture ``state`` (about 2 ms for the paper's study; writing it costs several times more)."""
    arrays: dict[str, np.ndarray] = {"history": np.array(state.history, dtype=np.float64)}
    if state.archive is not None:
        arrays["archive"] = np.array(state.archive, dtype=np.int64)
    search = capture_search(state.algorithm, arrays)
    body = {
        "config": state.config_raw,
        "generation": int(state.generation),
        "wall_time": float(state.wall_time),
        "complete": bool(state.complete),
        "hv": [float(v) for v in state.hv],
        "hv_population": [float(v) for v in state.hv_population],
        "solves_done": int(state.solves_done),
        "hv_solves": [float(v) for v in state.hv_solves],
        "solve_evaluations": int(state.solve_evaluations),
        "polish_done": int(state.polish_done),
        "hv_polish": [float(v) for v in state.hv_polish],
        "polish_evaluations": int(state.polish_evaluations),
        "feasible_fraction": [float(v) for v in state.feasible_fraction],
        "search": search,
    }
    return Snapshot(body, arrays)


def write_snapshot(out: Path, snap: Snapshot) -> None:
    """Write a :class:`Snapshot` as :func:`write_checkpoint` does."""
    out = Path(out)
    blob = _npz_bytes(snap.arrays)
    digest = hashlib.sha256(blob).hexdigest()
    arrays_name = f"checkpoint-{digest[:16]}.npz"
    from .. import __version__

    doc: dict[str, Any] = {
        "format": _FORMAT,
        "version": CHECKPOINT_VERSION,
        "spm_pin": __version__,
        "arrays": arrays_name,
        "arrays_sha256": digest,
        "state": snap.body,
    }
    try:
        text = _canonical(doc)
    except (TypeError, ValueError) as err:  # a config value that JSON cannot hold
        raise CheckpointUnsupported(f"cannot write the checkpoint as JSON: {err}") from None
    doc["sha256"] = hashlib.sha256(text).hexdigest()
    atomic_write(out / arrays_name, lambda tmp: _save_bytes(tmp, blob))
    atomic_write(out / CHECKPOINT_NAME, lambda tmp: _save_text(tmp, json.dumps(doc, indent=1) + "\n"))
    for stale in out.glob("checkpoint-*.npz"):
        if stale.name != arrays_name and _ARRAYS_NAME.fullmatch(stale.name):
            stale.unlink(missing_ok=True)


# ------------------------------------------------------------------------------------------------ reading
def _read_arrays(path: Path, digest: str) -> dict[str, np.ndarray]:
    try:
        blob = path.read_bytes()
    except FileNotFoundError:
        raise CheckpointDamaged(f"its arrays file {path.name} is missing") from None
    if hashlib.sha256(blob).hexdigest() != digest:
        raise CheckpointDamaged(f"{path.name} is not the arrays file it was written with (truncated or changed)")
    with np.load(io.BytesIO(blob), allow_pickle=False) as npz:
        return {k: npz[k] for k in npz.files}


def _load_json(path: Path, out: Path) -> StudyState:
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except UnicodeDecodeError:
        raise CheckpointDamaged("not UTF-8 text") from None
    except json.JSONDecodeError as err:
        raise CheckpointDamaged(f"not JSON ({err.msg} at line {err.lineno})") from None
    if not isinstance(doc, dict) or doc.get("format") != _FORMAT:
        raise CheckpointDamaged("not a spm_pin checkpoint")
    version = doc.get("version")
    if version != CHECKPOINT_VERSION:
        raise SpmError(
            f"{path}: a checkpoint of format version {version!r} (written by spm_pin {doc.get('spm_pin', '?')}); "
            f"this spm_pin reads version {CHECKPOINT_VERSION}: resume it with the spm_pin that wrote it, "
            "or rerun the study"
        )
    claimed = doc.pop("sha256", None)
    if claimed != hashlib.sha256(_canonical(doc)).hexdigest():
        raise CheckpointDamaged("its content does not match its SHA-256 (truncated or edited)")
    name = checked_field(doc, "arrays", str, "checkpoint")
    if not _ARRAYS_NAME.fullmatch(name):
        raise CheckpointDamaged(f"arrays file name {name!r} is not of the form checkpoint-<hash>.npz")
    arrays = _read_arrays(path.parent / name, checked_field(doc, "arrays_sha256", str, "checkpoint"))
    body = checked_field(doc, "state", dict, "checkpoint")
    config_raw = _as_it_ran(checked_field(body, "config", dict, "state"), body.get("search"))
    try:
        config = StudyConfig.from_config(config_raw, default_name=out.name)
    except SpmError as err:
        raise SpmError(f"{path}: the config of the checkpoint: {err}") from None
    state = new_state(config)
    state.config_raw = config_raw
    state.generation = checked_field(body, "generation", int, "state")
    state.wall_time = float(checked_field(body, "wall_time", (int, float), "state"))
    state.complete = checked_field(body, "complete", bool, "state")
    hv = checked_field(body, "hv", list, "state")
    ff = checked_field(body, "feasible_fraction", list, "state")
    if not all(isinstance(v, int | float) and not isinstance(v, bool) for v in [*hv, *ff]):
        raise CheckpointDamaged("state.hv or state.feasible_fraction holds a value that is not a number")
    if not len(hv) == len(ff) == state.generation >= 0:
        raise CheckpointDamaged(
            f"{len(hv)} hypervolumes and {len(ff)} feasible shares for {state.generation} generations"
        )
    state.hv, state.feasible_fraction = [float(v) for v in hv], [float(v) for v in ff]
    state.history = checked_array(arrays, "history", "f", (None, state.history.shape[1])).copy()
    if "archive" in arrays:
        archive = checked_array(arrays, "archive", "i", (None,)).astype(np.int64)
        if archive.size and (archive.min() < 0 or archive.max() >= state.history.shape[0]):
            raise CheckpointDamaged("the archive names rows that the history does not have")
        hv_pop = checked_field(body, "hv_population", list, "state")
        if len(hv_pop) != state.generation or not all(isinstance(v, int | float) for v in hv_pop):
            raise CheckpointDamaged(f"state.hv_population: {len(hv_pop)} values for {state.generation} generations")
        state.archive, state.hv_population = archive, [float(v) for v in hv_pop]
        state.solves_done, state.hv_solves, state.solve_evaluations = _stage(body, "solve", "rounds", 2)
        state.polish_done, state.hv_polish, state.polish_evaluations = _stage(body, "polish", "sweeps")
    else:  # written before the archive: hv was the population's; the archive is a function of the history
        state.hv_population = state.hv
        state.archive, state.hv = rebuild_archive(state.history, config.hv_reference)
    restore_search(state.algorithm, checked_field(body, "search", dict, "state"), arrays)
    return state


def _stage(body: dict[str, Any], name: str, unit: str, most: int | None = None) -> tuple[int, list[float], int]:
    """The steps done, the archive's hypervolume after each and their evaluations of a stage after the
    generations (``name`` "solve": the rounds of local solves; "polish": the polish sweeps), from the keys
    ``solves_done``, ``hv_solves``, ``solve_evaluations`` (``polish_done``, ``hv_polish``,
    ``polish_evaluations``); none for a checkpoint written before the stage existed."""
    done_key = "polish_done" if name == "polish" else f"{name}s_done"
    hv_key = "hv_polish" if name == "polish" else f"hv_{name}s"
    evals_key = f"{name}_evaluations"
    done = checked_field(body, done_key, int, "state") if done_key in body else 0
    if done < 0 or (most is not None and (done > most or (done and evals_key not in body))):
        limit = "at least 0" if most is None else f"0-{most}, with their evaluations"
        raise CheckpointDamaged(f"state.{done_key}: {done} {unit} ({limit})")
    hv = checked_field(body, hv_key, list, "state") if hv_key in body else []
    if len(hv) != done or not all(isinstance(v, int | float) for v in hv):
        raise CheckpointDamaged(f"state.{hv_key}: {len(hv)} values for {done} {unit}")
    evaluations = checked_field(body, evals_key, int, "state") if evals_key in body else 0
    return done, [float(v) for v in hv], evaluations


def has_checkpoint(out: Path) -> bool:
    """Whether ``out`` holds a checkpoint (of this format or of spm_pin 0.1.0)."""
    out = Path(out)
    return (out / CHECKPOINT_NAME).is_file() or (out / LEGACY_CHECKPOINT_NAME).is_file()


def _as_it_ran(config_raw: dict[str, Any], search: Any) -> dict[str, Any]:
    """``config_raw`` with the search keys whose defaults have changed set as the checkpoint's study ran,
    where its config does not set them. Done here, before the search is built from the config, because the
    search holds the settings:

    - ``restart_generations = 0`` if its family search was written before the restarts existed (its data has
      no ``restarts``): it resumes without restarts, though the default now has them;
    - ``generations``, from the search's own termination (config.toml has kept the resolved count since the
      default went from 200 to 130): it resumes to the generations it was started for.
    """
    algorithm = config_raw.get("algorithm", {})
    if not isinstance(algorithm, dict) or not isinstance(search, dict):
        return config_raw
    filled = dict(algorithm)
    if search.get("class") == "FamilySplitSearch" and "restarts" not in search:
        filled.setdefault("restart_generations", 0)
    islands = search.get("islands")
    if "generations" not in filled and isinstance(islands, list) and islands and isinstance(islands[0], dict):
        termination = islands[0].get("termination")
        n_max_gen = termination.get("n_max_gen") if isinstance(termination, dict) else None
        if isinstance(n_max_gen, int) and not isinstance(n_max_gen, bool):
            filled["generations"] = n_max_gen
    return {**config_raw, "algorithm": filled}


def load_checkpoint(out: Path, trust_pickle: bool = False) -> StudyState:
    """The state saved in ``out`` (raises :class:`SpmError`, one line, if there is none or it is damaged).

    ``out/checkpoint.json`` and its arrays file if present; otherwise spm_pin 0.1.0's ``checkpoint.pkl``,
    only if ``trust_pickle`` (unpickling a file can run any code).
    """
    out = Path(out)
    path = out / CHECKPOINT_NAME
    if not path.is_file():
        legacy = out / LEGACY_CHECKPOINT_NAME
        if legacy.is_file():
            return load_legacy_checkpoint(legacy, trust_pickle)
        raise SpmError(f"{out}: no {CHECKPOINT_NAME}; not a study folder, or the study never started")
    try:
        return _load_json(path, out)
    except CheckpointDamaged as err:
        raise SpmError(f"{path}: damaged checkpoint: {err}; it cannot be resumed: rerun the study") from None
    except (OSError, ValueError, zipfile.BadZipFile, EOFError, KeyError, TypeError, IndexError) as err:
        reason = str(err).splitlines()[0] if str(err) else type(err).__name__
        raise SpmError(f"{path}: damaged checkpoint: {reason}; it cannot be resumed: rerun the study") from None
