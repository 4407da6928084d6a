"""Local solves of the epsilon-constraint problem along a study's front, after its generations.

Each solve is the problem

    minimize m_spm(x)  subject to  g1..g7(x) <= 0,  MGCI(x) <= eps  (or no bound on the MGCI),

over the design variables within their bounds, solved by COBYLA (derivative-free, linear models of the
objective and of each constraint in a trust region: it walks along the constraints that bind, which on this
front are several at once: g1, g5 and, at the light end, g4 and beta at 90 deg). The variables are scaled to
[0, 1] by their bounds; the constraints are the optimizer's view of g
(:meth:`Evaluation.active_constraint_vector`) and (MGCI - eps) x :data:`MGCI_SCALE`.

Two rounds: first the *anchors*, mass alone from the :data:`ANCHOR_STARTS` lightest archived designs of each
family (alpha1 <= 90 and > 90 deg: several, because from a start beside the unassemblable region a solve can
stall where it began); then ``levels`` solves with eps evenly spaced between the MGCI of the front's two ends
(after the anchors), each from the lightest archived design whose MGCI is within eps. The light end is where
runs of the generations differ most (docs/history.md, 'The local solves (2026-12-20)').

A round runs each solve as one task of the study's backend (:func:`solve_sequence` on a worker, COBYLA and
its evaluations together), and :func:`interleave` puts the designs in lock-step order: the k-th point of
every solve, in solve order, for k = 0, 1, ... For a backend that only evaluates batches,
:func:`run_solves` runs the solves together in that lock-step, each in a thread of its own that only waits,
their points of a step gathered into one batch; both give the same designs in the same order (COBYLA's own
work, about 2 ms a step in pure Python, then runs in the study's process while the workers wait, which made
the round nearly twice as slow: ``benchmarks/bench_solves.py``). Every point a solve asks for is an ordinary
evaluation: it enters the history, and the archive keeps it only if it is feasible and non-dominated. COBYLA
is deterministic, so a round's evaluations are the same on every backend and on a resumed run.
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize

from ..config.study import Bounds
from ..evaluate.result import Evaluation
from .archive import archive_objectives

__all__ = [
    "RHOBEG",
    "MGCI_SCALE",
    "ANCHOR_STARTS",
    "Solve",
    "anchor_solves",
    "level_solves",
    "run_solves",
    "solve_sequence",
    "interleave",
]

#: the anchors of each family start from its this many lightest archived designs
ANCHOR_STARTS = 3
#: COBYLA's first trust-region radius, as a fraction of each variable's bound range (1.8 deg of alpha)
RHOBEG = 0.02
#: its last: the solve ends when its trust region is this small (or at its evaluation budget)
RHOEND = 1e-7
#: the MGCI's bound is given to COBYLA as (MGCI - eps) times this, of the order of the compressed g
MGCI_SCALE = 10.0
#: a NaN or +inf constraint value is given to COBYLA as this (a violation far beyond any other); -inf as -this
_NOT_FINITE = 1e3


@dataclass(frozen=True)
class Solve:
    """One solve: its start (n_var,) in the study's units (deg, m) and its bound on the MGCI (None: none)."""

    start: np.ndarray
    mgci_max: float | None


def _front(history: np.ndarray, archive: np.ndarray, n_var: int) -> tuple[np.ndarray, np.ndarray]:
    """The archived designs (n, n_var) and objectives (n, 2), ordered by mass."""
    X = history[np.asarray(archive, dtype=np.int64)][:, 2 : 2 + n_var]
    F = archive_objectives(history, archive)
    order = np.lexsort((F[:, 1], F[:, 0]))
    return X[order], F[order]


def anchor_solves(history: np.ndarray, archive: np.ndarray, n_var: int) -> list[Solve]:
    """Mass alone, from the :data:`ANCHOR_STARTS` lightest archived designs of each family (alpha1 <= 90 deg,
    then > 90 deg), lightest first."""
    X, _ = _front(history, archive, n_var)
    out = []
    for family in (X[:, 0] <= 90.0, X[:, 0] > 90.0):
        out += [Solve(X[k].copy(), None) for k in np.flatnonzero(family)[:ANCHOR_STARTS]]
    return out


def level_solves(history: np.ndarray, archive: np.ndarray, n_var: int, levels: int) -> list[Solve]:
    """``levels`` solves with eps evenly spaced strictly between the front's smallest and largest MGCI, each
    from the lightest archived design whose MGCI is at most eps (none for a front of fewer than 2 designs)."""
    X, F = _front(history, archive, n_var)
    if len(X) < 2 or levels <= 0:
        return []
    eps = np.linspace(F[:, 1].min(), F[:, 1].max(), levels + 2)[1:-1]
    out = []
    for e in eps:
        k = int(np.flatnonzero(F[:, 1] <= e)[0])  # ordered by mass: the first is the lightest
        out.append(Solve(X[k].copy(), float(e)))
    return out


def _answer(e: Evaluation, mgci_max: float | None) -> tuple[float, np.ndarray]:
    """What COBYLA sees of an evaluation: (mass, g), g <= 0 feasible (the active constraints and the MGCI's
    bound), non-finite values replaced by +-:data:`_NOT_FINITE`."""
    g = np.asarray(e.active_constraint_vector(), dtype=float)
    if mgci_max is not None:
        g = np.append(g, MGCI_SCALE * (e.mgci - mgci_max))
    return float(e.mass), np.nan_to_num(g, nan=_NOT_FINITE, posinf=_NOT_FINITE, neginf=-_NOT_FINITE)


def _cobyla(
    s: Solve, lo: np.ndarray, hi: np.ndarray, ask: Callable[[np.ndarray], tuple[float, np.ndarray]], budget: int
) -> None:
    """COBYLA on solve ``s`` in the scaled variables, ``ask`` giving (mass, g) at a design (deg, m); each new
    point is asked once (COBYLA may ask for the same point again)."""
    cache: dict[bytes, tuple[float, np.ndarray]] = {}

    def at(u: np.ndarray) -> tuple[float, np.ndarray]:
        key = np.asarray(u, dtype=float).tobytes()
        if key not in cache:
            cache[key] = ask(lo + (hi - lo) * np.clip(u, 0.0, 1.0))
        return cache[key]

    u0 = np.clip((np.asarray(s.start, dtype=float) - lo) / (hi - lo), 0.0, 1.0)
    minimize(
        lambda u: at(u)[0],
        u0,
        method="COBYLA",
        constraints=[{"type": "ineq", "fun": lambda u: -at(u)[1]}],
        bounds=[(0.0, 1.0)] * len(lo),
        options={"rhobeg": RHOBEG, "tol": RHOEND, "maxiter": max(budget, len(lo) + 2)},
    )


def solve_sequence(
    s: Solve, bounds: Bounds, evaluate: Callable[[np.ndarray], Evaluation], max_evaluations: int
) -> tuple[list[np.ndarray], list[Evaluation]]:
    """One solve run alone, in this process, ``evaluate`` giving the evaluation of one design (deg, m): the
    designs it asked for, in order, and their evaluations. A worker runs a solve this way as one task
    (COBYLA's own work then runs beside the other solves'); :func:`interleave` puts a round's sequences in the
    order :func:`run_solves` evaluates them, which gives the same points (COBYLA is deterministic)."""
    lo, hi = np.asarray(bounds.lower, dtype=float), np.asarray(bounds.upper, dtype=float)
    xs: list[np.ndarray] = []
    evals: list[Evaluation] = []

    def ask(x: np.ndarray) -> tuple[float, np.ndarray]:
        e = evaluate(x)
        xs.append(x)
        evals.append(e)
        return _answer(e, s.mgci_max)

    _cobyla(s, lo, hi, ask, max_evaluations)
    return xs, evals


def interleave(
    sequences: list[tuple[list[np.ndarray], list[Evaluation]]], n_var: int
) -> tuple[np.ndarray, list[Evaluation]]:
    """A round's solve sequences in lock-step order: the k-th point of every solve that has one, in solve
    order, for k = 0, 1, ... (the batches of :func:`run_solves`)."""
    xs: list[np.ndarray] = []
    evals: list[Evaluation] = []
    for k in range(max((len(x) for x, _ in sequences), default=0)):
        for x, e in sequences:
            if k < len(x):
                xs.append(x[k])
                evals.append(e[k])
    return (np.array(xs) if xs else np.zeros((0, n_var))), evals


class _Abort(BaseException):
    """Raised in a solve's thread to end it when the round is abandoned (an error or Ctrl-C in the study)."""


class _LockStep:
    """The solves of a round, each in a thread; :meth:`next_batch` waits until every live solve has asked for
    a point (or ended) and returns the requests in solve order."""

    def __init__(self, n: int) -> None:
        self.cond = threading.Condition()
        self.requests: dict[int, np.ndarray] = {}
        self.results: dict[int, tuple[float, np.ndarray]] = {}
        self.live = set(range(n))
        self.abort = False
        self.error: BaseException | None = None

    def ask(self, i: int, x: np.ndarray) -> tuple[float, np.ndarray]:
        """Called in solve i's thread: post x, wait for its (mass, constraints)."""
        with self.cond:
            self.requests[i] = x
            self.cond.notify_all()
            while i not in self.results and not self.abort:
                self.cond.wait()
            if self.abort:
                raise _Abort
            return self.results.pop(i)

    def ended(self, i: int, error: BaseException | None = None) -> None:
        with self.cond:
            self.live.discard(i)
            if error is not None and self.error is None:
                self.error = error
            self.cond.notify_all()

    def next_batch(self) -> list[tuple[int, np.ndarray]]:
        with self.cond:
            while self.live and not all(i in self.requests for i in self.live):
                self.cond.wait()
            if self.error is not None:
                raise self.error
            batch = sorted(self.requests.items())
            self.requests.clear()
            return batch

    def answer(self, results: dict[int, tuple[float, np.ndarray]]) -> None:
        with self.cond:
            self.results.update(results)
            self.cond.notify_all()

    def stop(self) -> None:
        with self.cond:
            self.abort = True
            self.cond.notify_all()


def run_solves(
    solves: list[Solve],
    bounds: Bounds,
    evaluate: Callable[[np.ndarray], list[Evaluation]],
    max_evaluations: int,
) -> tuple[np.ndarray, list[Evaluation]]:
    """Run ``solves`` together (module docstring), each for at most ``max_evaluations`` evaluations (at least
    n_var + 2, COBYLA's smallest budget).

    ``evaluate`` evaluates a batch of variable vectors (the study's backend). Returns every design evaluated
    (n, n_var), in the order evaluated (batch by batch, solve order within a batch), and its evaluations.
    """
    lo, hi = np.asarray(bounds.lower, dtype=float), np.asarray(bounds.upper, dtype=float)
    steps = _LockStep(len(solves))
    xs_all: list[np.ndarray] = []
    ev_all: list[Evaluation] = []

    def thread(i: int, s: Solve) -> None:
        error: BaseException | None = None
        try:
            _cobyla(s, lo, hi, lambda x: steps.ask(i, x), max_evaluations)
        except _Abort:
            pass
        except BaseException as err:  # noqa: BLE001 - handed to the study's thread, which raises it
            error = err
        finally:
            steps.ended(i, error)

    threads = [threading.Thread(target=thread, args=(i, s), daemon=True) for i, s in enumerate(solves)]
    try:
        for t in threads:
            t.start()
        while True:
            batch = steps.next_batch()
            if not batch:
                break
            X = np.array([x for _, x in batch])
            evals = evaluate(X)
            xs_all.extend(X)
            ev_all.extend(evals)
            steps.answer({i: _answer(e, solves[i].mgci_max) for (i, _), e in zip(batch, evals, strict=True)})
    finally:
        steps.stop()  # first: whatever interrupts what follows, no solve waits for an answer any more
        interrupted = False
        for t in threads:
            while t.is_alive():
                try:
                    t.join()
                except KeyboardInterrupt:  # a second Ctrl-C: the solves are ending; wait for them, then stop
                    interrupted = True
        if interrupted:
            raise KeyboardInterrupt
    nv = len(lo)
    return (np.array(xs_all) if xs_all else np.zeros((0, nv))), ev_all
