"""Where a generation's designs are evaluated: in this process, in a local process pool, or on Dask."""

from __future__ import annotations

import math
import multiprocessing
import os
import signal
import sys
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from typing import Any, Protocol

import numpy as np

from ..config.study import ParallelSettings
from ..design import Design
from ..errors import SpmError
from ..evaluate.evaluator import Evaluator
from ..evaluate.result import Evaluation
from ..evaluate.settings import EvaluationSettings

__all__ = [
    "evaluator_for",
    "evaluate_many",
    "Backend",
    "SerialBackend",
    "ProcessBackend",
    "DaskBackend",
    "make_backend",
    "default_workers",
]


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
    evaluator_for(settings, template)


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


def default_workers() -> int:
    """All cores of this machine."""
    return os.cpu_count() or 1
