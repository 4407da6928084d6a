"""The search's state as data: what its set-up does not give (random generators, counters, termination,
populations, which family has ended) as JSON plus named arrays, and back onto a freshly set-up search.

:func:`capture_search` refuses state it does not know (:class:`CheckpointUnsupported`); :func:`restore_search`
checks the data against the search (:func:`checked_field`, :func:`checked_array`: :class:`CheckpointDamaged`).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from pymoo.core.individual import Individual
from pymoo.core.population import Population

from ..errors import SpmError
from .search import FamilySplitSearch

__all__ = [
    "CheckpointUnsupported",
    "CheckpointDamaged",
    "checked_field",
    "checked_array",
    "capture_search",
    "restore_search",
]

_BIT_GENERATORS = ("PCG64", "PCG64DXSM", "MT19937", "Philox", "SFC64")


class CheckpointUnsupported(SpmError):
    """The search holds state that the checkpoint format does not know (of a pymoo it was not made for)."""


class CheckpointDamaged(Exception):
    """A checkpoint file that is not what spm_pin writes (truncated, edited, of another format).

    Not an :class:`SpmError`: :func:`spm_pin.study.load_checkpoint` turns it into one that names the file.
    """


def _islands(algorithm: Any) -> list[Any]:
    return list(algorithm.islands) if isinstance(algorithm, FamilySplitSearch) else [algorithm]


# ------------------------------------------------------------------------------------------------ capturing
#: a pymoo Individual's attributes: arrays (or None), the evaluated keys, the data dict, the violation config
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
            raise CheckpointUnsupported(
                f"cannot checkpoint a pymoo individual of {type(ind).__name__} with {sorted(unknown)}"
            )
        if ind.config != default_config:
            raise CheckpointUnsupported("cannot checkpoint a pymoo individual with a non-default constraint config")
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
            raise CheckpointUnsupported(
                f"cannot checkpoint pymoo's {name}: not one float vector shape for the population"
            )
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
            raise CheckpointUnsupported(f"cannot checkpoint pymoo's individual data {k!r}: not numbers")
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
        raise CheckpointUnsupported("cannot checkpoint pymoo's optimum: it is not part of the population") from None


def _algorithm_data(a: Any, prefix: str, arrays: dict[str, np.ndarray]) -> dict[str, Any]:
    """The state of one pymoo NSGA-II that its set-up does not give: RNG, counters, termination,
    populations."""
    t = a.termination
    if type(t).__name__ != "MaximumGenerationTermination":
        raise CheckpointUnsupported(f"cannot checkpoint the termination {type(t).__name__}")
    if a.data or a.history or a.archive is not None:
        raise CheckpointUnsupported("cannot checkpoint an NSGA-II with data, history or an archive")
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


def capture_search(algorithm: Any, arrays: dict[str, np.ndarray]) -> dict[str, Any]:
    """The state of the search ``algorithm`` in JSON, its values as arrays added to ``arrays``."""
    islands = [_algorithm_data(a, f"island{k}", arrays) for k, a in enumerate(_islands(algorithm))]
    if isinstance(algorithm, FamilySplitSearch):
        return {
            "class": "FamilySplitSearch",
            "ended": sorted(int(k) for k in algorithm._ended),
            "sizes": [int(s) for s in algorithm._sizes],
            "started": [int(v) for v in algorithm.started],
            "restarts": [int(v) for v in algorithm.restarts],
            "pending": [[int(k), int(n)] for k, n in sorted(algorithm.pending.items())],
            "islands": islands,
        }
    return {"class": "NSGA2", "islands": islands}


# ------------------------------------------------------------------------------------------------ restoring
def checked_field(table: Any, key: str, kinds: type | tuple[type, ...], where: str) -> Any:
    """``table[key]``, of one of ``kinds`` (a bool only if ``bool`` is one); ``where`` names ``table``."""
    if not isinstance(table, dict) or key not in table:
        raise CheckpointDamaged(f"{where}.{key} is missing")
    value = table[key]
    if isinstance(value, bool) and bool not in (kinds if isinstance(kinds, tuple) else (kinds,)):
        raise CheckpointDamaged(f"{where}.{key} has the wrong type")
    if not isinstance(value, kinds):
        raise CheckpointDamaged(f"{where}.{key} has the wrong type")
    return value


def checked_array(arrays: dict[str, np.ndarray], key: Any, kind: str, shape: tuple[int | None, ...]) -> np.ndarray:
    """``arrays[key]``, of dtype kind ``kind`` and of ``shape`` (``None``: any length)."""
    if not isinstance(key, str) or key not in arrays:
        raise CheckpointDamaged(f"array {key!r} is missing")
    a = arrays[key]
    if (
        a.dtype.kind != kind
        or a.ndim != len(shape)
        or any(s is not None and s != n for s, n in zip(shape, a.shape, strict=True))
    ):
        want = "x".join("n" if s is None else str(s) for s in shape) or "scalar"
        raise CheckpointDamaged(f"array {key!r} has dtype {a.dtype} and shape {a.shape}, not the expected {want}")
    return a


def _population(data: Any, arrays: dict[str, np.ndarray], where: str) -> Population | None:
    if data is None:
        return None
    n = checked_field(data, "size", int, where)
    individuals = [Individual() for _ in range(n)]
    specs = checked_field(data, "arrays", dict, where)
    for name in _ARRAY_ATTRIBUTES:
        if name not in specs:
            raise CheckpointDamaged(f"{where}.arrays.{name} is missing")
        key = specs[name]
        if key is None:
            for ind in individuals:
                vars(ind)[name] = None
            continue
        a = checked_array(arrays, key, "f", (n, None))
        for ind, row in zip(individuals, a, strict=True):
            vars(ind)[name] = row.copy()
    evaluated = checked_field(data, "evaluated", list, where)
    if len(evaluated) != n:
        raise CheckpointDamaged(f"{where}.evaluated has {len(evaluated)} entries for {n} individuals")
    for ind, keys in zip(individuals, evaluated, strict=True):
        if keys is not None and not (isinstance(keys, list) and all(isinstance(k, str) for k in keys)):
            raise CheckpointDamaged(f"{where}.evaluated holds a value that is not a list of names")
        ind.evaluated = None if keys is None else set(keys)
    for k, spec in checked_field(data, "data", dict, where).items():
        kind = checked_field(spec, "kind", str, f"{where}.data")
        if kind not in ("bool", "int", "float"):
            raise CheckpointDamaged(f"{where}.data.{k}: unknown kind {kind!r}")
        values = checked_array(
            arrays,
            checked_field(spec, "array", str, f"{where}.data"),
            {"bool": "b", "int": "i", "float": "f"}[kind],
            (n,),
        )
        present = checked_array(arrays, spec["array"] + ".present", "b", (n,))
        cast = {"bool": bool, "int": int, "float": float}[kind]
        for ind, v, p in zip(individuals, values, present, strict=True):
            if p:
                ind.data[k] = cast(v)
    return Population.create(*individuals) if individuals else Population.empty()


def _random_state(state: Any, where: str) -> np.random.Generator:
    name = checked_field(state, "bit_generator", str, where)
    if name not in _BIT_GENERATORS:
        raise CheckpointDamaged(f"{where}: unknown bit generator {name!r}")
    bit_generator = getattr(np.random, name)()
    try:
        bit_generator.state = state
    except (TypeError, ValueError, KeyError, OverflowError) as err:
        raise CheckpointDamaged(f"{where}: {err}") from None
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
            raise CheckpointDamaged(f"{where}.{key} does not match the search of the checkpoint's config")
    t = checked_field(data, "termination", dict, where)
    if checked_field(t, "n_max_gen", int, f"{where}.termination") != a.termination.n_max_gen:
        raise CheckpointDamaged(f"{where}.termination does not match the generations of the checkpoint's config")
    a.random_state = _random_state(checked_field(data, "random_state", dict, where), f"{where}.random_state")
    n_iter = data.get("n_iter")
    if n_iter is not None and (not isinstance(n_iter, int) or isinstance(n_iter, bool)):
        raise CheckpointDamaged(f"{where}.n_iter has the wrong type")
    a.n_iter = n_iter
    a.is_initialized = checked_field(data, "is_initialized", bool, where)
    start = data.get("start_time")
    a.start_time = None if start is None else float(checked_field(data, "start_time", (int, float), where))
    a.termination.perc = float(checked_field(t, "perc", (int, float), f"{where}.termination"))
    a.termination.force_termination = checked_field(t, "force_termination", bool, f"{where}.termination")
    a.pop = _population(data.get("pop"), arrays, f"{where}.pop")
    a.off = _population(data.get("off"), arrays, f"{where}.off")
    opt = data.get("opt")
    if opt is None:
        a.opt = None
    else:
        if a.pop is None or not isinstance(opt, list) or not all(type(i) is int and 0 <= i < len(a.pop) for i in opt):
            raise CheckpointDamaged(f"{where}.opt is not a list of indices into the population")
        a.opt = a.pop[opt]
    for callback in (a.display, a.callback):
        if callback is not None:
            callback.is_initialized = a.is_initialized


def restore_search(algorithm: Any, data: Any, arrays: dict[str, np.ndarray]) -> None:
    """Set the state of the freshly set-up search ``algorithm`` from ``data`` and ``arrays`` (as
    :func:`capture_search` wrote them, checked against its set-up)."""
    where = "state.search"
    kind = checked_field(data, "class", str, where)
    expected = "FamilySplitSearch" if isinstance(algorithm, FamilySplitSearch) else "NSGA2"
    if kind != expected:
        raise CheckpointDamaged(f"{where}: a {kind} checkpoint, but its config sets up a {expected}")
    islands = checked_field(data, "islands", list, where)
    ours = _islands(algorithm)
    if len(islands) != len(ours):
        raise CheckpointDamaged(f"{where}: {len(islands)} populations, but its config sets up {len(ours)}")
    for k, (a, d) in enumerate(zip(ours, islands, strict=True)):
        _restore_algorithm(a, d, arrays, f"{where}.islands[{k}]")
    if isinstance(algorithm, FamilySplitSearch):
        ended = checked_field(data, "ended", list, where)
        sizes = checked_field(data, "sizes", list, where)
        if not all(type(k) is int and 0 <= k < len(ours) for k in ended) or not all(type(s) is int for s in sizes):
            raise CheckpointDamaged(f"{where}: ended or sizes are not integers")
        algorithm._ended = set(ended)
        algorithm._sizes = list(sizes)
        # written before the restarts existed: none had happened
        started = data.get("started", [1] * len(ours))
        restarts = data.get("restarts", [0] * len(ours))
        pending = data.get("pending", [])
        counts_ok = all(
            isinstance(v, list) and len(v) == len(ours) and all(type(x) is int and x >= low for x in v)
            for v, low in ((started, 1), (restarts, 0))
        )
        pending_ok = isinstance(pending, list) and all(
            isinstance(p, list)
            and len(p) == 2
            and all(type(x) is int for x in p)
            and 0 <= p[0] < len(ours)
            and p[1] >= 2
            and not ours[p[0]].is_initialized  # a restart pending: its new population not yet drawn
            for p in pending
        )
        if not (counts_ok and pending_ok):
            raise CheckpointDamaged(f"{where}: started, restarts or pending are not what the search writes")
        algorithm.started = list(started)
        algorithm.restarts = list(restarts)
        algorithm.pending = {k: n for k, n in pending}
