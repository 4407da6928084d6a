"""A design study: NSGA-II over Eq. 31 with checkpoints, resume and parallel or distributed evaluation.

The search (:func:`spm_pin.problem.make_search`: one pymoo NSGA-II per family of designs, or one in all
with ``split_families = false``) uses pymoo's ask/tell interface. After every generation the whole state
(the pickled search, whose NSGA-IIs hold their ``numpy.random.Generator``, the history of evaluated
individuals and the hypervolume trace) is written atomically to ``checkpoint.pkl``; a checkpoint is also written right after
set-up (generation 0). A run interrupted at any point (Ctrl-C, or the hidden ``--stop-after K``) resumes
from its last checkpoint and ends with exactly the result of an uninterrupted run with the same seed:
the evaluation is deterministic and the evaluated values are put back in population order, whatever the
backend (in-process, local processes, Dask).

Backends (:func:`make_backend`): ``SerialBackend`` (in-process), ``ProcessBackend`` (a pool of local
processes started with the ``forkserver`` method; each keeps one :class:`spm_pin.evaluate.Evaluator` and
whatever the dynamics module caches), ``DaskBackend`` (``dask.distributed.Client(address).map`` /
``gather``; the workers need spm_pin installed).
"""

from __future__ import annotations

import logging
import math
import multiprocessing
import os
import pickle
import signal
import sys
import time
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

import numpy as np
from pymoo.core.evaluator import Evaluator as PymooEvaluator
from pymoo.indicators.hv import HV
from pymoo.problems.static import StaticProblem

from .atomic import atomic_write
from .design import Design
from .errors import SpmError
from .evaluate import CONSTRAINT_NAMES, VARIABLE_NAMES, Evaluation, EvaluationSettings, Evaluator
from .problem import ParallelSettings, SpmProblem, StudyConfig, make_search

__all__ = [
    "CHECKPOINT_NAME",
    "HISTORY_COLUMNS",
    "StudyInterrupted",
    "StudyState",
    "Backend",
    "SerialBackend",
    "ProcessBackend",
    "DaskBackend",
    "make_backend",
    "new_state",
    "load_checkpoint",
    "write_checkpoint",
    "run_generations",
    "hypervolume",
]

log = logging.getLogger(__name__)

CHECKPOINT_NAME = "checkpoint.pkl"
_CHECKPOINT_VERSION = 1
#: columns of the history array (and of history.csv)
HISTORY_COLUMNS: tuple[str, ...] = (
    ("generation", "index") + VARIABLE_NAMES + ("mass", "mgci") + CONSTRAINT_NAMES + ("feasible",)
)


class StudyInterrupted(SpmError):
    """A study stopped before its last generation (Ctrl-C or ``--stop-after``); its checkpoint is written.

    Attributes:
        generation: the last completed generation; out: the results folder.
    """

    def __init__(self, generation: int, out: Path) -> None:
        self.generation = generation
        self.out = out
        super().__init__(f"stopped after generation {generation}; resume with: spm-pin study resume {out}")


# --------------------------------------------------------------------------------------------- backends
_CACHE: dict[Any, Evaluator] = {}


def _evaluator_for(settings: EvaluationSettings, template: Design) -> Evaluator:
    """The process's cached evaluator for these settings (settings and designs are hashable)."""
    key = (settings, template)
    ev = _CACHE.get(key)
    if ev is None:
        _CACHE.clear()
        ev = _CACHE[key] = Evaluator(settings, template)
    return ev


def evaluate_many(settings: EvaluationSettings, template: Design, xs: Sequence[Sequence[float]]) -> list[Evaluation]:
    """Evaluate variable vectors (deg, m) in this process, in order."""
    ev = _evaluator_for(settings, template)
    return [ev.evaluate_variables(x) for x in xs]


def _evaluate_one(settings: EvaluationSettings, template: Design, x: Sequence[float]) -> Evaluation:
    return _evaluator_for(settings, template).evaluate_variables(x)


class Backend(Protocol):
    """Evaluates a batch of variable vectors, returning the evaluations in the same order."""

    description: str

    def map(self, xs: np.ndarray) -> list[Evaluation]: ...

    def close(self) -> None: ...


class SerialBackend:
    """In-process evaluation."""

    def __init__(self, settings: EvaluationSettings, template: Design) -> None:
        self.settings, self.template = settings, template
        self.description = "in-process"

    def map(self, xs: np.ndarray) -> list[Evaluation]:
        """Evaluate the rows of ``xs`` in order."""
        return evaluate_many(self.settings, self.template, [tuple(map(float, x)) for x in xs])

    def close(self) -> None:
        """Nothing to release."""


_WORKER_ARGS: tuple[EvaluationSettings, Design] | None = None


def _init_worker(settings: EvaluationSettings, template: Design) -> None:
    global _WORKER_ARGS
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is handled by the parent only
    _WORKER_ARGS = (settings, template)
    _evaluator_for(settings, template)


def _worker_chunk(xs: list[tuple[float, ...]]) -> list[Evaluation]:
    assert _WORKER_ARGS is not None
    return evaluate_many(_WORKER_ARGS[0], _WORKER_ARGS[1], xs)


class ProcessBackend:
    """A pool of ``n`` local processes; batches are split into contiguous chunks, results kept in order."""

    def __init__(self, settings: EvaluationSettings, template: Design, n: int) -> None:
        ctx = multiprocessing.get_context("forkserver" if sys.platform != "win32" else "spawn")
        if ctx.get_start_method() == "forkserver":
            ctx.set_forkserver_preload(["spm_pin.study"])
        self.n = n
        self.description = f"{n} local processes"
        self._pool = ProcessPoolExecutor(
            max_workers=n, mp_context=ctx, initializer=_init_worker, initargs=(settings, template)
        )

    def map(self, xs: np.ndarray) -> list[Evaluation]:
        """Evaluate the rows of ``xs`` on the pool, in order."""
        rows = [tuple(map(float, x)) for x in xs]
        size = max(1, math.ceil(len(rows) / (2 * self.n)))
        chunks = [rows[i : i + size] for i in range(0, len(rows), size)]
        out: list[Evaluation] = []
        for part in self._pool.map(_worker_chunk, chunks):
            out.extend(part)
        return out

    def close(self) -> None:
        """Shut the pool down (pending work is cancelled)."""
        self._pool.shutdown(wait=True, cancel_futures=True)


class DaskBackend:
    """Evaluations on a Dask distributed cluster at ``address`` (one task per individual)."""

    def __init__(self, settings: EvaluationSettings, template: Design, address: str) -> None:
        from dask.distributed import Client

        try:
            self._client = Client(address, timeout=20)
        except (OSError, TimeoutError) as err:
            raise SpmError(f"cannot connect to the Dask scheduler at {address}: {err}") from None
        self._args = self._client.scatter((settings, template), broadcast=True)
        self.description = f"Dask scheduler {address}"

    def map(self, xs: np.ndarray) -> list[Evaluation]:
        """Evaluate the rows of ``xs`` on the cluster; results gathered in order."""
        rows = [tuple(map(float, x)) for x in xs]
        futures = self._client.map(_dask_task, [self._args] * len(rows), rows, pure=False)
        return list(self._client.gather(futures))

    def close(self) -> None:
        """Disconnect from the scheduler (the cluster keeps running)."""
        self._client.close()


def _dask_task(args: tuple[EvaluationSettings, Design], x: tuple[float, ...]) -> Evaluation:
    return _evaluate_one(args[0], args[1], x)


def make_backend(settings: EvaluationSettings, template: Design, parallel: ParallelSettings) -> Backend:
    """Dask if a scheduler is given, else ``parallel.n_workers`` local processes (in-process for 1)."""
    if parallel.scheduler:
        return DaskBackend(settings, template, parallel.scheduler)
    n = parallel.n_workers
    if n <= 1:
        return SerialBackend(settings, template)
    return ProcessBackend(settings, template, n)


# --------------------------------------------------------------------------------------------- state
@dataclass
class StudyState:
    """Everything needed to continue a study (pickled into the checkpoint).

    Attributes:
        config_raw: the config tables as run; algorithm: the search (:class:`spm_pin.problem.FamilySplitSearch`,
        or one pymoo NSGA-II, with their RNGs);
        generation: completed generations; history: (n_evals, len(HISTORY_COLUMNS)) array (NaN for an
        uncomputed constraint); hv: hypervolume after each generation; wall_time: seconds spent so far;
        complete: True once the last generation is done (or the search has ended early: pymoo ends an NSGA-II
        whose mating yields no new distinct design).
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
    return StudyState(config_raw=dict(config.raw), algorithm=algorithm)


def write_checkpoint(out: Path, state: StudyState) -> None:
    """Pickle ``state`` to ``out/checkpoint.pkl`` atomically."""
    payload = {"version": _CHECKPOINT_VERSION, "state": state}

    def write(tmp: Path) -> None:
        with tmp.open("wb") as fh:
            pickle.dump(payload, fh, protocol=pickle.HIGHEST_PROTOCOL)

    atomic_write(out / CHECKPOINT_NAME, write)


def load_checkpoint(out: Path) -> StudyState:
    """The state saved in ``out/checkpoint.pkl`` (raises :class:`SpmError` if there is none)."""
    path = Path(out) / CHECKPOINT_NAME
    if not path.is_file():
        raise SpmError(f"{out}: no {CHECKPOINT_NAME}; not a study folder, or the study never started")
    try:
        with path.open("rb") as fh:
            payload = pickle.load(fh)
    except (OSError, pickle.UnpicklingError, EOFError, AttributeError) as err:
        raise SpmError(f"{path}: cannot read the checkpoint: {err}") from None
    if not isinstance(payload, dict) or payload.get("version") != _CHECKPOINT_VERSION:
        raise SpmError(f"{path}: checkpoint of an unknown version")
    return payload["state"]


def hypervolume(F: np.ndarray, reference: Sequence[float]) -> float:
    """Hypervolume of the objective vectors ``F`` (n, 2) w.r.t. ``reference`` (points beyond it ignored)."""
    F = np.asarray(F, dtype=float).reshape(-1, 2)
    ref = np.asarray(reference, dtype=float)
    F = F[np.all(F < ref, axis=1)]
    if F.shape[0] == 0:
        return 0.0
    return float(HV(ref_point=ref)(F))


def _front_objectives(algorithm: Any) -> np.ndarray:
    """Objectives of the feasible non-dominated individuals of the current population."""
    opt = algorithm.opt
    if opt is None or len(opt) == 0:
        return np.zeros((0, 2))
    feas = opt.get("feas").astype(bool).ravel()
    return np.asarray(opt.get("F"), dtype=float)[feas]


def _history_rows(generation: int, X: np.ndarray, evals: list[Evaluation]) -> np.ndarray:
    """History rows: the variables exactly as the optimizer proposed them (deg, m), then the results."""
    rows = np.empty((len(evals), len(HISTORY_COLUMNS)))
    for i, (x, e) in enumerate(zip(X, evals, strict=True)):
        g = [np.nan if v is None else v for v in e.constraints]
        rows[i] = [generation, i, *x, e.mass, e.mgci, *g, float(e.feasible)]
    return rows


ProgressFn = Callable[[StudyState, float], None]


def run_generations(
    state: StudyState,
    config: StudyConfig,
    backend: Backend,
    out: Path,
    progress: ProgressFn | None = None,
    stop_after: int | None = None,
) -> StudyState:
    """Advance ``state`` to the last generation, writing the checkpoint after every generation.

    Raises :class:`StudyInterrupted` on Ctrl-C (the last completed generation's checkpoint stays valid) or
    once ``stop_after`` generations are complete.
    """
    algorithm = state.algorithm
    pymoo_eval = PymooEvaluator()
    t_start = time.perf_counter() - state.wall_time
    try:
        while algorithm.has_next():
            if stop_after is not None and state.generation >= stop_after:
                raise StudyInterrupted(state.generation, out)
            pop = algorithm.ask()
            if pop is None:  # pymoo ends a search whose mating yields no new distinct design: nothing more to do
                state.complete = True
                state.wall_time = time.perf_counter() - t_start
                write_checkpoint(out, state)
                if progress is not None:
                    progress(state, state.wall_time)
                break
            X = np.asarray(pop.get("X"), dtype=float)
            evals = backend.map(X)
            F = np.array([[e.mass, e.mgci] for e in evals], dtype=float)
            G = np.array([e.active_constraint_vector() for e in evals], dtype=float).reshape(len(evals), -1)
            pymoo_eval.eval(StaticProblem(algorithm.problem, F=F, G=G), pop)
            algorithm.tell(infills=pop)
            state.generation += 1
            state.history = np.concatenate([state.history, _history_rows(state.generation, X, evals)])
            state.hv.append(hypervolume(_front_objectives(algorithm), config.hv_reference))
            state.feasible_fraction.append(float(np.mean([e.feasible for e in evals])) if evals else 0.0)
            state.wall_time = time.perf_counter() - t_start
            state.complete = not algorithm.has_next()
            write_checkpoint(out, state)
            if progress is not None:
                progress(state, state.wall_time)
    except KeyboardInterrupt:
        raise StudyInterrupted(state.generation, out) from None
    return state


def default_workers() -> int:
    """All cores of this machine."""
    return os.cpu_count() or 1
