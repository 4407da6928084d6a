"""The generation loop: ask the search, evaluate, tell, record the history, checkpoint."""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from pymoo.core.evaluator import Evaluator as PymooEvaluator
from pymoo.problems.static import StaticProblem

from ..config.study import Bounds, StudyConfig
from ..errors import SpmError
from ..evaluate.result import Evaluation
from ..evaluate.settings import VARIABLE_NAMES
from .archive import archive_objectives, hypervolume, update_archive
from .backends import Backend, BackendError
from .checkpoint import Snapshot, snapshot, write_snapshot
from .polish import SHRINK, PolishProblem, polish_sweep, sweep_candidates
from .solves import Solve, anchor_solves, interleave, level_solves, run_solves
from .state import HISTORY_COLUMNS, StudyState

__all__ = ["front_objectives", "StudyInterrupted", "ProgressFn", "run_generations", "CHECKPOINT_INTERVAL_S"]


class StudyInterrupted(SpmError):
    """A study stopped before its last generation (Ctrl-C or ``--stop-after``); its checkpoint is written.

    Attributes:
        generation: the last completed generation; out: the results folder.
    """

    def __init__(self, generation: int, out: Path) -> None:
        self.generation = generation
        self.out = out
        super().__init__(f"stopped after generation {generation}; resume with: spm-pin study resume {out}")


def front_objectives(algorithm: Any) -> np.ndarray:
    """Objectives of the feasible non-dominated individuals of the current population."""
    opt = algorithm.opt
    if opt is None or len(opt) == 0:
        return np.zeros((0, 2))
    feas = opt.get("feas").astype(bool).ravel()
    return np.asarray(opt.get("F"), dtype=float)[feas]


def _history_rows(generation: int, X: np.ndarray, evals: list[Evaluation]) -> np.ndarray:
    """History rows: the variables exactly as the optimizer proposed them (deg, m), then the results."""
    rows = np.empty((len(evals), len(HISTORY_COLUMNS) + X.shape[1] - len(VARIABLE_NAMES)))
    for i, (x, e) in enumerate(zip(X, evals, strict=True)):
        g = [np.nan if v is None else v for v in e.constraints]
        rows[i] = [generation, i, *x, e.mass, e.mgci, *g, float(e.feasible)]
    return rows


ProgressFn = Callable[[StudyState, float], None]


#: the checkpoint is written at most this often [s] (and after the study's last step, and whenever it
#: stops): writing it costs more than a generation of the paper's study; a step (a generation, a round of
#: solves, a polish sweep) not yet written is held in memory as a :class:`spm_pin.study.checkpoint.Snapshot`
#: and written on any exit
CHECKPOINT_INTERVAL_S = 2.0


class _Checkpoints:
    """The checkpoints of a run: each completed step is captured, and written when the run is complete, when
    :data:`CHECKPOINT_INTERVAL_S` has passed since the last write, or when :meth:`flush` is called."""

    def __init__(self, out: Path) -> None:
        self.out = out
        self.pending: Snapshot | None = None
        self.last_write = time.perf_counter()

    def capture(self, state: StudyState) -> None:
        """Capture ``state`` after a completed step; write it if due."""
        self.pending = snapshot(state)
        if state.complete or time.perf_counter() - self.last_write >= CHECKPOINT_INTERVAL_S:
            self.flush()

    def flush(self) -> None:
        """Write the last captured step, if not written yet."""
        if self.pending is not None:
            snap, self.pending = self.pending, None
            write_snapshot(self.out, snap)
            self.last_write = time.perf_counter()


def _evaluated(run: Callable[[], Any], state: StudyState, out: Path) -> Any:
    """``run()``, with a backend failure turned into a one-line error that says how to resume."""
    try:
        return run()
    except BackendError as err:
        raise SpmError(
            f"{err}; the checkpoint of generation {state.generation} is kept: resume with: spm-pin study resume {out}"
        ) from None


def _add_evaluations(state: StudyState, generation: int, X: np.ndarray, evals: list[Evaluation]) -> None:
    """Append the evaluations to the history (as ``generation``) and update the archive from them."""
    first_new = state.history.shape[0]
    rows = _history_rows(generation, X, evals).reshape(-1, state.history.shape[1])
    state.history = np.concatenate([state.history, rows])
    state.archive = update_archive(state.history, state.archive, first_new)


def _solve_round(
    solves: list[Solve], bounds: Bounds, backend: Backend, budget: int
) -> tuple[np.ndarray, list[Evaluation]]:
    """A round of local solves: one task each where the backend runs them (COBYLA beside its evaluations, in
    the workers), else in lock-step batches through ``backend.map``; the same designs in the same order."""
    if hasattr(backend, "map_solves"):
        return interleave(backend.map_solves(solves, bounds, budget), len(bounds.names))
    return run_solves(solves, bounds, backend.map, budget)


def run_generations(
    state: StudyState,
    config: StudyConfig,
    backend: Backend,
    out: Path,
    progress: ProgressFn | None = None,
    stop_after: int | None = None,
) -> StudyState:
    """Advance ``state`` to the last generation, then through the two rounds of local solves (with
    ``[algorithm] solve_levels`` > 0, :mod:`spm_pin.study.solves`) and the polish sweeps of ``polish_sweeps``
    (:mod:`spm_pin.study.polish`), checkpointing it after each step (:data:`CHECKPOINT_INTERVAL_S`).

    Raises :class:`StudyInterrupted` on Ctrl-C (the last completed generation's checkpoint is written) or
    once ``stop_after`` generations are complete, and :class:`SpmError` (saying how to resume) if the
    backend cannot complete a generation's evaluations. Whatever ends the loop, the checkpoint on disk is
    that of the last completed generation.
    """
    algorithm = state.algorithm
    settings = config.algorithm
    rounds = 2 if settings.solve_levels > 0 else 0
    pymoo_eval = PymooEvaluator()
    t_start = time.perf_counter() - state.wall_time
    checkpoints = _Checkpoints(out)

    def completed_step() -> None:
        state.wall_time = time.perf_counter() - t_start
        checkpoints.capture(state)
        if progress is not None:
            progress(state, state.wall_time)

    try:
        while algorithm.has_next():
            if stop_after is not None and state.generation >= stop_after:
                raise StudyInterrupted(state.generation, out)
            pop = algorithm.ask()
            if pop is None:  # pymoo ends a search whose mating yields no new distinct design: on to the polish
                state.complete = state.solves_done >= rounds and state.polish_done >= settings.polish_sweeps
                completed_step()
                break
            X = np.asarray(pop.get("X"), dtype=float)
            evals = _evaluated(lambda: backend.map(X), state, out)  # noqa: B023 - called at once
            F = np.array([[e.mass, e.mgci] for e in evals], dtype=float)
            G = np.array([e.active_constraint_vector() for e in evals], dtype=float).reshape(len(evals), -1)
            pymoo_eval.eval(StaticProblem(algorithm.problem, F=F, G=G), pop)
            algorithm.tell(infills=pop)
            state.generation += 1
            _add_evaluations(state, state.generation, X, evals)
            state.hv.append(hypervolume(archive_objectives(state.history, state.archive), config.hv_reference))
            state.hv_population.append(hypervolume(front_objectives(algorithm), config.hv_reference))
            state.feasible_fraction.append(float(np.mean([e.feasible for e in evals])) if evals else 0.0)
            state.complete = (
                not algorithm.has_next() and state.solves_done >= rounds and state.polish_done >= settings.polish_sweeps
            )
            completed_step()
        nv = len(config.bounds.names)
        while state.solves_done < rounds:
            if state.solves_done == 0:
                solves = anchor_solves(state.history, state.archive, nv)
            else:
                solves = level_solves(state.history, state.archive, nv, settings.solve_levels)
            X, evals = _evaluated(
                lambda: _solve_round(solves, config.bounds, backend, settings.solve_evaluations),  # noqa: B023
                state,
                out,
            )
            state.solves_done += 1
            _add_evaluations(state, state.generation + state.solves_done, X, evals)
            state.hv_solves.append(hypervolume(archive_objectives(state.history, state.archive), config.hv_reference))
            state.solve_evaluations += len(evals)
            state.complete = state.solves_done >= rounds and settings.polish_sweeps == 0
            completed_step()
        problem = PolishProblem(config.bounds, config.evaluation.constraints.R0, not config.template.is_coaxial)
        while state.polish_done < settings.polish_sweeps:
            starts = sweep_candidates(
                state.history,
                state.archive,
                problem,
                settings.polish_points,
                settings.polish_step_deg * SHRINK**state.polish_done,
                reach=settings.polish_step_deg,
                twins=state.polish_done == 0,
            )
            X, evals = _evaluated(lambda: polish_sweep(starts, problem, backend.map), state, out)  # noqa: B023
            state.polish_done += 1
            _add_evaluations(state, state.generation + state.solves_done + state.polish_done, X, evals)
            state.hv_polish.append(hypervolume(archive_objectives(state.history, state.archive), config.hv_reference))
            state.polish_evaluations += len(evals)
            state.complete = state.polish_done >= settings.polish_sweeps
            completed_step()
    except KeyboardInterrupt:
        raise StudyInterrupted(state.generation, out) from None
    finally:
        checkpoints.flush()
    return state
