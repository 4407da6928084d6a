"""Where a generation's designs are evaluated: in this process, in a local process pool, or on Dask.

Local workers die with the study, however it ends (SIGKILL included): each holds the read end of a pipe whose
only write end is the study's, and exits as soon as that pipe reaches end-of-file, which the kernel makes
happen when the study process is gone. (Python's forkserver, which starts the workers, exits once the study
and every worker have.) On Dask, each task carries its inputs (about 1 kB): a worker that dies costs only the
tasks it held, which the scheduler runs again elsewhere, and the evaluations are deterministic.
"""

from __future__ import annotations

import math
import multiprocessing
import os
import signal
import sys
import threading
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from multiprocessing.connection import Connection
from typing import Any, Protocol

import numpy as np

from ..config.study import Bounds, ParallelSettings
from ..design import Design
from ..errors import SpmError
from ..evaluate.evaluator import Evaluator
from ..evaluate.result import Evaluation
from ..evaluate.settings import EvaluationSettings
from .solves import Solve, solve_sequence

__all__ = [
    "BackendError",
    "evaluator_for",
    "evaluate_many",
    "Backend",
    "SerialBackend",
    "ProcessBackend",
    "DaskBackend",
    "make_backend",
    "default_workers",
]


class BackendError(SpmError):
    """The evaluations of a generation could not be completed (a lost Dask cluster, workers killed again and
    again); the last checkpoint stays valid."""


_CACHE: dict[Any, Evaluator] = {}


def evaluator_for(settings: EvaluationSettings, template: Design) -> Evaluator:
    """The process's cached evaluator for these settings (settings and designs are hashable)."""
    key = (settings, template)
    ev = _CACHE.get(key)
    if ev is None:
        _CACHE.clear()
        ev = _CACHE[key] = Evaluator(settings, template)
    return ev


def evaluate_many(settings: EvaluationSettings, template: Design, xs: Sequence[Sequence[float]]) -> list[Evaluation]:
    """Evaluate variable vectors (deg, m) in this process, in order."""
    ev = evaluator_for(settings, template)
    return [ev.evaluate_variables(x) for x in xs]


def _evaluate_one(settings: EvaluationSettings, template: Design, x: Sequence[float]) -> Evaluation:
    return evaluator_for(settings, template).evaluate_variables(x)


#: a solve's designs in the order asked and their evaluations (:func:`spm_pin.study.solves.solve_sequence`)
SolveSequence = tuple[list[np.ndarray], list[Evaluation]]


def solve_here(
    settings: EvaluationSettings, template: Design, solve: Solve, bounds: Bounds, max_evaluations: int
) -> SolveSequence:
    """One local solve run in this process, COBYLA and its evaluations (a worker's task)."""
    ev = evaluator_for(settings, template)
    return solve_sequence(solve, bounds, lambda x: ev.evaluate_variables(tuple(map(float, x))), max_evaluations)


class Backend(Protocol):
    """Evaluates a batch of variable vectors, returning the evaluations in the same order. The backends here
    also run a round of local solves, one task each (``map_solves``); a backend without it gets the solves'
    points in lock-step batches through ``map`` (:func:`spm_pin.study.solves.run_solves`), with the same
    result."""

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

    def map_solves(self, solves: list[Solve], bounds: Bounds, max_evaluations: int) -> list[SolveSequence]:
        """Run the solves one after the other, in this process."""
        return [solve_here(self.settings, self.template, s, bounds, max_evaluations) for s in solves]

    def close(self) -> None:
        """Nothing to release."""


_WORKER_ARGS: tuple[EvaluationSettings, Design] | None = None


def _exit_at_end_of_file(lifeline: Connection) -> None:
    """(a worker's daemon thread) Block on the lifeline; once the study's end is closed, exit at once."""
    try:
        while True:
            lifeline.recv_bytes()  # the study never sends: this returns only at end-of-file
    except (EOFError, OSError):
        pass
    os._exit(1)


def _init_worker(settings: EvaluationSettings, template: Design, lifeline: Connection | None = None) -> None:
    global _WORKER_ARGS
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is handled by the parent only
    if lifeline is not None:
        threading.Thread(target=_exit_at_end_of_file, args=(lifeline,), name="spm-pin-lifeline", daemon=True).start()
    _WORKER_ARGS = (settings, template)
    evaluator_for(settings, template)


def _worker_chunk(xs: list[tuple[float, ...]]) -> list[Evaluation]:
    assert _WORKER_ARGS is not None
    return evaluate_many(_WORKER_ARGS[0], _WORKER_ARGS[1], xs)


def _worker_solve(task: tuple[Solve, Bounds, int]) -> SolveSequence:
    assert _WORKER_ARGS is not None
    return solve_here(_WORKER_ARGS[0], _WORKER_ARGS[1], *task)


class ProcessBackend:
    """A pool of ``n`` local processes; batches are split into contiguous chunks, results kept in order.

    The workers exit when this process ends, whatever ends it (see the module's docstring): ``lifeline`` is
    the write end of their pipe, held open until :meth:`close` has shut the pool down.
    """

    def __init__(self, settings: EvaluationSettings, template: Design, n: int) -> None:
        ctx = multiprocessing.get_context("forkserver" if sys.platform != "win32" else "spawn")
        if ctx.get_start_method() == "forkserver":
            ctx.set_forkserver_preload(["spm_pin.study"])
        self.n = n
        self.description = f"{n} local processes"
        # (not inherited by programs this process starts: the pipe's descriptors are close-on-exec, and the
        # workers get only the read end)
        reader, self.lifeline = ctx.Pipe(duplex=False)
        self._pool = ProcessPoolExecutor(
            max_workers=n, mp_context=ctx, initializer=_init_worker, initargs=(settings, template, reader)
        )
        self._reader = reader  # passed to each worker as it starts (the pool starts them on demand)

    def map(self, xs: np.ndarray) -> list[Evaluation]:
        """Evaluate the rows of ``xs`` on the pool, in order."""
        rows = [tuple(map(float, x)) for x in xs]
        size = max(1, math.ceil(len(rows) / (2 * self.n)))
        chunks = [rows[i : i + size] for i in range(0, len(rows), size)]
        out: list[Evaluation] = []
        for part in self._pool.map(_worker_chunk, chunks):
            out.extend(part)
        return out

    def map_solves(self, solves: list[Solve], bounds: Bounds, max_evaluations: int) -> list[SolveSequence]:
        """Run each solve, COBYLA included, as one task on the pool (a worker takes the next solve when it
        has finished one); the sequences in solve order."""
        return list(self._pool.map(_worker_solve, [(s, bounds, max_evaluations) for s in solves], chunksize=1))

    def close(self) -> None:
        """Shut the pool down (pending work is cancelled), then close the lifeline."""
        try:
            self._pool.shutdown(wait=True, cancel_futures=True)
        finally:
            self.lifeline.close()
            self._reader.close()

    def worker_pids(self) -> list[int]:
        """The process ids of the workers started so far."""
        return sorted(int(pid) for pid in getattr(self._pool, "_processes", {}) or {})


class DaskBackend:
    """Evaluations on a Dask distributed cluster at ``address`` (one task per individual)."""

    def __init__(self, settings: EvaluationSettings, template: Design, address: str) -> None:
        from dask.distributed import Client

        try:
            self._client = Client(address, timeout=20)
        except (OSError, TimeoutError) as err:
            raise SpmError(f"cannot connect to the Dask scheduler at {address}: {err}") from None
        # not scattered: data held by workers dies with them, a task's own inputs are rescheduled with it
        self._args = (settings, template)
        self.address = address
        self.description = f"Dask scheduler {address}"

    def map(self, xs: np.ndarray) -> list[Evaluation]:
        """Evaluate the rows of ``xs`` on the cluster; results gathered in order.

        The tasks of a worker that dies are run again by the scheduler on the others (up to its
        ``allowed-failures`` for one task); raises :class:`BackendError` if the evaluations cannot complete.
        """
        return self._gather(_dask_task, [tuple(map(float, x)) for x in xs])

    def map_solves(self, solves: list[Solve], bounds: Bounds, max_evaluations: int) -> list[SolveSequence]:
        """Run each solve, COBYLA included, as one task on the cluster; the sequences in solve order."""
        return self._gather(_dask_solve, [(s, bounds, max_evaluations) for s in solves])

    def _gather(self, fn: Any, items: list[Any]) -> list[Any]:
        """``fn(item, inputs=(settings, template))`` for every item on the cluster, the results in order."""
        from concurrent.futures import CancelledError

        from distributed.scheduler import KilledWorker

        try:
            futures = self._client.map(fn, items, inputs=self._args, pure=False)
            return list(self._client.gather(futures))
        except (KilledWorker, CancelledError, OSError, TimeoutError) as err:  # OSError: a closed connection
            text = str(err).splitlines()[0] if str(err) else ""
            raise BackendError(
                f"the evaluations on the Dask scheduler at {self.address} failed ({type(err).__name__}: {text})"
            ) from None

    def close(self) -> None:
        """Disconnect from the scheduler (the cluster keeps running)."""
        self._client.close()


def _dask_task(x: tuple[float, ...], inputs: tuple[EvaluationSettings, Design]) -> Evaluation:
    return _evaluate_one(inputs[0], inputs[1], x)


def _dask_solve(task: tuple[Solve, Bounds, int], inputs: tuple[EvaluationSettings, Design]) -> SolveSequence:
    return solve_here(inputs[0], inputs[1], *task)


def make_backend(settings: EvaluationSettings, template: Design, parallel: ParallelSettings) -> Backend:
    """Dask if a scheduler is given, else ``parallel.n_workers`` local processes (in-process for 1)."""
    if parallel.scheduler:
        return DaskBackend(settings, template, parallel.scheduler)
    n = parallel.n_workers
    if n <= 1:
        return SerialBackend(settings, template)
    return ProcessBackend(settings, template, n)


def default_workers() -> int:
    """All cores of this machine."""
    return os.cpu_count() or 1
