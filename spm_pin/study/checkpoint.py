"""The study's state and its checkpoint: data, not code (written atomically after every generation).

A checkpoint is two files in the results folder: ``checkpoint.json`` (the config as run, the counters, the
hypervolume history, the random generators' states and the search's structure, with a format version and a
SHA-256 of its own content) and the arrays it names, ``checkpoint-<hash>.npz`` (the history and every
individual of the search's populations; numpy arrays only, read with ``allow_pickle=False``), whose SHA-256
the JSON holds. Loading either cannot run code: the search is rebuilt from the config and its state set
from the data. The arrays file is written first, under a name of its own, then the JSON is renamed into
place; so a reader sees either the old pair or the new one, and an interrupted write leaves the previous
checkpoint whole. Files of spm_pin 0.1.0 (``checkpoint.pkl``, a pickle) are read only when trusted.
"""

from __future__ import annotations

import hashlib
import io
import json
import pickle
import re
import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from pymoo.core.individual import Individual
from pymoo.core.population import Population

from ..atomic import atomic_write
from ..config.study import StudyConfig
from ..errors import SpmError
from ..evaluate import CONSTRAINT_NAMES, VARIABLE_NAMES
from .problem import SpmProblem
from .search import FamilySplitSearch, make_search

__all__ = [
    "HISTORY_COLUMNS",
    "history_columns",
    "CHECKPOINT_NAME",
    "LEGACY_CHECKPOINT_NAME",
    "CHECKPOINT_VERSION",
    "StudyState",
    "new_state",
    "write_checkpoint",
    "load_checkpoint",
    "has_checkpoint",
]


def history_columns(names: tuple[str, ...] = VARIABLE_NAMES) -> tuple[str, ...]:
    """The columns of the history array (and of history.csv) of a study whose variables are ``names``."""
    return ("generation", "index") + names + ("mass", "mgci") + CONSTRAINT_NAMES + ("feasible",)


#: the history's columns for the five variables of Eq. 19
HISTORY_COLUMNS: tuple[str, ...] = history_columns()


#: the checkpoint's JSON file; it names its arrays file, ``checkpoint-<16 hex digits>.npz``
CHECKPOINT_NAME = "checkpoint.json"

#: the checkpoint of spm_pin 0.1.0: a pickle, loaded only with ``trust_pickle`` (``--trust-pickle``)
LEGACY_CHECKPOINT_NAME = "checkpoint.pkl"

#: version of the checkpoint format (1 was 0.1.0's pickle)
CHECKPOINT_VERSION = 2

_FORMAT = "spm_pin study checkpoint"
_LEGACY_VERSION = 1
_ARRAYS_NAME = re.compile(r"checkpoint-[0-9a-f]{16}\.npz")
_BIT_GENERATORS = ("PCG64", "PCG64DXSM", "MT19937", "Philox", "SFC64")


@dataclass
class StudyState:
    """Everything needed to continue a study (what the checkpoint holds).

    Attributes:
        config_raw: the config tables as run; algorithm: the search
        (:class:`spm_pin.study.FamilySplitSearch`, or one pymoo NSGA-II, with their RNGs); generation:
        completed generations; history: (n_evals, len(HISTORY_COLUMNS)) array (NaN for an uncomputed
        constraint); hv: hypervolume after each generation; wall_time: seconds spent so far; complete: True
        once the last generation is done (or the search has ended early: pymoo ends an NSGA-II whose mating
        yields no new distinct design).
    """

    config_raw: dict[str, Any]
    algorithm: Any
    generation: int = 0
    history: np.ndarray = field(default_factory=lambda: np.zeros((0, len(HISTORY_COLUMNS))))
    hv: list[float] = field(default_factory=list)
    feasible_fraction: list[float] = field(default_factory=list)
    wall_time: float = 0.0
    complete: bool = False

    @property
    def n_evaluations(self) -> int:
        """Number of evaluated individuals."""
        return int(self.history.shape[0])


def new_state(config: StudyConfig) -> StudyState:
    """A freshly set-up search (its random state seeded from ``config.seed``)."""
    problem = SpmProblem(config.bounds, len(config.evaluation.constraints.active))
    algorithm = make_search(config.algorithm)
    algorithm.setup(problem, seed=config.seed, termination=("n_gen", config.algorithm.generations), verbose=False)
    width = len(history_columns(config.bounds.names))
    return StudyState(config_raw=dict(config.raw), algorithm=algorithm, history=np.zeros((0, width)))


# ------------------------------------------------------------------------------------------------ writing
class _Unsupported(SpmError):
    """The search holds state that the checkpoint format does not know (of a pymoo it was not made for)."""


def _islands(algorithm: Any) -> list[Any]:
    return list(algorithm.islands) if isinstance(algorithm, FamilySplitSearch) else [algorithm]


#: an individual's attributes (pymoo's Individual): arrays (or None), the evaluated keys, the data dict, the
#: constraint-violation config
_ARRAY_ATTRIBUTES = ("_X", "_F", "_G", "_H", "_dF", "_dG", "_dH", "_ddF", "_ddG", "_ddH", "_CV")
_INDIVIDUAL_ATTRIBUTES = frozenset((*_ARRAY_ATTRIBUTES, "evaluated", "data", "config"))


def _population_data(pop: Any, prefix: str, arrays: dict[str, np.ndarray]) -> dict[str, Any] | None:
    """Describe ``pop`` in JSON, its values as arrays ``prefix.<attribute>`` added to ``arrays``."""
    if pop is None:
        return None
    individuals = list(pop)
    default_config = Individual.default_config()
    for ind in individuals:
        unknown = set(vars(ind)) - _INDIVIDUAL_ATTRIBUTES
        if type(ind) is not Individual or unknown:
            raise _Unsupported(f"cannot checkpoint a pymoo individual of {type(ind).__name__} with {sorted(unknown)}")
        if ind.config != default_config:
            raise _Unsupported("cannot checkpoint a pymoo individual with a non-default constraint config")
    out: dict[str, Any] = {"size": len(individuals), "arrays": {}, "data": {}}
    for name in _ARRAY_ATTRIBUTES:
        values = [vars(ind)[name] for ind in individuals]
        if all(v is None for v in values):
            out["arrays"][name] = None
            continue
        if (
            not all(isinstance(v, np.ndarray) and v.ndim == 1 and v.dtype == np.float64 for v in values)
            or len({v.shape for v in values}) > 1
        ):
            raise _Unsupported(f"cannot checkpoint pymoo's {name}: not one float vector shape for the population")
        key = f"{prefix}.{name}"
        arrays[key] = np.stack(values) if values else np.zeros((0, 0))
        out["arrays"][name] = key
    out["evaluated"] = [None if ind.evaluated is None else sorted(map(str, ind.evaluated)) for ind in individuals]
    keys = sorted({k for ind in individuals for k in ind.data})
    for k in keys:
        values = [ind.data.get(k) for ind in individuals]
        present = np.array([k in ind.data for ind in individuals], dtype=bool)
        given = [v for v, p in zip(values, present, strict=True) if p]
        dtype: Any
        if all(isinstance(v, bool | np.bool_) for v in given):
            kind, dtype = "bool", np.bool_
        elif all(isinstance(v, int | np.integer) and not isinstance(v, bool | np.bool_) for v in given):
            kind, dtype = "int", np.int64
        elif all(isinstance(v, float | np.floating | int | np.integer) for v in given):
            kind, dtype = "float", np.float64
        else:
            raise _Unsupported(f"cannot checkpoint pymoo's individual data {k!r}: not numbers")
        fill = 0 if kind != "float" else np.nan
        key = f"{prefix}.data.{k}"
        arrays[key] = np.array([v if p else fill for v, p in zip(values, present, strict=True)], dtype=dtype)
        arrays[key + ".present"] = present
        out["data"][str(k)] = {"kind": kind, "array": key}
    return out


def _indices_in(sub: Any, pop: Any) -> list[int] | None:
    """Positions of ``sub``'s individuals in ``pop`` (by identity)."""
    if sub is None:
        return None
    where = {id(ind): i for i, ind in enumerate(pop if pop is not None else [])}
    try:
        return [where[id(ind)] for ind in sub]
    except KeyError:
        raise _Unsupported("cannot checkpoint pymoo's optimum: it is not part of the population") from None


def _algorithm_data(a: Any, prefix: str, arrays: dict[str, np.ndarray]) -> dict[str, Any]:
    """The state of one pymoo NSGA-II that its set-up does not give: RNG, counters, termination,
    populations."""
    t = a.termination
    if type(t).__name__ != "MaximumGenerationTermination":
        raise _Unsupported(f"cannot checkpoint the termination {type(t).__name__}")
    if a.data or a.history or a.archive is not None:
        raise _Unsupported("cannot checkpoint an NSGA-II with data, history or an archive")
    state = a.random_state.bit_generator.state
    return {
        "class": type(a).__name__,
        "pop_size": int(a.pop_size),
        "seed": None if a.seed is None else int(a.seed),
        "xl": [float(v) for v in a.problem.xl],
        "xu": [float(v) for v in a.problem.xu],
        "n_iter": None if a.n_iter is None else int(a.n_iter),
        "is_initialized": bool(a.is_initialized),
        "start_time": None if a.start_time is None else float(a.start_time),
        "termination": {
            "n_max_gen": int(t.n_max_gen),
            "perc": float(t.perc),
            "force_termination": bool(t.force_termination),
        },
        "random_state": state,
        "pop": _population_data(a.pop, f"{prefix}.pop", arrays),
        "off": _population_data(a.off, f"{prefix}.off", arrays),
        "opt": _indices_in(a.opt, a.pop),
    }


def _search_data(algorithm: Any, arrays: dict[str, np.ndarray]) -> dict[str, Any]:
    islands = [_algorithm_data(a, f"island{k}", arrays) for k, a in enumerate(_islands(algorithm))]
    if isinstance(algorithm, FamilySplitSearch):
        return {
            "class": "FamilySplitSearch",
            "ended": sorted(int(k) for k in algorithm._ended),
            "sizes": [int(s) for s in algorithm._sizes],
            "islands": islands,
        }
    return {"class": "NSGA2", "islands": islands}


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
    out = Path(out)
    arrays: dict[str, np.ndarray] = {"history": np.asarray(state.history, dtype=np.float64)}
    search = _search_data(state.algorithm, arrays)
    blob = _npz_bytes(arrays)
    digest = hashlib.sha256(blob).hexdigest()
    arrays_name = f"checkpoint-{digest[:16]}.npz"
    body = {
        "config": state.config_raw,
        "generation": int(state.generation),
        "wall_time": float(state.wall_time),
        "complete": bool(state.complete),
        "hv": [float(v) for v in state.hv],
        "feasible_fraction": [float(v) for v in state.feasible_fraction],
        "search": search,
    }
    from .. import __version__

    doc: dict[str, Any] = {
        "format": _FORMAT,
        "version": CHECKPOINT_VERSION,
        "spm_pin": __version__,
        "arrays": arrays_name,
        "arrays_sha256": digest,
        "state": body,
    }
    try:
        text = _canonical(doc)
    except (TypeError, ValueError) as err:  # a config value that JSON cannot hold
        raise _Unsupported(f"cannot write the checkpoint as JSON: {err}") from None
    doc["sha256"] = hashlib.sha256(text).hexdigest()
    atomic_write(out / arrays_name, lambda tmp: _save_bytes(tmp, blob))
    atomic_write(out / CHECKPOINT_NAME, lambda tmp: _save_text(tmp, json.dumps(doc, indent=1) + "\n"))
    for stale in out.glob("checkpoint-*.npz"):
        if stale.name != arrays_name and _ARRAYS_NAME.fullmatch(stale.name):
            stale.unlink(missing_ok=True)


# ------------------------------------------------------------------------------------------------ reading
class _Damaged(Exception):
    """A checkpoint file that is not what this module writes (truncated, edited, of another format)."""


def _get(table: Any, key: str, kinds: type | tuple[type, ...], where: str) -> Any:
    if not isinstance(table, dict) or key not in table:
        raise _Damaged(f"{where}.{key} is missing")
    value = table[key]
    if isinstance(value, bool) and bool not in (kinds if isinstance(kinds, tuple) else (kinds,)):
        raise _Damaged(f"{where}.{key} has the wrong type")
    if not isinstance(value, kinds):
        raise _Damaged(f"{where}.{key} has the wrong type")
    return value


def _array(arrays: dict[str, np.ndarray], key: Any, kind: str, shape: tuple[int | None, ...]) -> np.ndarray:
    if not isinstance(key, str) or key not in arrays:
        raise _Damaged(f"array {key!r} is missing")
    a = arrays[key]
    if (
        a.dtype.kind != kind
        or a.ndim != len(shape)
        or any(s is not None and s != n for s, n in zip(shape, a.shape, strict=True))
    ):
        want = "x".join("n" if s is None else str(s) for s in shape) or "scalar"
        raise _Damaged(f"array {key!r} has dtype {a.dtype} and shape {a.shape}, not the expected {want}")
    return a


def _population(data: Any, arrays: dict[str, np.ndarray], where: str) -> Population | None:
    if data is None:
        return None
    n = _get(data, "size", int, where)
    individuals = [Individual() for _ in range(n)]
    specs = _get(data, "arrays", dict, where)
    for name in _ARRAY_ATTRIBUTES:
        if name not in specs:
            raise _Damaged(f"{where}.arrays.{name} is missing")
        key = specs[name]
        if key is None:
            for ind in individuals:
                vars(ind)[name] = None
            continue
        a = _array(arrays, key, "f", (n, None))
        for ind, row in zip(individuals, a, strict=True):
            vars(ind)[name] = row.copy()
    evaluated = _get(data, "evaluated", list, where)
    if len(evaluated) != n:
        raise _Damaged(f"{where}.evaluated has {len(evaluated)} entries for {n} individuals")
    for ind, keys in zip(individuals, evaluated, strict=True):
        if keys is not None and not (isinstance(keys, list) and all(isinstance(k, str) for k in keys)):
            raise _Damaged(f"{where}.evaluated holds a value that is not a list of names")
        ind.evaluated = None if keys is None else set(keys)
    for k, spec in _get(data, "data", dict, where).items():
        kind = _get(spec, "kind", str, f"{where}.data")
        if kind not in ("bool", "int", "float"):
            raise _Damaged(f"{where}.data.{k}: unknown kind {kind!r}")
        values = _array(
            arrays, _get(spec, "array", str, f"{where}.data"), {"bool": "b", "int": "i", "float": "f"}[kind], (n,)
        )
        present = _array(arrays, spec["array"] + ".present", "b", (n,))
        cast = {"bool": bool, "int": int, "float": float}[kind]
        for ind, v, p in zip(individuals, values, present, strict=True):
            if p:
                ind.data[k] = cast(v)
    return Population.create(*individuals) if individuals else Population.empty()


def _random_state(state: Any, where: str) -> np.random.Generator:
    name = _get(state, "bit_generator", str, where)
    if name not in _BIT_GENERATORS:
        raise _Damaged(f"{where}: unknown bit generator {name!r}")
    bit_generator = getattr(np.random, name)()
    try:
        bit_generator.state = state
    except (TypeError, ValueError, KeyError, OverflowError) as err:
        raise _Damaged(f"{where}: {err}") from None
    return np.random.Generator(bit_generator)


def _restore_algorithm(a: Any, data: Any, arrays: dict[str, np.ndarray], where: str) -> None:
    """Set the state of the freshly set-up NSGA-II ``a`` from ``data`` (checked against its set-up)."""
    expected = {
        "class": type(a).__name__,
        "pop_size": int(a.pop_size),
        "seed": None if a.seed is None else int(a.seed),
        "xl": [float(v) for v in a.problem.xl],
        "xu": [float(v) for v in a.problem.xu],
    }
    for key, value in expected.items():
        if not isinstance(data, dict) or data.get(key) != value:
            raise _Damaged(f"{where}.{key} does not match the search of the checkpoint's config")
    t = _get(data, "termination", dict, where)
    if _get(t, "n_max_gen", int, f"{where}.termination") != a.termination.n_max_gen:
        raise _Damaged(f"{where}.termination does not match the generations of the checkpoint's config")
    a.random_state = _random_state(_get(data, "random_state", dict, where), f"{where}.random_state")
    n_iter = data.get("n_iter")
    if n_iter is not None and (not isinstance(n_iter, int) or isinstance(n_iter, bool)):
        raise _Damaged(f"{where}.n_iter has the wrong type")
    a.n_iter = n_iter
    a.is_initialized = _get(data, "is_initialized", bool, where)
    start = data.get("start_time")
    a.start_time = None if start is None else float(_get(data, "start_time", (int, float), where))
    a.termination.perc = float(_get(t, "perc", (int, float), f"{where}.termination"))
    a.termination.force_termination = _get(t, "force_termination", bool, f"{where}.termination")
    a.pop = _population(data.get("pop"), arrays, f"{where}.pop")
    a.off = _population(data.get("off"), arrays, f"{where}.off")
    opt = data.get("opt")
    if opt is None:
        a.opt = None
    else:
        if a.pop is None or not isinstance(opt, list) or not all(type(i) is int and 0 <= i < len(a.pop) for i in opt):
            raise _Damaged(f"{where}.opt is not a list of indices into the population")
        a.opt = a.pop[opt]
    for callback in (a.display, a.callback):
        if callback is not None:
            callback.is_initialized = a.is_initialized


def _restore_search(algorithm: Any, data: Any, arrays: dict[str, np.ndarray]) -> None:
    where = "state.search"
    kind = _get(data, "class", str, where)
    expected = "FamilySplitSearch" if isinstance(algorithm, FamilySplitSearch) else "NSGA2"
    if kind != expected:
        raise _Damaged(f"{where}: a {kind} checkpoint, but its config sets up a {expected}")
    islands = _get(data, "islands", list, where)
    ours = _islands(algorithm)
    if len(islands) != len(ours):
        raise _Damaged(f"{where}: {len(islands)} populations, but its config sets up {len(ours)}")
    for k, (a, d) in enumerate(zip(ours, islands, strict=True)):
        _restore_algorithm(a, d, arrays, f"{where}.islands[{k}]")
    if isinstance(algorithm, FamilySplitSearch):
        ended = _get(data, "ended", list, where)
        sizes = _get(data, "sizes", list, where)
        if not all(type(k) is int and 0 <= k < len(ours) for k in ended) or not all(type(s) is int for s in sizes):
            raise _Damaged(f"{where}: ended or sizes are not integers")
        algorithm._ended = set(ended)
        algorithm._sizes = list(sizes)


def _read_arrays(path: Path, digest: str) -> dict[str, np.ndarray]:
    try:
        blob = path.read_bytes()
    except FileNotFoundError:
        raise _Damaged(f"its arrays file {path.name} is missing") from None
    if hashlib.sha256(blob).hexdigest() != digest:
        raise _Damaged(f"{path.name} is not the arrays file it was written with (truncated or changed)")
    with np.load(io.BytesIO(blob), allow_pickle=False) as npz:
        return {k: npz[k] for k in npz.files}


def _load_json(path: Path, out: Path) -> StudyState:
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except UnicodeDecodeError:
        raise _Damaged("not UTF-8 text") from None
    except json.JSONDecodeError as err:
        raise _Damaged(f"not JSON ({err.msg} at line {err.lineno})") from None
    if not isinstance(doc, dict) or doc.get("format") != _FORMAT:
        raise _Damaged("not a spm_pin checkpoint")
    version = doc.get("version")
    if version != CHECKPOINT_VERSION:
        raise SpmError(
            f"{path}: a checkpoint of format version {version!r} (written by spm_pin {doc.get('spm_pin', '?')}); "
            f"this spm_pin reads version {CHECKPOINT_VERSION}: resume it with the spm_pin that wrote it, "
            "or rerun the study"
        )
    claimed = doc.pop("sha256", None)
    if claimed != hashlib.sha256(_canonical(doc)).hexdigest():
        raise _Damaged("its content does not match its SHA-256 (truncated or edited)")
    name = _get(doc, "arrays", str, "checkpoint")
    if not _ARRAYS_NAME.fullmatch(name):
        raise _Damaged(f"arrays file name {name!r} is not of the form checkpoint-<hash>.npz")
    arrays = _read_arrays(path.parent / name, _get(doc, "arrays_sha256", str, "checkpoint"))
    body = _get(doc, "state", dict, "checkpoint")
    config_raw = _get(body, "config", dict, "state")
    try:
        config = StudyConfig.from_config(config_raw, default_name=out.name)
    except SpmError as err:
        raise SpmError(f"{path}: the config of the checkpoint: {err}") from None
    state = new_state(config)
    state.config_raw = config_raw
    state.generation = _get(body, "generation", int, "state")
    state.wall_time = float(_get(body, "wall_time", (int, float), "state"))
    state.complete = _get(body, "complete", bool, "state")
    hv = _get(body, "hv", list, "state")
    ff = _get(body, "feasible_fraction", list, "state")
    if not all(isinstance(v, int | float) and not isinstance(v, bool) for v in [*hv, *ff]):
        raise _Damaged("state.hv or state.feasible_fraction holds a value that is not a number")
    if not len(hv) == len(ff) == state.generation >= 0:
        raise _Damaged(f"{len(hv)} hypervolumes and {len(ff)} feasible shares for {state.generation} generations")
    state.hv, state.feasible_fraction = [float(v) for v in hv], [float(v) for v in ff]
    state.history = _array(arrays, "history", "f", (None, state.history.shape[1])).copy()
    _restore_search(state.algorithm, _get(body, "search", dict, "state"), arrays)
    return state


def _legacy_message(path: Path) -> str:
    return (
        f"{path} is a pickle from spm_pin 0.1.0: loading it could run code; rerun the study, or pass "
        "--trust-pickle to `spm-pin study resume` to load it anyway"
    )


def _load_pickle(path: Path) -> StudyState:
    try:
        with path.open("rb") as fh:
            payload = pickle.load(fh)
    except (OSError, pickle.UnpicklingError, EOFError, AttributeError, ImportError, TypeError, ValueError) as err:
        raise SpmError(f"{path}: cannot read the checkpoint: {err}") from None
    if not isinstance(payload, dict) or payload.get("version") != _LEGACY_VERSION:
        raise SpmError(f"{path}: checkpoint of an unknown version")
    state = payload.get("state")
    if not isinstance(state, StudyState):
        raise SpmError(f"{path}: not a study checkpoint")
    return state


def has_checkpoint(out: Path) -> bool:
    """Whether ``out`` holds a checkpoint (of this format or of spm_pin 0.1.0)."""
    out = Path(out)
    return (out / CHECKPOINT_NAME).is_file() or (out / LEGACY_CHECKPOINT_NAME).is_file()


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
            if not trust_pickle:
                raise SpmError(_legacy_message(legacy))
            return _load_pickle(legacy)
        raise SpmError(f"{out}: no {CHECKPOINT_NAME}; not a study folder, or the study never started")
    try:
        return _load_json(path, out)
    except _Damaged as err:
        raise SpmError(f"{path}: damaged checkpoint: {err}; it cannot be resumed: rerun the study") from None
    except (OSError, ValueError, zipfile.BadZipFile, EOFError, KeyError, TypeError, IndexError) as err:
        reason = str(err).splitlines()[0] if str(err) else type(err).__name__
        raise SpmError(f"{path}: damaged checkpoint: {reason}; it cannot be resumed: rerun the study") from None
